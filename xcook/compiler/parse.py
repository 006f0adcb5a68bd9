"""Pass 1 for the text format: ``.xcook`` source -> :class:`~xcook.compiler.spec.Spec` (spans kept).

The LALR parser is built once from ``xcook.lark`` (package data; :mod:`xcook.compiler.grammar`) and reused.
"""

from __future__ import annotations

import math
from functools import cache
from typing import Any

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedInput, VisitError

from xcook.compiler import spec as S
from xcook.compiler.grammar import (
    KeywordRules,
    Prop,
    end_position,
    load_parser,
    meta_span,
    syntax_diagnostic,
    token_span,
)
from xcook.diagnostics import Diagnostic, Diagnostics, Kind, Span, XcookError


@cache
def _parser() -> Lark:
    return load_parser("xcook.compiler", "xcook.lark", start=["file", "literal", "call"], propagate_positions=True,
                       maybe_placeholders=False)


@v_args(meta=True)
class _ToSpec(KeywordRules, Transformer[Token, Any]):
    def __init__(self, path: str, diags: Diagnostics, line_offset: int = 0, col_offset: int = 0) -> None:
        super().__init__()
        self.path, self.diags = path, diags
        self.line_offset, self.col_offset = line_offset, col_offset

    # -- positions --------------------------------------------------------------------------------
    def _span(self, meta: Any) -> Span | None:
        span = meta_span(self.path, meta)
        return self._shift(span) if span else None

    def _tok(self, tok: Token) -> Span:
        return self._shift(token_span(self.path, tok))

    def _number(self, tok: Token) -> float:
        """A number of the spec; one too large for a float (``1e309``) is an error at its token (it
        would become ``inf``, which no field takes and ``xcook fmt`` could not write back)."""
        value = float(tok)
        if not math.isfinite(value):
            self.diags.error(Kind.BAD_VALUE, f"the number {str(tok)[:40]} is too large (at most about 1.8e308)",
                             self._tok(tok))
        return value

    def _shift(self, span: Span) -> Span:
        if not self.line_offset and not self.col_offset:
            return span
        # fragments (YAML strings) sit on one line at a known offset
        return Span(span.path, span.line + self.line_offset, span.col + self.col_offset,
                    span.end_line + self.line_offset, span.end_col + self.col_offset)

    # -- terms and formulas -----------------------------------------------------------------------
    def name(self, meta: Any, c: list[Token]) -> S.Term:
        return S.Term(name=str(c[0]), span=self._tok(c[0]))

    def variable(self, meta: Any, c: list[Token]) -> S.Term:
        return S.Term(name=str(c[0]), span=self._tok(c[0]))

    def atom(self, meta: Any, c: list[S.Term]) -> S.Literal:
        return S.Literal(predicate=c[0].name, args=c[1:], span=self._span(meta), spans={"predicate": c[0].span})

    def equality(self, meta: Any, c: list[S.Term]) -> S.Literal:
        return S.Literal(predicate="=", args=c, span=self._span(meta))

    def literal(self, meta: Any, c: list[S.Literal]) -> S.Literal:
        return c[0]

    def negated(self, meta: Any, c: list[S.Literal]) -> S.Literal:
        return c[0].model_copy(update={"negated": True, "span": self._span(meta)})

    def gd_empty(self, meta: Any, c: list[Any]) -> list[S.Literal]:
        return []

    def gd_one(self, meta: Any, c: list[S.Literal]) -> list[S.Literal]:
        return [c[0]]

    def gd_and(self, meta: Any, c: list[S.Literal]) -> list[S.Literal]:
        return list(c)

    def call(self, meta: Any, c: list[S.Term]) -> S.Call:
        return S.Call(name=c[0].name, args=c[1:], span=self._span(meta), spans={"name": c[0].span})

    # -- typed lists ------------------------------------------------------------------------------
    def name_group(self, meta: Any, c: list[S.Term]) -> list[S.TypedName]:
        *names, typ = c
        return [S.TypedName(name=n.name, type=typ.name, span=n.span, spans={"type": typ.span}) for n in names]

    def typed_names(self, meta: Any, c: list[Any]) -> list[S.TypedName]:
        out: list[S.TypedName] = []
        for item in c:
            if isinstance(item, list):
                out.extend(item)
            else:
                out.append(S.TypedName(name=item.name, span=item.span))
        return out

    def var_group(self, meta: Any, c: list[Any]) -> list[S.TypedName]:
        *names, typ = c
        return [S.TypedName(name=str(n), type=typ.name, span=self._tok(n), spans={"type": typ.span}) for n in names]

    def typed_vars(self, meta: Any, c: list[Any]) -> list[S.TypedName]:
        out: list[S.TypedName] = []
        for item in c:
            if isinstance(item, list):
                out.extend(item)
            else:
                out.append(S.TypedName(name=str(item), span=self._tok(item)))
        return out

    # -- properties -------------------------------------------------------------------------------
    def agent_param(self, meta: Any, c: list[Token]) -> Prop:
        return Prop("agent", str(c[0]), self._span(meta))

    def agents(self, meta: Any, c: list[S.Term]) -> Prop:
        parts = {f"agents.{t.name}": t.span for t in c if t.span}
        return Prop("agents", [t.name for t in c], self._span(meta), parts)

    def duration_all(self, meta: Any, c: list[Token]) -> Prop:
        return Prop("duration", {"*": self._number(c[0])}, self._span(meta))

    def agent_duration(self, meta: Any, c: list[Any]) -> tuple[str, float, Span | None]:
        return (c[0].name, self._number(c[1]), self._span(meta))

    def duration(self, meta: Any, c: list[tuple[str, float, Span | None]]) -> Prop:
        durations: dict[str, float] = {}
        parts: dict[str, Span] = {}
        for agent, seconds, span in c:
            if agent in durations:
                self.diags.error(Kind.DUPLICATE, f"duration for agent '{agent}' given twice", span)
            durations[agent] = seconds
            if span:
                parts[f"duration.{agent}"] = span
        return Prop("duration", durations, self._span(meta), parts)

    def location(self, meta: Any, c: list[S.Term]) -> Prop:
        return Prop("location", c[0], self._span(meta))

    def passive(self, meta: Any, c: list[Any]) -> Prop:
        return Prop("passive", True, self._span(meta))

    def phrase(self, meta: Any, c: list[Token]) -> Prop:
        """``:phrase "..."``; its span is where the text starts (after the quote), for errors inside it."""
        tok = self._tok(c[0])
        return Prop("phrase", str(c[0])[1:-1], Span(tok.path, tok.line, tok.col + 1))

    def probability(self, meta: Any, c: list[Token]) -> Prop:
        return Prop("probability", self._number(c[0]), self._span(meta))

    def subtask_flag(self, meta: Any, c: list[Any]) -> Prop:
        return Prop("subtask", True, self._span(meta))

    def tasklist(self, meta: Any, c: list[S.Subtask]) -> list[S.Subtask]:
        return list(c)

    def subtask(self, meta: Any, c: list[S.Call]) -> S.Subtask:
        return S.Subtask(task=c[0], span=self._span(meta))

    def labelled_subtask(self, meta: Any, c: list[Any]) -> S.Subtask:
        return S.Subtask(id=c[0].name, task=c[1], span=self._span(meta), spans={"id": c[0].span})

    def order_list(self, meta: Any, c: list[S.Ordering]) -> list[S.Ordering]:
        return list(c)

    def order(self, meta: Any, c: list[S.Term]) -> S.Ordering:
        return S.Ordering(before=c[0].name, after=c[1].name, span=self._span(meta),
                          spans={"before": c[0].span, "after": c[1].span})

    # -- domain -----------------------------------------------------------------------------------
    def requirements(self, meta: Any, c: list[Token]) -> Prop:
        return Prop("requirements", [str(t) for t in c], self._span(meta))

    def predicate(self, meta: Any, c: list[Any]) -> S.Predicate:
        phrase = c[2] if len(c) > 2 else None
        return S.Predicate(name=c[0].name, parameters=c[1], span=c[0].span,
                           phrase=phrase.value if phrase else None,
                           spans={"phrase": phrase.span} if phrase and phrase.span else {})

    def predicates(self, meta: Any, c: list[S.Predicate]) -> Prop:
        return Prop("predicates", list(c), self._span(meta))

    def action(self, meta: Any, c: list[Any]) -> S.Action:
        name, *props = c
        allowed = {"parameters", "agent", "agents", "duration", "location", "precondition", "effect", "passive",
                   "phrase"}
        values, spans, _ = self._props(f"action '{name.name}'", props, allowed)
        return S.Action(name=name.name, span=name.span, spans=spans, **values)

    def task(self, meta: Any, c: list[Any]) -> S.Task:
        name, *props = c
        values, spans, _ = self._props(f"task '{name.name}'", props, {"parameters", "phrase"})
        return S.Task(name=name.name, span=name.span, spans=spans, **values)

    def _network(self, values: dict[str, Any], spans: dict[str, Span], owner: str) -> None:
        if "ordered-subtasks" in values:
            if "subtasks" in values:
                self.diags.error(Kind.DUPLICATE, f"{owner} has both :subtasks and :ordered-subtasks",
                                 spans.get("ordered-subtasks"))
            values["subtasks"] = values.pop("ordered-subtasks")
            values["ordered"] = True
            if "ordered-subtasks" in spans:
                spans["subtasks"] = spans.pop("ordered-subtasks")

    def method(self, meta: Any, c: list[Any]) -> S.Method:
        name, *props = c
        owner = f"method '{name.name}'"
        allowed = {"parameters", "task", "probability", "precondition", "subtasks", "ordered-subtasks",
                   "ordering", "subtask", "phrase"}
        values, spans, _ = self._props(owner, props, allowed)
        self._network(values, spans, owner)
        if "task" not in values:
            self.diags.error(Kind.MISSING_SECTION, f"{owner} has no ':task'", name.span)
            values["task"] = S.Call(name="?", span=name.span)
        return S.Method(name=name.name, span=name.span, spans=spans, **values)

    def domain(self, meta: Any, c: list[Any]) -> S.Domain:
        name, *items = c
        fields: dict[str, list[Any]] = {"actions": [], "tasks": [], "methods": []}
        spans: dict[str, Span] = {}
        self._sections(items, fields, spans, {S.Action: "actions", S.Task: "tasks", S.Method: "methods"})
        return S.Domain(name=name.name, span=self._span(meta), spans=spans, **fields)

    # -- problem ----------------------------------------------------------------------------------
    def problem_domain(self, meta: Any, c: list[S.Term]) -> Prop:
        return Prop("domain", c[0].name, self._span(meta))

    def object_name(self, meta: Any, c: list[Any]) -> tuple[S.Term, str, Span]:
        tok = self._tok(c[1])
        return c[0], str(c[1])[1:-1], Span(tok.path, tok.line, tok.col + 1)

    def names(self, meta: Any, c: list[tuple[S.Term, str, Span]]) -> Prop:
        names: dict[str, str] = {}
        parts: dict[str, Span] = {}
        for obj, text, span in c:
            if obj.name in names:
                self.diags.error(Kind.DUPLICATE, f"a display name for '{obj.name}' given twice", obj.span)
                continue
            names[obj.name] = text
            parts[f"names.{obj.name}"] = span
            if obj.span:
                parts[f"names.{obj.name}.key"] = obj.span
        return Prop("names", names, self._span(meta), parts)

    def start(self, meta: Any, c: list[S.Term]) -> Prop:
        return Prop("start", c[0].name, self._span(meta))

    def speed(self, meta: Any, c: list[Token]) -> Prop:
        return Prop("speed", self._number(c[0]), self._span(meta))

    def agent_kind(self, meta: Any, c: list[S.Term]) -> Prop:
        return Prop("kind", c[0].name, self._span(meta))

    def agent_decl(self, meta: Any, c: list[Any]) -> S.AgentDecl:
        name, *props = c
        values, spans, _ = self._props(f"agent '{name.name}'", props, {"start", "speed", "kind"})
        return S.AgentDecl(name=name.name, span=name.span, spans=spans, **values)

    def agents_decl(self, meta: Any, c: list[S.AgentDecl]) -> Prop:
        return Prop("agents", list(c), self._span(meta))

    def layout(self, meta: Any, c: list[Token]) -> Prop:
        rows = [str(t)[1:-1] for t in c]
        return Prop("layout", rows, self._span(meta), {f"layout.{i}": self._tok(t) for i, t in enumerate(c)})

    def station(self, meta: Any, c: list[Any]) -> S.StationDecl:
        spans = {"symbol": c[0].span, "name": c[1].span}
        capacity = None
        if len(c) > 2:
            capacity, spans["capacity"] = c[2]
        return S.StationDecl(symbol=c[0].name, name=c[1].name, capacity=capacity, span=self._span(meta), spans=spans)

    def station_capacity(self, meta: Any, c: list[Token]) -> tuple[float, Span | None]:
        return self._number(c[0]), self._tok(c[0])

    def stations(self, meta: Any, c: list[S.StationDecl]) -> Prop:
        return Prop("stations", list(c), self._span(meta))

    def init(self, meta: Any, c: list[S.Literal]) -> Prop:
        return Prop("init", list(c), self._span(meta))

    def htn(self, meta: Any, c: list[Prop]) -> Prop:
        values, spans, _ = self._props(":htn", c, {"parameters", "subtasks", "ordered-subtasks", "ordering"})
        self._network(values, spans, ":htn")
        return Prop("htn", S.TaskNetwork(span=self._span(meta), spans=spans, **values), self._span(meta))

    def problem(self, meta: Any, c: list[Any]) -> S.Problem:
        name, *items = c
        fields: dict[str, Any] = {}
        spans: dict[str, Span] = {}
        self._sections(items, fields, spans, {})
        if "domain" not in fields:
            self.diags.error(Kind.MISSING_SECTION, f"problem '{name.name}' has no '(:domain ...)'", name.span)
            fields["domain"] = "?"
        return S.Problem(name=name.name, span=self._span(meta), spans=spans, **fields)

    def file(self, meta: Any, c: list[Any]) -> list[Any]:
        return list(c)


