"""The PDDL/HDDL surface model: what a domain and a problem say, with the source span of every part.

Names keep the user's spelling (``text``); passes compare them by ``key`` (lower case), so keywords and
names are case-insensitive while messages quote what the user wrote.
"""

from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass, field

from xcook.diagnostics import Span


@dataclass(frozen=True, slots=True)
class Name:
    text: str
    span: Span

    @property
    def key(self) -> str:
        return self.text.lower()

    @property
    def is_variable(self) -> bool:
        return self.text.startswith("?")


@dataclass(frozen=True, slots=True)
class Typed:
    """A name with its declared type(s): one type, several for ``(either ...)``, or none (``object``)."""

    name: Name
    types: tuple[Name, ...] = ()

    @property
    def type_keys(self) -> tuple[str, ...]:
        return tuple(t.key for t in self.types) or ("object",)


# -- formulas ---------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Atom:
    """``(pred arg ...)``; ``pred`` is ``=`` for equality. Args are names, variables or numbers."""

    pred: Name
    args: tuple[Name, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Compound:
    """``and`` / ``or`` / ``not`` / ``imply`` / ``when`` over sub-formulas."""

    op: str
    parts: tuple[Formula, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Quantified:
    op: str  # "exists" | "forall"
    variables: tuple[Typed, ...]
    body: Formula
    span: Span


@dataclass(frozen=True, slots=True)
class Sortof:
    """HDDL method constraint ``(sortof ?v - type)``: the variable's value has that type."""

    variable: Name
    type: Name
    span: Span


@dataclass(frozen=True, slots=True)
class Numeric:
    """A numeric construct: a comparison, ``increase`` ... (only action costs are supported)."""

    op: str
    text: str
    args: tuple[object, ...]
    span: Span


Formula = Atom | Compound | Quantified | Sortof | Numeric


# -- domain -----------------------------------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class Unsupported:
    """A section or property the checker parses but does not support (reported at its position)."""

    keyword: str
    span: Span


@dataclass(frozen=True, slots=True)
class Predicate:
    name: Name
    params: tuple[Typed, ...]


@dataclass(frozen=True, slots=True)
class Action:
    name: Name
    params: tuple[Typed, ...]
    precondition: Formula | None
    effect: Formula | None
    span: Span
    unsupported: tuple[Unsupported, ...] = ()


@dataclass(frozen=True, slots=True)
class Task:
    name: Name
    params: tuple[Typed, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Call:
    name: Name
    args: tuple[Name, ...]
    span: Span


@dataclass(frozen=True, slots=True)
class Subtask:
    id: Name | None
    call: Call
    span: Span


@dataclass(frozen=True, slots=True)
class Order:
    before: Name
    after: Name
    span: Span


@dataclass(frozen=True, slots=True)
class Network:
    """A task network: a method's subtasks, or the problem's ``:htn``."""

    params: tuple[Typed, ...] = ()
    subtasks: tuple[Subtask, ...] = ()
    ordered: bool = False
    ordering: tuple[Order, ...] = ()
    constraints: Formula | None = None
    span: Span | None = None


@dataclass(frozen=True, slots=True)
class Method:
    name: Name
    params: tuple[Typed, ...]
    task: Call | None
    precondition: Formula | None
    network: Network
    span: Span
    unsupported: tuple[Unsupported, ...] = ()
    probability: float | None = None  # xcook's `:probability` extension (HDDL has none)
    probability_span: Span | None = None


@dataclass(frozen=True, slots=True)
class Domain:
    name: Name
    path: str
    requirements: tuple[Name, ...] = ()
    types: tuple[Typed, ...] = ()
    constants: tuple[Typed, ...] = ()
    predicates: tuple[Predicate, ...] = ()
    functions: tuple[Predicate, ...] = ()
    actions: tuple[Action, ...] = ()
    tasks: tuple[Task, ...] = ()
    methods: tuple[Method, ...] = ()
    unsupported: tuple[Unsupported, ...] = ()
    sections: dict[str, Span] = field(default_factory=dict)

    @property
    def hierarchical(self) -> bool:
        return bool(self.tasks or self.methods)


@dataclass(frozen=True, slots=True)
class Fact:
    """One ``:init`` entry: ``(pred a b)``, or ``(= (f a) 3)`` (then ``value`` is set)."""

    pred: str
    args: tuple[str, ...]
    offset: int  # position in the problem text; see Problem.span_at
    value: float | None = None
    length: int = 0


@dataclass(frozen=True, slots=True)
class Problem:
    name: Name
    path: str
    text: str
    domain_name: Name | None = None
    requirements: tuple[Name, ...] = ()
    objects: tuple[Typed, ...] = ()
    htn: Network | None = None
    init: tuple[Fact, ...] = ()
    goal: Formula | None = None
    metric: Numeric | None = None
    unsupported: tuple[Unsupported, ...] = ()
    sections: dict[str, Span] = field(default_factory=dict)
    line_starts: list[int] = field(default_factory=list)

    def span_at(self, offset: int, length: int = 0) -> Span:
        """The line and column of a text offset (init facts keep only offsets, for speed)."""
        return span_at(self.path, self.text, self.line_starts, offset, length)


def line_starts(text: str) -> list[int]:
    out = [0]
    find = text.find
    i = find("\n")
    while i >= 0:
        out.append(i + 1)
        i = find("\n", i + 1)
    return out


def span_at(path: str, text: str, starts: list[int], offset: int, length: int = 0) -> Span:
    if not starts:
        starts.extend(line_starts(text))
    line = bisect_right(starts, offset)
    col = offset - starts[line - 1] + 1
    return Span(path, line, col, line, col + length if length else 0)
