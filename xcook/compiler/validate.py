"""Pass 3: validate a resolved spec. Appends every problem found to the diagnostics; never raises."""

from __future__ import annotations

import math

import networkx as nx

from xcook.compiler import spec as S
from xcook.compiler.layout import COUNTER, FLOOR, reachable_floor, read_grid
from xcook.compiler.resolve import Symbols, key
from xcook.diagnostics import Diagnostics, Kind, Span

PROBABILITY_TOLERANCE = 1e-6
REQUIREMENTS = frozenset({":strips", ":typing", ":negative-preconditions", ":equality", ":hierarchy",
                          ":method-preconditions", ":xcook"})


class Scope:
    """Variables in scope (a parameter list) with their types."""

    def __init__(self, params: list[S.TypedName]) -> None:
        self.types = {key(p.name): key(p.type) for p in params}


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
    _probabilities(sym, diags)
    _problem(p, sym, diags)
    _termination(spec, sym, diags)


# -- terms and literals ---------------------------------------------------------------------------

def term_type(term: S.Term, scope: Scope, sym: Symbols, diags: Diagnostics) -> str | None:
    k = key(term.name)
    if term.is_variable:
        if k not in scope.types:
            diags.error(Kind.UNKNOWN_VARIABLE, f"unknown variable '{term.name}'", term.span)
            return None
        return scope.types[k]
    if k not in sym.objects:
        diags.error(Kind.UNKNOWN_OBJECT, f"unknown object '{term.name}'", term.span)
        return None
    return sym.objects[k]


def check_args(what: str, params: list[S.TypedName], args: list[S.Term], span: Span | None, scope: Scope,
               sym: Symbols, diags: Diagnostics) -> None:
    if len(args) != len(params):
        diags.error(Kind.ARITY, f"{what} takes {len(params)} argument{'s' * (len(params) != 1)}, "
                                f"{len(args)} given", span)
    for arg, prm in zip(args, params, strict=False):
        typ = term_type(arg, scope, sym, diags)
        want = key(prm.type)
        if typ is not None and not sym.is_subtype(typ, want) and not (arg.is_variable and sym.is_subtype(want, typ)):
            diags.error(Kind.ARG_TYPE, f"argument '{arg.name}' of {what} is a {typ}, expected a {prm.type}", arg.span)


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

def acting_param(action: S.Action, sym: Symbols) -> S.TypedName | None:
    """The parameter that is the acting agent: ``:agent ?x`` or the first parameter of type agent."""
    if action.agent is not None:
        return next((p for p in action.parameters if key(p.name) == key(action.agent)), None)
    return next((p for p in action.parameters if sym.is_subtype(key(p.type), "agent")), None)


