"""Pass 2 for PDDL/HDDL: resolve names and check a domain and a problem; build the symbol tables.

Stricter than the common Python parsers: undeclared predicates, tasks, types, objects and variables,
wrong arity and ill-typed arguments are errors with a position; unsupported requirements and constructs
are reported where they appear; a requirement that is used but not declared is a warning naming it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from xcook.compiler.pddl import model as M
from xcook.compiler.probability import in_range, wrong_sum
from xcook.diagnostics import Diagnostic, Diagnostics, Kind, Span

SUPPORTED = {":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
             ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
             ":conditional-effects", ":action-costs", ":hierarchy", ":method-preconditions", ":adl"}
KNOWN_UNSUPPORTED = {":numeric-fluents", ":fluents", ":object-fluents", ":durative-actions",
                     ":duration-inequalities", ":continuous-effects", ":derived-predicates",
                     ":timed-initial-literals", ":preferences", ":constraints", ":goal-utilities", ":time"}
IMPLIES = {
    ":adl": {":strips", ":typing", ":negative-preconditions", ":disjunctive-preconditions", ":equality",
             ":existential-preconditions", ":universal-preconditions", ":quantified-preconditions",
             ":conditional-effects"},
    ":quantified-preconditions": {":existential-preconditions", ":universal-preconditions"},
}
COST_OPS = {"increase", "decrease"}


@dataclass
class Symbols:
    """What a checked domain (and problem) declares, keyed by lower-case name."""

    domain: M.Domain
    parents: dict[str, set[str]] = field(default_factory=dict)  # type -> direct parents
    ancestors: dict[str, frozenset[str]] = field(default_factory=dict)  # type -> itself and all above
    predicates: dict[str, M.Predicate] = field(default_factory=dict)
    functions: dict[str, M.Predicate] = field(default_factory=dict)
    actions: dict[str, M.Action] = field(default_factory=dict)
    tasks: dict[str, M.Task] = field(default_factory=dict)
    methods: dict[str, list[M.Method]] = field(default_factory=dict)  # by task
    objects: dict[str, str] = field(default_factory=dict)  # object -> type (constants + problem objects)
    spelling: dict[str, str] = field(default_factory=dict)  # object key -> as the user wrote it
    declared: set[str] = field(default_factory=set)  # requirements, expanded
    used: dict[str, Span] = field(default_factory=dict)  # requirement -> first use
    _of_type: dict[tuple[str, ...], frozenset[str]] = field(default_factory=dict)

    def is_subtype(self, t: str, of: tuple[str, ...]) -> bool:
        anc = self.ancestors.get(t, frozenset((t, "object")))
        return any(o in anc for o in of)

    def compatible(self, a: tuple[str, ...], b: tuple[str, ...]) -> bool:
        """Two typed slots can hold the same object (one type is below the other)."""
        return any(self.is_subtype(x, b) for x in a) or any(self.is_subtype(y, a) for y in b)

    def objects_of(self, types: tuple[str, ...]) -> frozenset[str]:
        got = self._of_type.get(types)
        if got is None:
            got = frozenset(o for o, t in self.objects.items() if self.is_subtype(t, types))
            self._of_type[types] = got
        return got

    def reset_objects(self) -> None:
        self._of_type.clear()

    def for_problem(self) -> Symbols:
        """A copy whose problem-dependent tables (objects, requirements, uses) can grow independently;
        the domain's tables (types, predicates, actions, tasks, methods) are shared, never changed."""
        return Symbols(self.domain, self.parents, self.ancestors, self.predicates, self.functions, self.actions,
                       self.tasks, self.methods, dict(self.objects), dict(self.spelling), set(self.declared),
                       dict(self.used))


