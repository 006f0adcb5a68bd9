"""Pass 1 for PDDL/HDDL: source text -> :class:`~xcook.compiler.pddl.model.Domain` or ``Problem``.

The LALR parser is built once from ``pddl.lark`` (package data; :mod:`xcook.compiler.grammar`). A flat
``:init`` section arrives as a single token and is scanned here with one regular expression (the large IPC
problems are almost all ``:init``); facts keep only their text offset, turned into a line and column when a
diagnostic needs it.
"""

from __future__ import annotations

import re
from functools import cache
from typing import Any

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedInput, VisitError

from xcook.compiler.grammar import KeywordRules, Prop, load_parser, syntax_diagnostic, token_span
from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.fastparse import Bail, read_fast
from xcook.diagnostics import Diagnostic, Diagnostics, Kind, Span, XcookError


@cache
def _parser() -> Lark:
    return load_parser("xcook.compiler.pddl", "pddl.lark", propagate_positions=True, maybe_placeholders=False)


_FACT = re.compile(
    r"\s++|;[^\n]*+"
    r"|\(\s*+=\s*+\(\s*+([^\s();]++)((?:\s++[^\s();]++)*+)\s*+\)\s*+([^\s();]++)\s*+\)"  # (= (f a) 3)
    r"|\(\s*+([^\s();]++)((?:\s++[^\s();]++)*+)\s*+\)"  # (pred a b)
    r"|(.)",
    re.S,
)
_GOAL_ATOM = re.compile(r"\s++|;[^\n]*+|\(\s*+([^\s();]++)((?:\s++[^\s();]++)*+)\s*+\)|(.)", re.S)
_NAME = re.compile(r"[a-z][a-z0-9_\-]*\Z", re.I)