def _action(action: S.Action, sym: Symbols, diags: Diagnostics) -> None:
    scope = Scope(action.parameters)
    if action.agent is not None:
        actor = acting_param(action, sym)
        if actor is None:
            diags.error(Kind.UNKNOWN_VARIABLE, f"':agent {action.agent}' is not a parameter", action.at("agent"))
        elif not sym.is_subtype(key(actor.type), "agent"):
            diags.error(Kind.ARG_TYPE, f"the acting agent '{action.agent}' is a {actor.type}, not an agent",
                        action.at("agent"))
    elif acting_param(action, sym) is None:
        diags.error(Kind.UNKNOWN_AGENT, f"action '{action.name}' has no parameter of type agent (the actor)",
                    action.span)
    for name in action.agents or []:
        if key(name) not in sym.agents:
            diags.error(Kind.UNKNOWN_AGENT, f"unknown agent '{name}'", action.at(f"agents.{name}"))
    for name, seconds in action.duration.items():
        where = action.spans.get(f"duration.{name}", action.at("duration"))
        if name != "*" and key(name) not in sym.agents:
            diags.error(Kind.UNKNOWN_AGENT, f"unknown agent '{name}' in the duration", where)
        if not math.isfinite(seconds) or seconds <= 0:
            diags.error(Kind.BAD_DURATION, f"duration {seconds:g} of '{action.name}' for '{name}' is not positive",
                        where)
    if action.passive and not action.duration:
        diags.error(Kind.MISSING_DURATION, f"passive process '{action.name}' has no ':duration' (how long it runs "
                    "after its agent starts it)", action.at("passive"))
    elif action.passive and len(set(action.duration.values())) > 1:
        diags.error(Kind.BAD_DURATION, f"passive process '{action.name}' runs on its own: give one ':duration' for "
                    "every agent", action.at("duration"))
    elif "*" not in action.duration:
        allowed = action.agents if action.agents is not None else [a.name for a in sym.agents.values()]
        given = {key(n) for n in action.duration}
        for agent in allowed:
            if key(agent) in sym.agents and key(agent) not in given:
                diags.error(Kind.MISSING_DURATION,
                            f"agent '{agent}' may perform '{action.name}' but has no duration for it",
                            action.at("duration"))
    if action.location is not None:
        loc = action.location
        if loc.is_variable:
            typ = term_type(loc, scope, sym, diags)
            if typ is not None and not sym.is_subtype(typ, "station"):
                diags.error(Kind.ARG_TYPE, f"the location '{loc.name}' is a {typ}, not a station", loc.span)
        elif key(loc.name) not in sym.stations:
            diags.error(Kind.UNKNOWN_STATION, f"unknown station '{loc.name}'", loc.span)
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
    if m.probability is not None and not (0.0 <= m.probability <= 1.0):
        diags.error(Kind.PROBABILITY_RANGE, f"probability {m.probability:g} of method '{m.name}' is outside [0, 1]",
                    m.at("probability"))
    for lit in m.precondition:
        check_literal(lit, scope, sym, diags)
    network(f"method '{m.name}'", m.subtasks, m.ordering, scope, sym, diags)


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
    g = nx.DiGraph()
    for o in ordering:
        for which in ("before", "after"):
            name = getattr(o, which)
            if key(name) not in ids:
                diags.error(Kind.UNKNOWN_SUBTASK_ID, f"the ordering names unknown subtask id '{name}'", o.at(which))
        g.add_edge(key(o.before), key(o.after))
    try:
        cycle = nx.find_cycle(g)
    except nx.NetworkXNoCycle:
        return
    names = " < ".join([a for a, _ in cycle] + [cycle[0][0]])
    where = next((o.span for o in ordering if key(o.before) == cycle[0][0]), None)
    diags.error(Kind.CYCLIC_ORDERING, f"the ordering of {owner} is cyclic: {names}", where)


def _probabilities(sym: Symbols, diags: Diagnostics) -> None:
    for methods in sym.methods.values():
        given = [m.probability for m in methods if m.probability is not None]
        if not given or any(not (0.0 <= p <= 1.0) for p in given):
            continue
        total = sum(given)
        all_given = len(given) == len(methods)
        too_much = total > 1.0 + PROBABILITY_TOLERANCE
        if (all_given and abs(total - 1.0) > PROBABILITY_TOLERANCE) or (not all_given and too_much):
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
    if not p.agents:
        diags.error(Kind.MISSING_SECTION, "the problem declares no agents '(:agents ...)'", p.span)
    for ag in p.agents:
        if ag.speed <= 0 or not math.isfinite(ag.speed):
            diags.error(Kind.BAD_VALUE, f"speed {ag.speed:g} of agent '{ag.name}' is not positive", ag.at("speed"))
    _layout(p, sym, diags)
    _capacities(p, diags)


def _capacities(p: S.Problem, diags: Diagnostics) -> None:
    for st in p.stations:
        c = st.capacity
        if c is not None and (not math.isfinite(c) or c < 1 or c != int(c)):
            diags.error(Kind.BAD_VALUE, f"capacity {c:g} of station '{st.name}' is not a positive whole number "
                        "(how many processes it runs at once)", st.at("capacity"))


