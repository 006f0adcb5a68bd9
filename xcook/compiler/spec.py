"""The spec model: what a recipe author writes, in either front end (.xcook text or YAML).

Both front ends build these frozen pydantic models; every model remembers where it came from
(``span``, never serialised, never part of the JSON Schema) so later passes can point at the source.
In YAML, literals and task calls are written as s-expression strings (``"(at ?l board)"``);
they are parsed by the same grammar as the text format.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    ValidationInfo,
    WithJsonSchema,
    model_validator,
)
from pydantic.json_schema import SkipJsonSchema

from xcook.diagnostics import Span


class Node(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", populate_by_name=True)

    span: SkipJsonSchema[Span | None] = Field(default=None, exclude=True, repr=False, alias="__span__")
    spans: SkipJsonSchema[dict[str, Span]] = Field(
        default_factory=dict, exclude=True, repr=False, alias="__spans__"
    )

    def at(self, key: str) -> Span | None:
        """The span of one of this node's fields, falling back to the node's own span."""
        return self.spans.get(key, self.span)


def _from_text(rule: str) -> Any:
    """A before-validator for a literal or task call written as an s-expression string (YAML): the front
    end that validates the data passes its reader in the validation context (``{"fragment": read}``,
    ``read(text, rule, span)``), so that these models do not depend on a parser."""

    def parse(value: Any, info: ValidationInfo) -> Any:
        if isinstance(value, str):
            read = (info.context or {}).get("fragment")
            if read is None:
                raise ValueError(f"a {rule} written as text needs a front end to read it")
            return read(value, rule, getattr(value, "span", None))
        return value

    return BeforeValidator(parse)


def _spanned(value: Any, **fields: Any) -> dict[str, Any]:
    span = getattr(value, "span", None)
    return {**fields, "__span__": span} if span else fields


def _duration(value: Any) -> Any:
    if isinstance(value, int | float) and not isinstance(value, bool):
        return {"*": value}
    if isinstance(value, dict):  # drop the YAML front end's position keys
        return {k: v for k, v in value.items() if not str(k).startswith("__")}
    return value


def _number(value: Any) -> Any:
    """Numbers are written as numbers: a boolean or a string (YAML ``yes``, ``"1.5"``) is not one."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"expected a number, not {str(value)[:40]!r}")
    return float(value)


Number = Annotated[float, BeforeValidator(_number)]


def _names(value: Any) -> Any:
    """YAML: drop the position keys of the mapping."""
    if isinstance(value, dict):
        return {k: v for k, v in value.items() if not str(k).startswith("__")}
    return value


class Term(Node):
    """A name (object, constant, station, agent) or a ``?variable``."""

    name: str

    @model_validator(mode="before")
    @classmethod
    def _from_string(cls, value: Any) -> Any:
        return _spanned(value, name=str(value)) if isinstance(value, str) else value

    @property
    def is_variable(self) -> bool:
        return self.name.startswith("?")


class Literal(Node):
    """``(pred t1 t2)``, ``(not (pred ...))`` or ``(= t1 t2)`` (predicate ``=``)."""

    predicate: str
    args: list[Term] = []
    negated: bool = False


class Call(Node):
    """A task or action applied to terms: ``(prepare ?l)``."""

    name: str
    args: list[Term] = []


LiteralField = Annotated[
    Literal,
    _from_text("literal"),
    WithJsonSchema({"type": "string", "description": "a literal: (pred ?x obj), (not (pred ...)), (= ?x obj)"}),
]
CallField = Annotated[
    Call, _from_text("call"), WithJsonSchema({"type": "string", "description": "a task call: (task ?x obj)"})
]


class TypedName(Node):
    """A declaration ``name - type``; in YAML also written as the string ``"name - type"``."""

    name: str
    type: str = "object"

    @model_validator(mode="before")
    @classmethod
    def _from_string(cls, value: Any) -> Any:
        if isinstance(value, str):
            name, _, typ = value.partition(" - ")
            return _spanned(value, name=name.strip(), type=typ.strip() or "object")
        return value


def _phrase_span(data: Any) -> Any:
    """YAML: a phrase's span is where its text starts (after the quote), as in the .xcook front end."""
    phrase = data.get("phrase") if isinstance(data, dict) else None
    span = getattr(phrase, "span", None)
    if span is None:
        return data
    return {**data, "__spans__": {**data.get("__spans__", {}), "phrase": span}}


PHRASE = ("how explanations say it, with the declaration's ?variables: \"cut ?l on the board\" (an action, "
          "task or method: a verb phrase), \"?l is chopped\" (a predicate: a sentence)")


class Phrased(Node):
    phrase: str | None = Field(default=None, description=PHRASE)

    @model_validator(mode="before")
    @classmethod
    def _phrase_at(cls, data: Any) -> Any:
        return _phrase_span(data)


class Predicate(Phrased):
    name: str
    parameters: list[TypedName] = []