class _Checker:
    def __init__(self, domain: M.Domain, diags: Diagnostics) -> None:
        self.d, self.diags = domain, diags
        self.sym = Symbols(domain)

    # -- helpers ------------------------------------------------------------------------------------
    def use(self, requirement: str, span: Span) -> None:
        self.sym.used.setdefault(requirement, span)

    def requirements(self, reqs: tuple[M.Name, ...]) -> None:
        for r in reqs:
            k = r.key
            if k in SUPPORTED:
                self.sym.declared.add(k)
                self.sym.declared.update(IMPLIES.get(k, ()))
            elif k in KNOWN_UNSUPPORTED:
                self.diags.error(Kind.UNSUPPORTED, f"requirement '{r.text}' is not supported", r.span)
            else:
                self.diags.error(Kind.UNKNOWN_REQUIREMENT, f"'{r.text}' is not a PDDL/HDDL requirement", r.span)

    def types_of(self, typed: M.Typed) -> tuple[str, ...]:
        known = True
        for t in typed.types:
            self.use(":typing", t.span)
            if t.key != "object" and t.key not in self.sym.parents:
                self.diags.error(Kind.UNKNOWN_TYPE, f"type '{t.text}' is not declared in :types", t.span)
                known = False
        return typed.type_keys if known else ("object",)  # no follow-on type errors

    def params(self, params: tuple[M.Typed, ...], owner: str, outer: dict[str, tuple[str, ...]] | None = None,
               lenient: bool = False) -> dict[str, tuple[str, ...]]:
        scope = dict(outer or {})
        seen: set[str] = set()
        for p in params:
            if p.name.key in seen:
                report = self.diags.warning if lenient else self.diags.error
                report(Kind.DUPLICATE, f"parameter '{p.name.text}' given twice in {owner}", p.name.span)
            seen.add(p.name.key)
            scope[p.name.key] = self.types_of(p)
        return scope

    def term(self, t: M.Name, scope: dict[str, tuple[str, ...]], owner: str) -> tuple[str, ...] | None:
        if t.is_variable:
            if t.key not in scope:
                self.diags.error(Kind.UNKNOWN_VARIABLE, f"variable '{t.text}' is not a parameter of {owner}", t.span)
                return None
            return scope[t.key]
        typ = self.sym.objects.get(t.key)
        if typ is None:
            self.diags.error(Kind.UNKNOWN_OBJECT, f"'{t.text}' is not a declared object or constant", t.span)
            return None
        return (typ,)

    def args(self, what: str, name: M.Name, params: tuple[M.Typed, ...], args: tuple[M.Name, ...],
             scope: dict[str, tuple[str, ...]], owner: str, span: Span) -> None:
        if len(args) != len(params):
            self.diags.error(Kind.ARITY, f"{what} '{name.text}' takes {len(params)} argument"
                             f"{'' if len(params) == 1 else 's'}, {len(args)} given", span)
            return
        for a, p in zip(args, params, strict=True):
            got = self.term(a, scope, owner)
            if got is not None and not self.sym.compatible(got, p.type_keys):
                self.diags.error(Kind.ARG_TYPE, f"'{a.text}' ({'/'.join(got)}) cannot be the "
                                 f"{'/'.join(p.type_keys)} argument {p.name.text} of {what} '{name.text}'", a.span)

    # -- formulas -----------------------------------------------------------------------------------
    def formula(self, f: M.Formula | None, scope: dict[str, tuple[str, ...]], ctx: str, owner: str,
                negated: bool = False) -> None:
        if f is None:
            return
        effect = ctx == "effect"
        if isinstance(f, M.Atom):
            if f.pred.text == "=":
                self.use(":equality", f.span)
                for a in f.args:
                    self.term(a, scope, owner)
                if effect:
                    self.diags.error(Kind.UNSUPPORTED, "equality is not allowed in an effect", f.span)
                return
            pred = self.sym.predicates.get(f.pred.key)
            if pred is None:
                self.diags.error(Kind.UNKNOWN_FLUENT, f"predicate '{f.pred.text}' is not declared in :predicates",
                                 f.pred.span)
                for a in f.args:
                    self.term(a, scope, owner)
                return
            self.args("predicate", f.pred, pred.params, f.args, scope, owner, f.span)
        elif isinstance(f, M.Compound):
            if f.op == "and":
                for p in f.parts:
                    self.formula(p, scope, ctx, owner, negated)
            elif f.op == "not":
                inner = f.parts[0]
                if effect and not isinstance(inner, M.Atom):
                    self.diags.error(Kind.UNSUPPORTED, "'not' in an effect must wrap an atom", f.span)
                if not effect and not negated and not (isinstance(inner, M.Atom) and inner.pred.text == "="):
                    self.use(":negative-preconditions", f.span)
                self.formula(inner, scope, ctx, owner, not negated)
            elif f.op in ("or", "imply"):
                if effect:
                    self.diags.error(Kind.UNSUPPORTED, f"'{f.op}' is not allowed in an effect", f.span)
                self.use(":disjunctive-preconditions", f.span)
                for p in f.parts:
                    self.formula(p, scope, ctx, owner, negated)
            elif f.op == "when":
                if not effect:
                    self.diags.error(Kind.UNSUPPORTED, "'when' is only allowed in an effect", f.span)
                self.use(":conditional-effects", f.span)
                self.formula(f.parts[0], scope, "precondition", owner)
                self.formula(f.parts[1], scope, ctx, owner)
        elif isinstance(f, M.Quantified):
            qscope = self.params(f.variables, owner, scope)
            if f.op == "exists":
                if effect:
                    self.diags.error(Kind.UNSUPPORTED, "'exists' is not allowed in an effect", f.span)
                self.use(":existential-preconditions", f.span)
            else:
                self.use(":conditional-effects" if effect else ":universal-preconditions", f.span)
            self.formula(f.body, qscope, ctx, owner, negated)
        elif isinstance(f, M.Sortof):
            if ctx != "constraints":
                self.diags.error(Kind.UNSUPPORTED, "'sortof' is only allowed in method :constraints", f.span)
            if f.variable.key not in scope:
                self.diags.error(Kind.UNKNOWN_VARIABLE, f"variable '{f.variable.text}' is not a parameter of {owner}",
                                 f.variable.span)
            if f.type.key != "object" and f.type.key not in self.sym.parents:
                self.diags.error(Kind.UNKNOWN_TYPE, f"type '{f.type.text}' is not declared in :types", f.type.span)
        else:
            self.numeric(f, ctx)

    def numeric(self, f: M.Numeric, ctx: str) -> None:
        if ctx == "effect" and f.op in COST_OPS and len(f.args) == 2:
            head = f.args[0]
            if isinstance(head, tuple) and head and str(head[0]).lower() in self.sym.functions:
                self.use(":action-costs", f.span)
                return
            if isinstance(head, tuple) and head:
                self.diags.error(Kind.UNKNOWN_FLUENT, f"function '{head[0]}' is not declared in :functions", f.span)
                return
        self.diags.error(Kind.UNSUPPORTED, f"numeric '{f.text}' is not supported (only action costs: "
                         "(increase (total-cost) n) in effects)", f.span)

    # -- domain -------------------------------------------------------------------------------------
    def domain(self) -> Symbols:
        d, sym = self.d, self.sym
        self.requirements(d.requirements)
        for u in d.unsupported:
            self.diags.error(Kind.UNSUPPORTED, f"'{u.keyword}' is not supported", u.span)
        self.type_graph(d.types)
        self.declare_objects(d.constants, "constant")
        for p in d.predicates:
            if p.name.key in sym.predicates:
                self.diags.error(Kind.DUPLICATE, f"predicate '{p.name.text}' declared twice", p.name.span)
            sym.predicates[p.name.key] = p
            self.params(p.params, f"predicate '{p.name.text}'", lenient=True)  # names do not matter here
        for fn in d.functions:
            sym.functions[fn.name.key] = fn
            self.params(fn.params, f"function '{fn.name.text}'")
        if d.functions:
            self.use(":action-costs", d.sections["functions"])
        for a in d.actions:
            if a.name.key in sym.actions:
                self.diags.error(Kind.DUPLICATE, f"action '{a.name.text}' declared twice", a.name.span)
            sym.actions[a.name.key] = a
        for t in d.tasks:
            self.use(":hierarchy", t.name.span)
            if t.name.key in sym.tasks or t.name.key in sym.actions:
                self.diags.error(Kind.DUPLICATE, f"'{t.name.text}' is declared twice (as a task or an action)",
                                 t.name.span)
            sym.tasks[t.name.key] = t
            self.params(t.params, f"task '{t.name.text}'")
        for a in d.actions:
            owner = f"action '{a.name.text}'"
            for u in a.unsupported:
                self.diags.error(Kind.UNSUPPORTED, f"'{u.keyword}' is not supported in an action", u.span)
            scope = self.params(a.params, owner)
            self.formula(a.precondition, scope, "precondition", owner)
            self.formula(a.effect, scope, "effect", owner)
        names: set[str] = set()
        for m in d.methods:
            self.use(":hierarchy", m.name.span)
            if m.name.key in names:
                self.diags.error(Kind.DUPLICATE, f"method '{m.name.text}' declared twice", m.name.span)
            names.add(m.name.key)
            self.method(m)
        self.probabilities()
        return sym

    def probabilities(self) -> None:
        """xcook's `:probability` on methods: each in [0, 1]; a task's given ones sum to 1 when every
        method has one, to at most 1 otherwise (the others share the rest)."""
        for methods in self.sym.methods.values():
            given = [m for m in methods if m.probability is not None]
            bad = [m for m in given if not in_range(m.probability or 0.0)]
            for m in bad:
                self.diags.error(Kind.PROBABILITY_RANGE, f"probability {m.probability:g} of method '{m.name.text}' "
                                 "is outside [0, 1]", m.probability_span)
            if not given or bad:
                continue
            total = wrong_sum([m.probability or 0.0 for m in given], len(methods))
            if total is not None:
                task = methods[0].task.name.text if methods[0].task is not None else "?"
                self.diags.error(Kind.PROBABILITY_SUM, f"the probabilities of the methods of '{task}' sum to "
                                 f"{total:g}, not 1", given[0].probability_span)

    def type_graph(self, types: tuple[M.Typed, ...]) -> None:
        sym = self.sym
        for t in types:
            self.use(":typing", t.name.span)
            if t.name.key in sym.parents and t.name.key != "object":
                self.diags.error(Kind.DUPLICATE, f"type '{t.name.text}' declared twice", t.name.span)
            if t.name.key == "object" and any(k != "object" for k in t.type_keys):
                self.diags.error(Kind.UNKNOWN_TYPE, "the built-in type 'object' is the root of every type; it cannot "
                                 f"be declared a subtype of '{'/'.join(t.type_keys)}'", t.name.span)
                continue
            sym.parents.setdefault(t.name.key, set()).update(k for k in t.type_keys if k != t.name.key)
        sym.parents.setdefault("object", set()).discard("object")
        for t in types:
            for p in t.types:  # a parent named only after '-' is declared by that use (as in most parsers)
                sym.parents.setdefault(p.key, {"object"} if p.key != "object" else set())
        for tk in sym.parents:
            seen = {tk}
            todo = list(sym.parents[tk])
            while todo:
                x = todo.pop()
                if x == tk:
                    span = next((ty.name.span for ty in types if ty.name.key == tk), None)
                    self.diags.error(Kind.CYCLIC_ORDERING, f"type '{tk}' is its own ancestor", span)
                    break
                if x not in seen:
                    seen.add(x)
                    todo.extend(sym.parents.get(x, ()))
            seen.add("object")
            sym.ancestors[tk] = frozenset(seen)

    def declare_objects(self, objs: tuple[M.Typed, ...], what: str) -> None:
        for o in objs:
            types = self.types_of(o)
            if len(types) > 1:
                self.diags.error(Kind.UNSUPPORTED, f"{what} '{o.name.text}' with an 'either' type", o.name.span)
            if o.name.key in self.sym.objects:
                self.diags.error(Kind.DUPLICATE, f"{what} '{o.name.text}' declared twice", o.name.span)
            self.sym.objects[o.name.key] = types[0]
            self.sym.spelling[o.name.key] = o.name.text
        self.sym.reset_objects()

    def method(self, m: M.Method) -> None:
        owner = f"method '{m.name.text}'"
        for u in m.unsupported:
            self.diags.error(Kind.UNSUPPORTED, f"'{u.keyword}' is not supported in a method", u.span)
        scope = self.params(m.params, owner)
        if m.task is not None:
            task = self.sym.tasks.get(m.task.name.key)
            if task is None:
                self.diags.error(Kind.METHOD_FOR_UNKNOWN_TASK, f"{owner} decomposes '{m.task.name.text}', which is not "
                                 "a declared :task", m.task.name.span)
            else:
                self.args("task", m.task.name, task.params, m.task.args, scope, owner, m.task.span)
                self.sym.methods.setdefault(task.name.key, []).append(m)
        if m.precondition is not None:
            if not (isinstance(m.precondition, M.Compound) and not m.precondition.parts):
                self.use(":method-preconditions", m.precondition.span)
            self.formula(m.precondition, scope, "precondition", owner)
        self.network(m.network, scope, owner)

    def network(self, net: M.Network, scope: dict[str, tuple[str, ...]], owner: str) -> None:
        ids: dict[str, M.Subtask] = {}
        for st in net.subtasks:
            if st.id is not None:
                if st.id.key in ids:
                    self.diags.error(Kind.DUPLICATE, f"subtask id '{st.id.text}' used twice in {owner}", st.id.span)
                ids[st.id.key] = st
            self.call(st.call, scope, owner)
        edges: dict[str, set[str]] = {}
        for o in net.ordering:
            ok = True
            for n in (o.before, o.after):
                if n.key not in ids:
                    self.diags.error(Kind.UNKNOWN_SUBTASK_ID, f"'{n.text}' is not a subtask id of {owner}", n.span)
                    ok = False
            if ok:
                edges.setdefault(o.before.key, set()).add(o.after.key)
        cyc = _cycle(edges)
        if cyc is not None:
            span = next(o.span for o in net.ordering if o.before.key == cyc)
            self.diags.error(Kind.CYCLIC_ORDERING, f"the :ordering of {owner} is cyclic (through '{cyc}')", span)
        self.formula(net.constraints, scope, "constraints", owner)

    def call(self, c: M.Call, scope: dict[str, tuple[str, ...]], owner: str) -> None:
        target: M.Task | M.Action | None = self.sym.tasks.get(c.name.key) or self.sym.actions.get(c.name.key)
        if target is None:
            self.diags.error(Kind.UNKNOWN_TASK, f"'{c.name.text}' is neither a declared task nor an action",
                             c.name.span)
            for a in c.args:
                self.term(a, scope, owner)
            return
        what = "task" if isinstance(target, M.Task) else "action"
        self.args(what, c.name, target.params, c.args, scope, owner, c.span)

    # -- problem ------------------------------------------------------------------------------------
    def problem(self, p: M.Problem) -> None:
        sym, d = self.sym, self.d
        if p.domain_name is None:
            self.diags.error(Kind.MISSING_SECTION, f"problem '{p.name.text}' has no (:domain ...)", p.name.span)
        elif p.domain_name.key != d.name.key:
            self.diags.warning(Kind.DOMAIN_MISMATCH, f"problem '{p.name.text}' names domain '{p.domain_name.text}', "
                               f"but the domain file defines '{d.name.text}'", p.domain_name.span)
        self.requirements(p.requirements)
        for u in p.unsupported:
            self.diags.error(Kind.UNSUPPORTED, f"'{u.keyword}' is not supported", u.span)
        self.declare_objects(p.objects, "object")
        self.init(p)
        self.formula(p.goal, {}, "goal", "the goal")
        if p.metric is not None:
            m = p.metric
            ok = m.op == "minimize" and len(m.args) == 1 and isinstance(m.args[0], tuple) \
                and str(m.args[0][0]).lower() in sym.functions
            if not ok:
                self.diags.error(Kind.UNSUPPORTED, "only (:metric minimize (total-cost)) is supported", m.span)
        if p.htn is not None:
            self.use(":hierarchy", p.htn.span or p.name.span)
            scope = self.params(p.htn.params, ":htn")
            self.network(p.htn, scope, "the :htn")
        elif d.hierarchical:
            self.diags.error(Kind.MISSING_SECTION, f"problem '{p.name.text}' has no :htn, but its domain is "
                             "hierarchical", p.name.span)
        elif p.goal is None:
            self.diags.error(Kind.MISSING_SECTION, f"problem '{p.name.text}' has no :goal", p.name.span)

    def init(self, p: M.Problem) -> None:
        sym, diags = self.sym, self.diags
        objects = sym.objects
        slots = {k: tuple(sym.objects_of(t.type_keys) for t in pred.params) for k, pred in sym.predicates.items()}
        for f in p.init:
            if f.value is not None:
                fn = sym.functions.get(f.pred.lower())
                if fn is None:
                    diags.error(Kind.UNKNOWN_FLUENT, f"function '{f.pred}' is not declared in :functions",
                                p.span_at(f.offset, f.length))
                continue
            allowed = slots.get(f.pred.lower())
            if allowed is None:
                diags.error(Kind.UNKNOWN_FLUENT, f"predicate '{f.pred}' is not declared in :predicates",
                            p.span_at(p.text.find(f.pred, f.offset), len(f.pred)))
                continue
            if len(f.args) != len(allowed):
                n = len(allowed)
                diags.error(Kind.ARITY, f"predicate '{f.pred}' takes {n} argument{'' if n == 1 else 's'}, "
                            f"{len(f.args)} given", p.span_at(f.offset, f.length))
                continue
            for i, (a, ok) in enumerate(zip(f.args, allowed, strict=True)):
                k = a.lower()
                if k in ok:
                    continue
                where = p.span_at(_find_word(p.text, a, f.offset), len(a))
                if k not in objects:
                    diags.error(Kind.UNKNOWN_OBJECT, f"'{a}' is not a declared object or constant", where)
                else:
                    pred = sym.predicates[f.pred.lower()]
                    diags.error(Kind.ARG_TYPE, f"'{a}' ({objects[k]}) cannot be the "
                                f"{'/'.join(pred.params[i].type_keys)} argument {pred.params[i].name.text} of "
                                f"predicate '{f.pred}'", where)

    def warn_undeclared(self) -> None:
        for req, span in sorted(self.sym.used.items(), key=lambda kv: (kv[1].line, kv[1].col)):
            if req == ":strips" or req in self.sym.declared:
                continue
            self.diags.warning(Kind.UNDECLARED_REQUIREMENT, f"requirement '{req}' is used but not declared in "
                               ":requirements", span)