@v_args(meta=True)
class _ToModel(KeywordRules, Transformer[Token, Any]):
    def __init__(self, path: str, text: str, diags: Diagnostics) -> None:
        super().__init__()
        self.path, self.text, self.diags = path, text, diags
        self.starts: list[int] = []

    # -- positions ----------------------------------------------------------------------------------
    def _span(self, meta: Any) -> Span:
        if getattr(meta, "empty", True):
            return Span(self.path, 0, 0)
        return Span(self.path, meta.line, meta.column, meta.end_line, meta.end_column)

    def _name(self, tok: Token) -> M.Name:
        return M.Name(str(tok), token_span(self.path, tok))

    def _at(self, offset: int, length: int = 0) -> Span:
        return M.span_at(self.path, self.text, self.starts, offset, length)

    def _names(self, c: list[Any]) -> tuple[M.Name, ...]:
        return tuple(self._name(t) if isinstance(t, Token) else t for t in c)

    # -- typed lists --------------------------------------------------------------------------------
    def type(self, meta: Any, c: list[Token]) -> tuple[M.Name, ...]:
        return (self._name(c[0]),)

    def either(self, meta: Any, c: list[Token]) -> tuple[M.Name, ...]:
        return tuple(self._name(t) for t in c)

    def _typed(self, c: list[Any]) -> tuple[M.Typed, ...]:
        out: list[M.Typed] = []
        for item in c:
            if isinstance(item, list):
                out.extend(item)
            else:
                out.append(M.Typed(self._name(item)))
        return tuple(out)

    def name_group(self, meta: Any, c: list[Any]) -> list[M.Typed]:
        *names, types = c
        return [M.Typed(self._name(n), types) for n in names]

    var_group = name_group

    def typed_names(self, meta: Any, c: list[Any]) -> tuple[M.Typed, ...]:
        return self._typed(c)

    typed_vars = typed_names

    # -- formulas -----------------------------------------------------------------------------------
    def gd_empty(self, meta: Any, c: list[Any]) -> M.Formula:
        return M.Compound("and", (), self._span(meta))

    def gd_and(self, meta: Any, c: list[M.Formula]) -> M.Formula:
        return M.Compound("and", tuple(c), self._span(meta))

    def gd_or(self, meta: Any, c: list[M.Formula]) -> M.Formula:
        return M.Compound("or", tuple(c), self._span(meta))

    def gd_not(self, meta: Any, c: list[M.Formula]) -> M.Formula:
        return M.Compound("not", tuple(c), self._span(meta))

    def gd_imply(self, meta: Any, c: list[M.Formula]) -> M.Formula:
        return M.Compound("imply", tuple(c), self._span(meta))

    def gd_when(self, meta: Any, c: list[M.Formula]) -> M.Formula:
        return M.Compound("when", tuple(c), self._span(meta))

    def gd_exists(self, meta: Any, c: list[Any]) -> M.Formula:
        return M.Quantified("exists", c[0], c[1], self._span(meta))

    def gd_forall(self, meta: Any, c: list[Any]) -> M.Formula:
        return M.Quantified("forall", c[0], c[1], self._span(meta))

    def gd_sortof(self, meta: Any, c: list[Token]) -> M.Formula:
        return M.Sortof(self._name(c[0]), self._name(c[1]), self._span(meta))

    def gd_compare(self, meta: Any, c: list[Any]) -> M.Formula:
        op, *args = c
        names = [a for a in args if isinstance(a, Token)]
        if str(op) == "=" and len(args) == 2 and len(names) == 2:
            pred = self._name(op)
            return M.Atom(pred, tuple(self._name(a) for a in names), self._span(meta))
        return M.Numeric(str(op), str(op), tuple(args), self._span(meta))

    def gd_atom(self, meta: Any, c: list[Any]) -> M.Formula:
        pred, *args = c
        if all(isinstance(a, Token) for a in args):
            return M.Atom(self._name(pred), tuple(self._name(a) for a in args), self._span(meta))
        return M.Numeric(str(pred).lower(), str(pred), tuple(args), self._span(meta))

    def number(self, meta: Any, c: list[Token]) -> float:
        return float(c[0])

    def fterm(self, meta: Any, c: list[Any]) -> tuple[Any, ...]:
        return tuple(str(x) if isinstance(x, Token) else x for x in c)

    # -- properties ---------------------------------------------------------------------------------
    def unknown_prop(self, meta: Any, c: list[Any]) -> Prop:
        return Prop("?", M.Unsupported(str(c[0]), self._name(c[0]).span), self._span(meta))

    def unknown_section(self, meta: Any, c: list[Any]) -> M.Unsupported:
        return M.Unsupported(str(c[0]), self._name(c[0]).span)

    def sexpr(self, meta: Any, c: list[Any]) -> None:
        return None

    def constraints(self, meta: Any, c: list[Any]) -> Prop:
        return Prop("constraints", c[0], self._span(meta))

    def probability(self, meta: Any, c: list[Any]) -> Prop:
        return Prop("probability", (float(c[0]), self._name(c[0]).span), self._span(meta))

    def tasklist_empty(self, meta: Any, c: list[Any]) -> tuple[M.Subtask, ...]:
        return ()

    def tasklist(self, meta: Any, c: list[M.Subtask]) -> tuple[M.Subtask, ...]:
        return tuple(c)

    def subtask(self, meta: Any, c: list[M.Call]) -> M.Subtask:
        return M.Subtask(None, c[0], self._span(meta))

    def labelled_subtask(self, meta: Any, c: list[Any]) -> M.Subtask:
        return M.Subtask(self._name(c[0]), c[1], self._span(meta))

    def call(self, meta: Any, c: list[Token]) -> M.Call:
        return M.Call(self._name(c[0]), tuple(self._name(t) for t in c[1:]), self._span(meta))

    def order_empty(self, meta: Any, c: list[Any]) -> tuple[M.Order, ...]:
        return ()

    def order_list(self, meta: Any, c: list[M.Order]) -> tuple[M.Order, ...]:
        return tuple(c)

    def order(self, meta: Any, c: list[Token]) -> M.Order:
        return M.Order(self._name(c[0]), self._name(c[1]), self._span(meta))

    def _network(self, values: dict[str, Any], owner: str, span: Span) -> M.Network:
        ordered = "ordered-subtasks" in values
        if ordered and "subtasks" in values:
            self.diags.error(Kind.DUPLICATE, f"{owner} has both :subtasks and :ordered-subtasks", span)
        subtasks = values.get("ordered-subtasks", values.get("subtasks", ()))
        return M.Network(params=values.get("parameters", ()), subtasks=subtasks, ordered=ordered,
                         ordering=values.get("ordering", ()), constraints=values.get("constraints"), span=span)

    # -- domain -------------------------------------------------------------------------------------
    def requirements(self, meta: Any, c: list[Token]) -> Prop:
        return Prop("requirements", tuple(self._name(t) for t in c), self._span(meta))

    def predicate(self, meta: Any, c: list[Any]) -> M.Predicate:
        return M.Predicate(self._name(c[0]), c[1])

    def function_decl(self, meta: Any, c: list[Any]) -> M.Predicate:
        return M.Predicate(self._name(c[0]), c[1])

    def predicates(self, meta: Any, c: list[M.Predicate]) -> Prop:
        return Prop("predicates", tuple(c), self._span(meta))

    def functions(self, meta: Any, c: list[M.Predicate]) -> Prop:
        return Prop("functions", tuple(c), self._span(meta))

    def action(self, meta: Any, c: list[Any]) -> M.Action:
        name, *props = c
        values, _, unsupported = self._props(f"action '{name}'", props, {"parameters", "precondition", "effect"})
        return M.Action(self._name(name), values.get("parameters", ()), values.get("precondition"),
                        values.get("effect"), self._span(meta), tuple(unsupported))

    def task(self, meta: Any, c: list[Any]) -> M.Task:
        name, *props = c
        values, _, unsupported = self._props(f"task '{name}'", props, {"parameters"})
        for u in unsupported:
            self.diags.error(Kind.UNSUPPORTED, f"'{u.keyword}' is not supported in a task", u.span)
        return M.Task(self._name(name), values.get("parameters", ()), self._span(meta))

    def method(self, meta: Any, c: list[Any]) -> M.Method:
        name, *props = c
        owner = f"method '{name}'"
        allowed = {"parameters", "task", "precondition", "subtasks", "ordered-subtasks", "ordering", "constraints",
                   "probability"}
        values, _, unsupported = self._props(owner, props, allowed)
        span = self._span(meta)
        if "task" not in values:
            self.diags.error(Kind.MISSING_SECTION, f"{owner} has no ':task'", self._name(name).span)
        network = self._network(values, owner, span)
        probability, probability_span = values.get("probability", (None, None))
        return M.Method(self._name(name), values.get("parameters", ()), values.get("task"),
                        values.get("precondition"), network, span, tuple(unsupported), probability, probability_span)

    def domain(self, meta: Any, c: list[Any]) -> M.Domain:
        name, *items = c
        fields: dict[str, Any] = {"actions": [], "tasks": [], "methods": [], "unsupported": []}
        sections: dict[str, Span] = {}
        kinds = {M.Action: "actions", M.Task: "tasks", M.Method: "methods", M.Unsupported: "unsupported"}
        self._sections(items, fields, sections, kinds)
        for k in ("actions", "tasks", "methods", "unsupported"):
            fields[k] = tuple(fields[k])
        return M.Domain(name=self._name(name), path=self.path, sections=sections, **fields)

    # -- problem ------------------------------------------------------------------------------------
    def problem_domain(self, meta: Any, c: list[Token]) -> Prop:
        return Prop("domain_name", self._name(c[0]), self._span(meta))

    def htn(self, meta: Any, c: list[Prop]) -> Prop:
        span = self._span(meta)
        values, _, unsupported = self._props(":htn", c, {"parameters", "subtasks", "ordered-subtasks", "ordering",
                                                      "constraints"})
        for u in unsupported:
            self.diags.error(Kind.UNSUPPORTED, f"'{u.keyword}' is not supported in :htn", u.span)
        return Prop("htn", self._network(values, ":htn", span), span)

    def init(self, meta: Any, c: list[M.Formula]) -> Prop:
        facts: list[M.Fact] = []
        for f in c:
            fact = self._fact(f)
            if fact is not None:
                facts.append(fact)
        return Prop("init", tuple(facts), self._span(meta))

    def _fact(self, f: M.Formula) -> M.Fact | None:
        offset = self._offset(f.span)
        if isinstance(f, M.Atom) and f.pred.text != "=":
            return M.Fact(f.pred.text, tuple(a.text for a in f.args), offset)
        if isinstance(f, M.Numeric) and f.op == "=" and len(f.args) == 2 and isinstance(f.args[0], tuple) \
                and isinstance(f.args[1], float):
            head = f.args[0]
            return M.Fact(str(head[0]), tuple(str(a) for a in head[1:]), offset, f.args[1])
        kind = Kind.UNSUPPORTED
        what = "a negative or compound fact" if isinstance(f, M.Compound | M.Quantified) else "this fact"
        self.diags.error(kind, f"{what} is not supported in :init (the initial state lists true atoms)", f.span)
        return None

    def _offset(self, span: Span) -> int:
        if not self.starts:
            self.starts.extend(M.line_starts(self.text))
        return self.starts[span.line - 1] + span.col - 1 if span.line else 0

    def init_fast(self, meta: Any, c: list[Token]) -> Prop:
        tok = c[0]
        text = str(tok)
        base = tok.start_pos or 0
        start = text.lower().index(":init") + 5
        facts: list[M.Fact] = []
        append = facts.append
        for m in _FACT.finditer(text, start, len(text) - 1):
            g = m.lastindex
            if g is None:
                continue
            if g == 5:
                append(M.Fact(m.group(4), tuple(m.group(5).split()), base + m.start(), None, m.end() - m.start()))
            elif g == 3:
                value = m.group(3)
                try:
                    number = float(value)
                except ValueError:
                    self.diags.error(Kind.SYNTAX, f"expected a number, found '{value}'",
                                     self._at(base + m.start(3), len(value)))
                    continue
                append(M.Fact(m.group(1), tuple(m.group(2).split()), base + m.start(), number,
                              m.end() - m.start()))
            else:
                self.diags.error(Kind.UNSUPPORTED, "only atoms such as (pred a b) and (= (f a) 3) are supported "
                                 "in :init", self._at(base + m.start()))
        return Prop("init", tuple(facts), self._at(base))

    def goal_fast(self, meta: Any, c: list[Token]) -> Prop:
        tok = c[0]
        text = str(tok)
        base = tok.start_pos or 0
        start = text.lower().index("and", text.index("(", 1)) + 3
        parts: list[M.Formula] = []
        for m in _GOAL_ATOM.finditer(text, start, len(text)):
            if m.group(1) is None:
                continue
            off = base + m.start()
            pred_off = base + m.start(1)
            pred = M.Name(m.group(1), self._at(pred_off, len(m.group(1))))
            args = []
            pos = m.start(2)
            for a in m.group(2).split():
                pos = text.index(a, pos)
                args.append(M.Name(a, self._at(base + pos, len(a))))
                pos += len(a)
            if pred.text == "=":
                pred = M.Name("=", pred.span)
            parts.append(M.Atom(pred, tuple(args), self._at(off, m.end() - m.start())))
        return Prop("goal", M.Compound("and", tuple(parts), self._at(base)), self._at(base))

    def metric(self, meta: Any, c: list[Any]) -> Prop:
        span = self._span(meta)
        return Prop("metric", M.Numeric(str(c[0]).lower(), str(c[0]), tuple(c[1:]), span), span)

    def problem(self, meta: Any, c: list[Any]) -> M.Problem:
        name, *items = c
        fields: dict[str, Any] = {"unsupported": []}
        sections: dict[str, Span] = {}
        self._sections(items, fields, sections, {M.Unsupported: "unsupported"})
        fields["unsupported"] = tuple(fields["unsupported"])
        return M.Problem(name=self._name(name), path=self.path, text=self.text, sections=sections,
                         line_starts=self.starts, **fields)

    def start(self, meta: Any, c: list[Any]) -> Any:
        return c[0]