class Action(Phrased):
    """An atomic action: a terminal node of the AoG."""

    name: str
    parameters: list[TypedName] = []
    agent: str | None = Field(
        default=None, description="the parameter that is the acting agent; default: the first of type agent"
    )
    agents: list[str] | None = Field(default=None, description="agents allowed to act; default: all")
    duration: Annotated[dict[str, Number], BeforeValidator(_duration)] = Field(
        default_factory=dict, description="seconds per agent, or one number for every agent (key '*')"
    )
    location: Term | None = Field(default=None, description="the station where the agent must stand")
    passive: bool = Field(default=False, description="a process: the agent starts it and leaves, the effects "
                                                     "come after the duration")
    precondition: list[LiteralField] = []
    effect: list[LiteralField] = []


class Task(Phrased):
    """A compound task: an Or node over its methods."""

    name: str
    parameters: list[TypedName] = []


class Subtask(Node):
    """``(id (task args))``; in YAML ``{id: t1, task: "(prepare lettuce1)"}`` or just the call string."""

    id: str | None = None
    task: CallField

    @model_validator(mode="before")
    @classmethod
    def _from_string(cls, value: Any) -> Any:
        return _spanned(value, task=value) if isinstance(value, str) else value


class Ordering(Node):
    """``(< before after)``; in YAML ``{before: t1, after: t2}`` or the string ``"t1 < t2"``."""

    before: str
    after: str

    @model_validator(mode="before")
    @classmethod
    def _from_string(cls, value: Any) -> Any:
        if isinstance(value, str) and "<" in value:
            before, _, after = value.partition("<")
            return _spanned(value, before=before.strip(), after=after.strip())
        return value


class Method(Phrased):
    """One way to do a task: an And node over its subtasks."""

    name: str
    task: CallField
    parameters: list[TypedName] = []
    probability: Number | None = Field(default=None, description="default: uniform among the task's methods")
    precondition: list[LiteralField] = []
    subtasks: list[Subtask] = []
    ordered: StrictBool = Field(default=False, description="true for :ordered-subtasks (a total order)")
    ordering: list[Ordering] = []
    subtask: StrictBool = Field(default=False, description="mark this method's And node as a schedulable sub-task")


class TaskNetwork(Node):
    """The problem's root task network (HDDL ``:htn``)."""

    parameters: list[TypedName] = []
    subtasks: list[Subtask] = []
    ordered: StrictBool = False
    ordering: list[Ordering] = []


class Domain(Node):
    name: str
    requirements: list[str] = []
    types: list[TypedName] = []
    constants: list[TypedName] = []
    predicates: list[Predicate] = []
    actions: list[Action] = []
    tasks: list[Task] = []
    methods: list[Method] = []


class AgentDecl(Node):
    name: str
    start: str | None = Field(default=None, description="the layout symbol of the agent's start cell")
    speed: Number = Field(default=1.0, description="grid cells per second")
    kind: str | None = Field(
        default=None,
        description="'human' (a person: simulated, inferred and explained to) or 'robot' (runs the robot "
        "mind); default: by name, 'human' and 'robot'",
    )


class StationDecl(Node):
    symbol: str = Field(description="a single character used in the layout rows")
    name: str
    capacity: float | None = Field(default=None, description="passive processes it runs at once (default: any)")


class Problem(Node):
    name: str
    domain: str
    objects: list[TypedName] = []
    names: Annotated[dict[str, str], BeforeValidator(_names)] = Field(
        default_factory=dict, description="display names of objects for explanations: {plate1: the white plate}")
    agents: list[AgentDecl] = []
    layout: list[str] = Field(
        default_factory=list,
        description="grid rows: X counter, ' ' or '.' floor, station symbols, agents' start symbols",
    )
    stations: list[StationDecl] = []
    init: list[LiteralField] = []
    goal: list[LiteralField] = []
    htn: TaskNetwork | None = None

    @model_validator(mode="before")
    @classmethod
    def _row_spans(cls, data: Any) -> Any:
        """YAML: each layout row's span ``layout.i`` one column before its text, as the .xcook
        front end records a row at its opening quote (so a cell's column is the row's + 1 + index);
        each display name's ``names.OBJ`` where its text starts (its object's: ``names.OBJ.key``)."""
        if not isinstance(data, dict):
            return data
        rows = data.get("layout")
        spans = {f"layout.{i}": Span(sp.path, sp.line, sp.col - 1) for i, row in enumerate(rows)
                 if (sp := getattr(row, "span", None)) is not None} if isinstance(rows, list) else {}
        names = data.get("names")
        if isinstance(names, dict):
            spans.update({f"names.{k}": sp for k, v in names.items() if (sp := getattr(v, "span", None)) is not None})
            spans.update({f"names.{k}.key": sp for k in names if (sp := getattr(k, "span", None)) is not None})
        return {**data, "__spans__": {**data.get("__spans__", {}), **spans}} if spans else data


class Spec(Node):
    """A whole recipe: a domain and a problem."""

    domain: Domain
    problem: Problem
