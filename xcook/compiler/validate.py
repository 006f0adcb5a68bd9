"""Pass 3: validate a resolved spec - the HTN checks (arity, types, networks, probabilities, termination,
requirements), calling :mod:`xcook.compiler.extensions` for xcook's own properties at each declaration.
Appends every problem found to the diagnostics; never raises."""

from __future__ import annotations

from xcook.compiler import spec as S
from xcook.compiler.extensions import (
    actions_only,
    check_action,
    check_names,
    check_phrases,
    check_problem,
    duplicate_stations,
)
from xcook.compiler.graphs import find_cycle, on_cycles
from xcook.compiler.probability import in_range, wrong_sum
from xcook.compiler.resolve import Scope, Symbols, an, key, term_type
from xcook.diagnostics import Diagnostics, Kind, Span

REQUIREMENTS = frozenset({":strips", ":typing", ":negative-preconditions", ":equality", ":hierarchy",
                          ":method-preconditions", ":xcook"})


def validate(spec: S.Spec, sym: Symbols, diags: Diagnostics) -> None:
    d, p = spec.domain, spec.problem
    if key(p.domain) != key(d.name) and p.domain != "?":
        diags.error(Kind.UNKNOWN_OBJECT, f"the problem is for domain '{p.domain}', the spec defines '{d.name}'",
                    p.at("domain"))
    for req in d.requirements:
        if req.casefold() not in REQUIREMENTS:
            diags.warning(Kind.UNKNOWN_REQUIREMENT, f"unknown requirement '{req}' (xcook specs understand "
                          f"{' '.join(sorted(REQUIREMENTS))})", d.at("requirements"))
    for action in d.actions:
        _action(action, sym, diags)
    for m in d.methods:
        _method(m, sym, diags)
    check_phrases(d, diags)
    _probabilities(sym, diags)
    _problem(p, sym, diags)
    check_names(p, sym, diags)
    _termination(spec, sym, diags)
    _requirements(spec, diags)
    duplicate_stations(sym, diags)


# -- terms and literals ---------------------------------------------------------------------------

def check_args(what: str, params: list[S.TypedName], args: list[S.Term], span: Span | None, scope: Scope,
               sym: Symbols, diags: Diagnostics) -> None:
    if len(args) != len(params):
        diags.error(Kind.ARITY, f"{what} takes {len(params)} argument{'s' * (len(params) != 1)}, "
                                f"{len(args)} given", span)
    for arg, prm in zip(args, params, strict=False):
        want = key(prm.type)
        typ = term_type(arg, scope, sym, diags, station=sym.is_subtype(want, "station"))
        if typ is None or sym.is_unknown(typ) or sym.is_unknown(want) or key(arg.name) in sym.clashing:
            continue  # the unknown type (or the name declared as two things) is reported once
        if not sym.is_subtype(typ, want) and not (arg.is_variable and sym.is_subtype(want, typ)):
            diags.error(Kind.ARG_TYPE, f"argument '{arg.name}' of {what} is {an(typ)}, expected {an(prm.type)}",
                        arg.span)


def check_literal(lit: S.Literal, scope: Scope, sym: Symbols, diags: Diagnostics, ground: bool = False) -> None:
    if lit.predicate == "=":
        for arg in lit.args:
            term_type(arg, scope, sym, diags)
        return
    pred = sym.predicates.get(key(lit.predicate))
    if pred is None:
        diags.error(Kind.UNKNOWN_FLUENT, f"unknown fluent '{lit.predicate}'", lit.at("predicate"))
        return
    if ground:
        for arg in lit.args:
            if arg.is_variable:
                diags.error(Kind.UNKNOWN_VARIABLE, f"a variable '{arg.name}' in a ground fact", arg.span)
    check_args(f"fluent '{lit.predicate}'", pred.parameters, lit.args, lit.span, scope, sym, diags)


# -- domain -----------------------------------------------------------------------------------------

def _action(action: S.Action, sym: Symbols, diags: Diagnostics) -> None:
    scope = Scope(action.parameters)
    check_action(action, scope, sym, diags)
    for lit in [*action.precondition, *action.effect]:
        check_literal(lit, scope, sym, diags)
    for lit in action.effect:
        if lit.predicate == "=":
            diags.error(Kind.BAD_VALUE, "an effect cannot be an equality", lit.span)


def _method(m: S.Method, sym: Symbols, diags: Diagnostics) -> None:
    scope = Scope(m.parameters)
    task = sym.tasks.get(key(m.task.name))
    if task is not None:
        check_args(f"task '{m.task.name}'", task.parameters, m.task.args, m.task.span, scope, sym, diags)
    if m.probability is not None and not in_range(m.probability):
        diags.error(Kind.PROBABILITY_RANGE, f"probability {m.probability:g} of method '{m.name}' is outside [0, 1]",
                    m.at("probability"))
    for lit in m.precondition:
        check_literal(lit, scope, sym, diags)
    network(f"method '{m.name}'", m.subtasks, m.ordering, scope, sym, diags)
    if not m.subtask:
        actions_only(m, sym, diags)
    _unused_parameters(m, sym, diags)


def _unused_parameters(m: S.Method, sym: Symbols, diags: Diagnostics) -> None:
    """A parameter nothing mentions is still enumerated: one copy of the method per object of its type."""
    terms = [*m.task.args, *(a for st in m.subtasks for a in st.task.args),
             *(a for lit in m.precondition for a in lit.args)]
    used = {key(t.name) for t in terms if t.is_variable}
    for prm in m.parameters:
        typ = key(prm.type)
        if key(prm.name) in used or typ == "agent" or sym.is_unknown(typ):
            continue  # an agent parameter is left to the planner, not enumerated
        n = len(sym.objects_of(typ))
        if n > 1:
            diags.warning(Kind.UNUSED_PARAMETER,
                          f"parameter '{prm.name}' of method '{m.name}' is used nowhere, yet the method is "
                          f"grounded once per {prm.type} ({n} objects): its Or node gets {n} identical branches",
                          prm.span)