def parse_tree(text: str, path: str, start: str = "file") -> Tree[Token]:
    try:
        return _parser().parse(text, start=start)
    except UnexpectedInput as err:
        kind, message, span = syntax_diagnostic(path, text, err)
        raise XcookError([Diagnostic(kind, message, span)]) from None


def parse_spec(text: str, path: str = "<string>") -> S.Spec:
    """Parse ``.xcook`` source holding one domain and one problem into a :class:`Spec`."""
    tree = parse_tree(text, path)
    diags = Diagnostics()
    try:
        items: list[Any] = _ToSpec(path, diags).transform(tree)
    except VisitError as err:  # a pydantic error inside a rule: report it at the rule's position
        raise XcookError(f"{path}: error: {err.orig_exc}") from None
    domains = [i for i in items if isinstance(i, S.Domain)]
    problems = [i for i in items if isinstance(i, S.Problem)]
    end = Span(path, *end_position(text))
    for kind, found in (("domain", domains), ("problem", problems)):
        if not found:
            diags.error(Kind.MISSING_SECTION, f"the spec has no '(define ({kind} ...))'", end)
        for extra in found[1:]:
            diags.error(Kind.DUPLICATE, f"a second {kind} in one spec", extra.span)
    diags.check()
    return S.Spec(domain=domains[0], problem=problems[0], span=Span(path, 1, 1))


def parse_fragment(text: str, rule: str, span: Span | None) -> Any:
    """Parse one literal or task call written as a string (used by the YAML front end)."""
    path = span.path if span else "<string>"
    line_offset = span.line - 1 if span else 0
    col_offset = span.col - 1 if span else 0
    try:
        tree = _parser().parse(text, start=rule)
    except UnexpectedInput as err:
        kind, message, err_span = syntax_diagnostic(path, text, err)
        shifted = Span(path, err_span.line + line_offset, err_span.col + col_offset)
        raise XcookError([Diagnostic(kind, f"in {text!r}: {message}", shifted)]) from None
    diags = Diagnostics()
    result = _ToSpec(path, diags, line_offset, col_offset).transform(tree)
    diags.check()
    return result