def _find_word(text: str, word: str, start: int) -> int:
    i = text.find(word, start + 1)
    while i > 0 and (text[i - 1].isalnum() or text[i - 1] in "-_?"):
        i = text.find(word, i + 1)
    return i if i >= 0 else start


def _cycle(edges: dict[str, set[str]]) -> str | None:
    state: dict[str, int] = {}

    def visit(n: str) -> str | None:
        state[n] = 1
        for m in edges.get(n, ()):
            if state.get(m) == 1:
                return m
            if m not in state:
                found = visit(m)
                if found is not None:
                    return found
        state[n] = 2
        return None

    for n in list(edges):
        if n not in state:
            found = visit(n)
            if found is not None:
                return found
    return None


def check_domain(domain: M.Domain, diags: Diagnostics) -> Symbols:
    c = _Checker(domain, diags)
    sym = c.domain()
    c.warn_undeclared()
    return sym


def check_pair(domain: M.Domain, problem: M.Problem, diags: Diagnostics) -> Symbols:
    """Check a domain and one of its problems; the symbols include the problem's objects."""
    return check_problem(check_domain_part(domain), problem, diags)


@dataclass(frozen=True)
class DomainCheck:
    """A domain checked on its own, reusable for each of its problems (see ``pipeline.load``'s cache)."""

    symbols: Symbols
    diagnostics: tuple[Diagnostic, ...]

    @property
    def ok(self) -> bool:
        return not any(d.severity == "error" for d in self.diagnostics)


def check_domain_part(domain: M.Domain) -> DomainCheck:
    """The domain half of :func:`check_pair` (without the final undeclared-requirement warnings)."""
    diags = Diagnostics()
    sym = _Checker(domain, diags).domain()
    return DomainCheck(sym, tuple(diags.items))


def check_problem(dc: DomainCheck, problem: M.Problem, diags: Diagnostics) -> Symbols:
    """Check a problem against a checked domain; report the domain's diagnostics first, as check_pair does."""
    diags.extend(list(dc.diagnostics))
    c = _Checker(dc.symbols.domain, diags)
    c.sym = dc.symbols.for_problem()
    c.problem(problem)
    c.warn_undeclared()
    return c.sym