_STARTS_LIKE_PDDL = re.compile(r"(?:\s|;[^\n]*)*\(\s*define\s*\(\s*(?:domain|problem)\b", re.I)


def parse_pddl(text: str, path: str, diags: Diagnostics | None = None, fast: bool = True) -> M.Domain | M.Problem:
    """Parse one PDDL/HDDL file (a domain or a problem). Raises :class:`XcookError` on syntax errors.

    The recursive-descent reader (:mod:`~xcook.compiler.pddl.fastparse`) is tried first; when it gives up
    - on any error or construct outside its subset - the file is parsed with the reference LALR grammar,
    which reports the diagnostics. ``fast=False`` uses only the reference grammar.
    """
    try:
        return _parse(text, path, diags, fast)
    except RecursionError:  # the readers recurse per nesting level
        deep = _too_deep(text, path)
        if diags is not None:
            diags.items.append(deep)
        raise XcookError(deep) from None


def _parse(text: str, path: str, diags: Diagnostics | None, fast: bool) -> M.Domain | M.Problem:
    if fast and _STARTS_LIKE_PDDL.match(text):  # else the lazy LALR parser reports the error at once
        quiet = Diagnostics()
        try:
            got = read_fast(text, path, _ToModel(path, text, quiet))
        except Bail:
            pass
        else:
            if not quiet.items:
                return got
    own = diags is None
    diags = diags if diags is not None else Diagnostics()
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as err:
        kind, message, span = syntax_diagnostic(path, text, err)
        diags.error(kind, message, span)
        raise XcookError(diags.items) from None
    try:
        result: M.Domain | M.Problem = _ToModel(path, text, diags).transform(tree)
    except VisitError as err:  # a RecursionError (deep nesting) is reported by parse_pddl; else a bug
        raise err.orig_exc from None
    if own:
        diags.check()
    return result


MAX_NESTING = 100  # parentheses: IPC domains nest about 10 deep


def _too_deep(text: str, path: str) -> Diagnostic:
    """The diagnostic for a file nested too deeply to read, at the first parenthesis beyond MAX_NESTING."""
    depth, at = 0, 0
    for m in re.finditer(r";[^\n]*|[()]", text):
        if m.group() == "(":
            depth += 1
            if depth > MAX_NESTING:
                at = m.start()
                break
        elif m.group() == ")":
            depth -= 1
    line = text.count("\n", 0, at) + 1
    span = Span(path, line, at - (text.rfind("\n", 0, at) + 1) + 1)
    return Diagnostic(Kind.SYNTAX, f"expressions are nested too deeply to read (at most about {MAX_NESTING} "
                      "parentheses deep)", span)


def is_name(text: str) -> bool:
    return _NAME.match(text) is not None