def _layout(p: S.Problem, sym: Symbols, diags: Diagnostics) -> None:
    row_span = [p.spans.get(f"layout.{i}", p.at("layout")) for i in range(len(p.layout))]
    if not p.layout:
        diags.error(Kind.MISSING_SECTION, "the problem has no '(:layout ...)'", p.span)
        return
    station_symbols: dict[str, S.StationDecl] = {}
    for st in p.stations:
        if len(st.symbol) != 1 or st.symbol in COUNTER or st.symbol in FLOOR:
            diags.error(Kind.BAD_VALUE, f"station symbol '{st.symbol}' must be one character other than X # . or space",
                        st.at("symbol"))
            continue
        if st.symbol in station_symbols:
            diags.error(Kind.DUPLICATE, f"layout symbol '{st.symbol}' is used by two stations", st.at("symbol"))
        station_symbols[st.symbol] = st
    start_symbols: dict[str, S.AgentDecl] = {}
    for ag in p.agents:
        if ag.start is None:
            diags.error(Kind.AGENT_START, f"agent '{ag.name}' has no ':start' cell", ag.span)
        elif len(ag.start) != 1 or ag.start in station_symbols or ag.start in COUNTER:
            diags.error(Kind.AGENT_START, f"start symbol '{ag.start}' of '{ag.name}' must be a free layout character",
                        ag.at("start"))
        else:
            start_symbols[ag.start] = ag
    width = len(p.layout[0])
    for i, row in enumerate(p.layout):
        span = row_span[i]
        if len(row) != width:
            diags.error(Kind.LAYOUT_NOT_RECTANGULAR,
                        f"layout row {i + 1} has {len(row)} cells, the first row has {width}", span)
        for c, ch in enumerate(row):
            if ch not in COUNTER and ch not in FLOOR and ch not in station_symbols and ch not in start_symbols:
                at = Span(span.path, span.line, span.col + 1 + c) if span else None
                diags.error(Kind.LAYOUT_UNKNOWN_SYMBOL, f"unknown layout symbol '{ch}'", at)
    grid = read_grid(p.layout, set(station_symbols), set(start_symbols))
    reach: set[tuple[int, int]] = set()
    for symbol, ag in start_symbols.items():
        if symbol not in grid.start_cells:
            diags.error(Kind.AGENT_START, f"start symbol '{symbol}' of '{ag.name}' is not on the layout",
                        ag.at("start"))
        else:
            reach |= reachable_floor(grid, grid.start_cells[symbol])
    for symbol, st in station_symbols.items():
        if symbol not in grid.station_cells:
            diags.error(Kind.STATION_NOT_ON_LAYOUT, f"station '{st.name}' ('{symbol}') is not on the layout", st.span)
        elif start_symbols and not set(grid.access_cells(symbol)) & reach:
            diags.error(Kind.STATION_UNREACHABLE,
                        f"station '{st.name}' cannot be reached from any agent's floor", st.span)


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
    uses = nx.DiGraph()
    for task_key, methods in sym.methods.items():
        for m in methods:
            for s in m.subtasks:
                if key(s.task.name) in sym.tasks:
                    uses.add_edge(task_key, key(s.task.name))
    stuck = uses.subgraph([t for t in uses if t not in done])
    on_cycle = {t for comp in nx.strongly_connected_components(stuck) for t in comp
                if len(comp) > 1 or stuck.has_edge(t, t)}
    for task_key, task in sym.tasks.items():
        if task_key in done:
            continue
        if task_key not in sym.methods:
            diags.error(Kind.NO_METHOD, f"task '{task.name}' has no method", task.span)
        elif task_key in on_cycle:
            diags.error(Kind.ENDLESS_RECURSION,
                        f"every method of task '{task.name}' recurses: its decomposition cannot end", task.span)
