"""Diagnostics are data: a kind, a severity, a message and a source span.

Passes collect them in a :class:`Diagnostics` list and the boundary raises :class:`XcookError` once,
so the user sees every mistake at once. Tests assert on ``kind``, not on message strings.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path


@dataclass(frozen=True, slots=True)
class Span:
    """A position in a source file (1-based line and column)."""

    path: str
    line: int
    col: int
    end_line: int = 0
    end_col: int = 0

    def __str__(self) -> str:
        return f"{self.path}:{self.line}:{self.col}" if self.line > 0 else self.path


class Kind(StrEnum):
    """Every kind of diagnostic xcook reports."""

    SYNTAX = "syntax"
    YAML = "yaml"
    SCHEMA = "schema"
    IO = "io"
    UNKNOWN_TYPE = "unknown-type"
    UNKNOWN_FLUENT = "unknown-fluent"
    UNKNOWN_ACTION = "unknown-action"
    UNKNOWN_TASK = "unknown-task"
    UNKNOWN_OBJECT = "unknown-object"
    UNKNOWN_AGENT = "unknown-agent"
    UNKNOWN_STATION = "unknown-station"
    UNKNOWN_VARIABLE = "unknown-variable"
    UNKNOWN_REQUIREMENT = "unknown-requirement"
    UNSUPPORTED = "unsupported"
    UNDECLARED_REQUIREMENT = "undeclared-requirement"
    ARITY = "arity"
    ARG_TYPE = "arg-type"
    DUPLICATE = "duplicate"
    METHOD_FOR_UNKNOWN_TASK = "method-for-unknown-task"
    UNKNOWN_SUBTASK_ID = "unknown-subtask-id"
    CYCLIC_ORDERING = "cyclic-ordering"
    PROBABILITY_RANGE = "probability-range"
    PROBABILITY_SUM = "probability-sum"
    BAD_DURATION = "bad-duration"
    MISSING_DURATION = "missing-duration"
    STATION_NOT_ON_LAYOUT = "station-not-on-layout"
    STATION_UNREACHABLE = "station-unreachable"
    LAYOUT_NOT_RECTANGULAR = "layout-not-rectangular"
    LAYOUT_UNKNOWN_SYMBOL = "layout-unknown-symbol"
    AGENT_START = "agent-start"
    ENDLESS_RECURSION = "endless-recursion"
    UNREACHABLE_GOAL = "unreachable-goal"
    UNREACHABLE_FLUENT = "unreachable-fluent"
    NEED_AFTER = "need-made-after"
    COMPOUND_AMONG_ACTIONS = "compound-among-actions"
    UNUSED_PARAMETER = "unused-parameter"
    NO_METHOD = "no-method"
    MISSING_SECTION = "missing-section"
    BAD_VALUE = "bad-value"
    PLAN = "plan"
    DOMAIN_MISMATCH = "domain-mismatch"
    BAD_LOG = "bad-log"


@dataclass(frozen=True, slots=True)
class Diagnostic:
    kind: Kind
    message: str
    span: Span | None = None
    severity: str = "error"  # "error" | "warning" | "note"
    node: str | None = None  # the AoG node it is about (a solver knows ids, the command attaches the span)

    def render(self, sources: dict[str, str] | None = None) -> str:
        """``path:line:col: error: message`` followed by the source line and a caret."""
        where = f"{self.span}: " if self.span else ""
        text = f"{where}{self.severity}: {self.message}"
        if self.span is None or self.span.line <= 0:
            return text
        source = (sources or {}).get(self.span.path)
        if source is None:
            try:
                source = Path(self.span.path).read_text(encoding="utf-8", errors="replace")
            except OSError:
                return text
        lines = source.splitlines()
        if self.span.line > len(lines):
            return text
        line = lines[self.span.line - 1].expandtabs(1)
        width = 1
        if self.span.end_line == self.span.line and self.span.end_col > self.span.col:
            width = self.span.end_col - self.span.col
        caret = " " * (self.span.col - 1) + "^" + "~" * max(0, min(width, len(line) - self.span.col + 1) - 1)
        return f"{text}\n  {line}\n  {caret}"


@dataclass
class Diagnostics:
    """A collector that passes append to; ``check()`` raises once at a boundary."""

    items: list[Diagnostic] = field(default_factory=list)

    def error(self, kind: Kind, message: str, span: Span | None = None) -> None:
        self.items.append(Diagnostic(kind, message, span, "error"))

    def warning(self, kind: Kind, message: str, span: Span | None = None) -> None:
        self.items.append(Diagnostic(kind, message, span, "warning"))

    def extend(self, other: Diagnostics | list[Diagnostic]) -> None:
        self.items.extend(other.items if isinstance(other, Diagnostics) else other)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "warning"]

    def check(self) -> None:
        """Raise :class:`XcookError` carrying every diagnostic when any of them is an error."""
        if self.errors:
            raise XcookError(sorted_diagnostics(self.items))


def sorted_diagnostics(items: list[Diagnostic]) -> list[Diagnostic]:
    def key(d: Diagnostic) -> tuple[str, int, int]:
        return (d.span.path, d.span.line, d.span.col) if d.span else ("", 0, 0)

    return sorted(items, key=key)


_PATH_PREFIX = re.compile(r"^([^\s:]*[./][^\s:]*): (.+)$", re.S)


def _from_message(message: str, kind: Kind) -> Diagnostic:
    """``"file.jsonl: cannot read"`` -> a diagnostic located at that file (printed ``file.jsonl: error: ...``)."""
    m = _PATH_PREFIX.match(message)
    if m:
        return Diagnostic(kind, m.group(2), Span(m.group(1), 0, 0))
    return Diagnostic(kind, message)


class XcookError(Exception):
    """The only error type xcook raises for bad input. Carries every diagnostic."""

    def __init__(self, diagnostics: list[Diagnostic] | Diagnostic | str, kind: Kind = Kind.BAD_VALUE,
                 node: str | None = None) -> None:
        if isinstance(diagnostics, str):
            diagnostics = [replace(_from_message(diagnostics, kind), node=node)]
        elif isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = diagnostics
        super().__init__("\n".join(d.render() for d in diagnostics))

    @property
    def kinds(self) -> list[Kind]:
        return [d.kind for d in self.diagnostics]

    def render(self, sources: dict[str, str] | None = None) -> str:
        return "\n".join(d.render(sources) for d in self.diagnostics)

    def located(self, span_of: Callable[[str], Span | None]) -> XcookError:
        """This error with each diagnostic about a node (and no position yet) placed at that node's span."""
        return XcookError([replace(d, span=span_of(d.node)) if d.node and d.span is None else d
                           for d in self.diagnostics])