def network(owner: str, subtasks: list[S.Subtask], ordering: list[S.Ordering], scope: Scope, sym: Symbols,
            diags: Diagnostics) -> None:
    ids: dict[str, S.Subtask] = {}
    for st in subtasks:
        call = st.task
        if key(call.name) in sym.actions:
            check_args(f"action '{call.name}'", sym.actions[key(call.name)].parameters, call.args, call.span,
                       scope, sym, diags)
        elif key(call.name) in sym.tasks:
            check_args(f"task '{call.name}'", sym.tasks[key(call.name)].parameters, call.args, call.span,
                       scope, sym, diags)
        else:
            diags.error(Kind.UNKNOWN_TASK, f"unknown task or action '{call.name}'", call.at("name"))
        if st.id is not None:
            if key(st.id) in ids:
                diags.error(Kind.DUPLICATE, f"subtask id '{st.id}' is used twice in {owner}", st.at("id"))
            ids[key(st.id)] = st
    for o in ordering:
        for which in ("before", "after"):
            name = getattr(o, which)
            if key(name) not in ids:
                diags.error(Kind.UNKNOWN_SUBTASK_ID, f"the ordering names unknown subtask id '{name}'", o.at(which))
    cycle = find_cycle((key(o.before), key(o.after)) for o in ordering)
    if cycle is None:
        return
    names = " < ".join([a for a, _ in cycle] + [cycle[0][0]])
    where = next((o.span for o in ordering if key(o.before) == cycle[0][0]), None)
    diags.error(Kind.CYCLIC_ORDERING, f"the ordering of {owner} is cyclic: {names}", where)


def _probabilities(sym: Symbols, diags: Diagnostics) -> None:
    for methods in sym.methods.values():
        given = [m.probability for m in methods if m.probability is not None]
        if not given or not all(in_range(p) for p in given):
            continue
        total = wrong_sum(given, len(methods))
        if total is not None:
            task = methods[0].task.name
            first = next(m for m in methods if m.probability is not None)
            diags.error(Kind.PROBABILITY_SUM,
                        f"the probabilities of the methods of '{task}' sum to {total:g}, not 1",
                        first.at("probability"))


# -- problem ----------------------------------------------------------------------------------------

def _problem(p: S.Problem, sym: Symbols, diags: Diagnostics) -> None:
    scope = Scope([])
    for lit in p.init:
        if lit.negated or lit.predicate == "=":
            diags.error(Kind.BAD_VALUE, "the initial state lists true facts only", lit.span)
            continue
        check_literal(lit, scope, sym, diags, ground=True)
    for lit in p.goal:
        check_literal(lit, scope, sym, diags, ground=True)
    if p.htn is None:
        diags.error(Kind.MISSING_SECTION, "the problem has no root task network '(:htn ...)'", p.span)
    else:
        net_scope = Scope(p.htn.parameters)
        network(":htn", p.htn.subtasks, p.htn.ordering, net_scope, sym, diags)
    check_problem(p, sym, diags)


def _requirements(spec: S.Spec, diags: Diagnostics) -> None:
    """As in PDDL: a negative precondition needs ``:negative-preconditions``, an equality ``:equality``
    (a warning at the first use, like the PDDL checker's)."""
    declared = {r.casefold() for r in spec.domain.requirements}
    d, p = spec.domain, spec.problem
    conditions = [*(lit for a in d.actions for lit in a.precondition),
                  *(lit for m in d.methods for lit in m.precondition), *p.goal]
    negative = [lit for lit in conditions if lit.negated and lit.predicate != "="]
    equality = [lit for lit in conditions if lit.predicate == "="]
    for req, what, uses in ((":negative-preconditions", "a negative precondition", negative),
                            (":equality", "an equality", equality)):
        if uses and req not in declared:
            first = min(uses, key=lambda lit: (lit.span.line, lit.span.col) if lit.span else (0, 0))
            diags.warning(Kind.UNDECLARED_REQUIREMENT,
                          f"{what} needs the requirement '{req}', which ':requirements' does not declare", first.span)


# -- termination ------------------------------------------------------------------------------------

def _termination(spec: S.Spec, sym: Symbols, diags: Diagnostics) -> None:
    """A task terminates when one of its methods has only terminating subtasks (a least fixpoint)."""
    done = set(sym.actions)
    changed = True
    while changed:
        changed = False
        for name, methods in sym.methods.items():
            if name not in done and any(all(key(s.task.name) in done for s in m.subtasks) for m in methods):
                done.add(name)
                changed = True
    on_cycle = on_cycles((task_key, key(s.task.name)) for task_key, methods in sym.methods.items()
                         for m in methods for s in m.subtasks
                         if key(s.task.name) in sym.tasks and task_key not in done and key(s.task.name) not in done)
    for task_key, task in sym.tasks.items():
        if task_key in done:
            continue
        if task_key not in sym.methods:
            diags.error(Kind.NO_METHOD, f"task '{task.name}' has no method", task.span)
        elif task_key in on_cycle:
            diags.error(Kind.ENDLESS_RECURSION,
                        f"every method of task '{task.name}' recurses: its decomposition cannot end", task.span)
