"""Pass 3: validate a resolved spec. Appends every problem found to the diagnostics; never raises."""

from __future__ import annotations

import math
import re

from xcook.compiler import spec as S
from xcook.compiler.graphs import find_cycle, on_cycles
from xcook.compiler.layout import COUNTER, FLOOR, reachable_floor, read_grid
from xcook.compiler.probability import in_range, wrong_sum
from xcook.compiler.resolve import Symbols, an, key
from xcook.diagnostics import Diagnostics, Kind, Span
from xcook.inputs import MAX_SECONDS, MAX_SPEED, MIN_SPEED, TICK_SECONDS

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
    for kind, items in (("predicate", d.predicates), ("action", d.actions), ("task", d.tasks),
                        ("method", d.methods)):
        for item in items:
            _phrase(f"{kind} '{item.name}'", item, diags)
    _probabilities(sym, diags)
    _problem(p, sym, diags)
    _names(p, sym, diags)
    _termination(spec, sym, diags)
    _requirements(spec, diags)
    _duplicate_stations(sym, diags)


# -- phrases ---------------------------------------------------------------------------------------

PHRASE_VARIABLE = re.compile(r"\?[a-z][a-z0-9_\-]*", re.I)


def _phrase(owner: str, item: S.Predicate | S.Action | S.Task | S.Method, diags: Diagnostics) -> None:
    """A phrase is text with the declaration's own ``?variables`` (each located where it is written)."""
    if item.phrase is None:
        return
    at = item.spans.get("phrase")
    if not item.phrase.strip():
        diags.error(Kind.BAD_VALUE, f"the phrase of {owner} is empty (leave it out, and xcook derives one "
                    "from the names)", at or item.span)
        return
    params = {key(p.name) for p in item.parameters}
    for m in PHRASE_VARIABLE.finditer(item.phrase):
        if key(m.group()) not in params:
            known = ", ".join(p.name for p in item.parameters) or "none"
            where = Span(at.path, at.line, at.col + m.start(), at.line, at.col + m.end()) if at else item.span
            diags.error(Kind.UNKNOWN_VARIABLE, f"unknown variable '{m.group()}' in the phrase of {owner} "
                        f"(its parameters: {known})", where)


def _names(p: S.Problem, sym: Symbols, diags: Diagnostics) -> None:
    for obj, text in p.names.items():
        if key(obj) not in sym.objects:
            diags.error(Kind.UNKNOWN_OBJECT, f"a display name for unknown object '{obj}'",
                        p.spans.get(f"names.{obj}.key", p.at("names")))
        elif not text.strip():
            diags.error(Kind.BAD_VALUE, f"the display name of '{obj}' is empty", p.spans.get(f"names.{obj}",
                                                                                            p.at("names")))


# -- terms and literals ---------------------------------------------------------------------------

def term_type(term: S.Term, scope: Scope, sym: Symbols, diags: Diagnostics, station: bool = False) -> str | None:
    """The type of a term; None (reported) when it is unknown. ``station``: a station is expected here."""
    k = key(term.name)
    if term.is_variable:
        if k not in scope.types:
            diags.error(Kind.UNKNOWN_VARIABLE, f"unknown variable '{term.name}'", term.span)
            return None
        return scope.types[k]
    if k not in sym.objects:
        if station and sym.duplicate_stations:  # a consequence: reported with the duplicate station
            sym.unresolved_stations[term.name] = sym.unresolved_stations.get(term.name, 0) + 1
        else:
            diags.error(Kind.UNKNOWN_OBJECT, f"unknown object '{term.name}'", term.span)
        return None
    return sym.objects[k]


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
            diags.error(Kind.ARG_TYPE, f"the acting agent '{action.agent}' is {an(actor.type)}, not an agent",
                        action.at("agent"))
    elif acting_param(action, sym) is None:
        diags.error(Kind.UNKNOWN_AGENT, f"action '{action.name}' has no parameter of type agent (the actor)",
                    action.span)
    if action.agents is not None and not action.agents:
        diags.error(Kind.BAD_VALUE, f"the agents list of action '{action.name}' is empty, so nobody may perform it; "
                    "name who may, or leave the list out to let every agent act",
                    action.at("agents"))
    for name in action.agents or []:
        if key(name) not in sym.agents:
            diags.error(Kind.UNKNOWN_AGENT, f"unknown agent '{name}'", action.at(f"agents.{name}"))
    allowed = action.agents if action.agents is not None else [a.name for a in sym.agents.values()]
    given = {key(n) for n in action.duration}
    missing = [a for a in allowed if key(a) in sym.agents and key(a) not in given] if "*" not in given else []
    unknown = [n for n in action.duration if n != "*" and key(n) not in sym.agents]
    for name, seconds in action.duration.items():
        where = action.spans.get(f"duration.{name}", action.at("duration"))
        if name in unknown:  # one misspelt name is one mistake: the agent left without a duration is named here
            hint = f" (did you mean '{missing[0]}'? it has no duration)" if len(missing) == len(unknown) == 1 else ""
            diags.error(Kind.UNKNOWN_AGENT, f"unknown agent '{name}' in the duration{hint}", where)
        if not math.isfinite(seconds) or seconds <= 0:
            diags.error(Kind.BAD_DURATION, f"duration {seconds:g} of '{action.name}' for '{name}' is not a positive, "
                        "finite number of seconds", where)
        elif not TICK_SECONDS <= seconds <= MAX_SECONDS:
            diags.error(Kind.BAD_DURATION, f"duration {seconds:g} s of '{action.name}' for '{name}' is outside "
                        f"[{TICK_SECONDS:g}, {MAX_SECONDS:g}] s (one planner tick to about 11 days)", where)
    if action.passive and not action.duration:
        diags.error(Kind.MISSING_DURATION, f"passive process '{action.name}' has no ':duration' (how long it runs "
                    "after its agent starts it)", action.at("passive"))
    elif action.passive and len(set(action.duration.values())) > 1:
        diags.error(Kind.BAD_DURATION, f"passive process '{action.name}' runs on its own: give one ':duration' for "
                    "every agent", action.at("duration"))
    elif not unknown:
        for agent in missing:
            message = f"agent '{agent}' may perform '{action.name}' but has no duration for it"
            diags.error(Kind.MISSING_DURATION, message, action.at("duration"))
    if action.location is not None:
        loc = action.location
        if loc.is_variable:
            typ = term_type(loc, scope, sym, diags)
            if typ is not None and not sym.is_unknown(typ) and not sym.is_subtype(typ, "station"):
                diags.error(Kind.ARG_TYPE, f"the location '{loc.name}' is {an(typ)}, not a station", loc.span)
        elif key(loc.name) not in sym.stations:
            if sym.duplicate_stations:  # a consequence: reported with the duplicate station
                sym.unresolved_stations[loc.name] = sym.unresolved_stations.get(loc.name, 0) + 1
            else:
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
    if m.probability is not None and not in_range(m.probability):
        diags.error(Kind.PROBABILITY_RANGE, f"probability {m.probability:g} of method '{m.name}' is outside [0, 1]",
                    m.at("probability"))
    for lit in m.precondition:
        check_literal(lit, scope, sym, diags)
    network(f"method '{m.name}'", m.subtasks, m.ordering, scope, sym, diags)
    if not m.subtask:
        _actions_only(m, sym, diags)
    _unused_parameters(m, sym, diags)


def _actions_only(m: S.Method, sym: Symbols, diags: Diagnostics) -> None:
    """A method listing several actions is a sub-task; a compound task among them would split it."""
    actions = [st for st in m.subtasks if key(st.task.name) in sym.actions]
    compound = [st for st in m.subtasks if key(st.task.name) in sym.tasks]
    if len(actions) < 2 or not compound:
        return
    for st in compound:
        diags.error(Kind.COMPOUND_AMONG_ACTIONS,
                    f"compound task '{st.task.name}' in the action list of method '{m.name}': a sub-task is a "
                    f"method whose subtasks are all actions, so each of its {len(actions)} actions would be "
                    f"planned as a sub-task of its own; call '{st.task.name}' from the parent's network, or "
                    "put the actions into a method of their own", st.task.at("name"))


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
    if not p.agents:
        diags.error(Kind.MISSING_SECTION, "the problem declares no agents '(:agents ...)'", p.span)
    for ag in p.agents:
        if ag.speed <= 0:
            diags.error(Kind.BAD_VALUE, f"speed {ag.speed:g} of agent '{ag.name}' is not positive", ag.at("speed"))
        elif not MIN_SPEED <= ag.speed <= MAX_SPEED:
            diags.error(Kind.BAD_VALUE, f"speed {ag.speed:g} of agent '{ag.name}' is outside [{MIN_SPEED:g}, "
                        f"{MAX_SPEED:g}] cells per second", ag.at("speed"))
        if ag.kind is not None and ag.kind.lower() not in ("human", "robot"):
            diags.error(Kind.BAD_VALUE, f"kind '{ag.kind}' of agent '{ag.name}' must be 'human' or 'robot'",
                        ag.at("kind"))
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
    shared: list[S.AgentDecl] = []  # agents whose start symbol another agent has already
    for ag in p.agents:
        if ag.start is None:
            diags.error(Kind.AGENT_START, f"agent '{ag.name}' has no ':start' cell", ag.span)
        elif len(ag.start) != 1 or ag.start in station_symbols or ag.start in COUNTER:
            diags.error(Kind.AGENT_START, f"start symbol '{ag.start}' of '{ag.name}' must be a free layout character",
                        ag.at("start"))
        elif ag.start in start_symbols:
            shared.append(ag)
        else:
            start_symbols[ag.start] = ag
    width = len(p.layout[0])
    rectangular = True
    unknown: dict[str, list[Span | None]] = {}
    first_start: dict[str, tuple[int, int]] = {}
    for i, row in enumerate(p.layout):
        span = row_span[i]
        if len(row) != width:
            rectangular = False
            diags.error(Kind.LAYOUT_NOT_RECTANGULAR,
                        f"layout row {i + 1} has {len(row)} cells, the first row has {width}", span)
        for c, ch in enumerate(row):
            at = Span(span.path, span.line, span.col + 1 + c) if span else None
            if ch not in COUNTER and ch not in FLOOR and ch not in station_symbols and ch not in start_symbols:
                unknown.setdefault(ch, []).append(at)
            elif ch in start_symbols and ch in first_start:
                r0, c0 = first_start[ch]
                diags.error(Kind.AGENT_START, f"agent '{start_symbols[ch].name}' has a second start cell '{ch}' "
                            f"(the first is at row {r0 + 1}, column {c0 + 1}); an agent starts on one cell", at)
            elif ch in start_symbols:
                first_start[ch] = (i, c)
    # a start symbol given twice leaves the other agent's start symbol on the layout unknown: say that once
    orphans = [ch for ch, where in unknown.items() if len(where) == 1 and ch.isalpha()] if shared else []
    for ag in shared:
        first = start_symbols[ag.start or ""]
        hint = f" ('{orphans[0]}' on the layout is nobody's start now: is it {ag.name}'s?)" if orphans else ""
        diags.error(Kind.AGENT_START, f"agents '{first.name}' and '{ag.name}' both start at '{ag.start}'; each agent "
                    f"needs a start symbol of its own{hint}", ag.at("start"))
    # an agent's start symbol missing from the layout and one unknown symbol on it: one mistake, said once
    cells = {ch for row in p.layout for ch in row}
    absent = [symbol for symbol in start_symbols if symbol not in cells]
    strays = [ch for ch, where in unknown.items() if len(where) == 1 and ch.isalpha() and ch not in orphans[:1]]
    stray = strays[0] if len(absent) == 1 and len(strays) == 1 else None
    for ch, where in unknown.items():
        if ch not in orphans[:1] and ch != stray:
            for at in where:
                diags.error(Kind.LAYOUT_UNKNOWN_SYMBOL, f"unknown layout symbol '{ch}'", at)
    meant = set(start_symbols) | set(orphans[:1]) | ({stray} if stray else set())
    grid = read_grid(p.layout, set(station_symbols), meant)  # as it was meant
    reach: set[tuple[int, int]] = set()
    for symbol, ag in start_symbols.items():
        if symbol not in cells:
            hint = ""
            if stray is not None:
                r, c = grid.start_cells[stray]
                hint = (f"; the layout has the unknown symbol '{stray}' (row {r + 1}, column {c + 1}): "
                        f"is it {ag.name}'s?")
                reach |= reachable_floor(grid, grid.start_cells[stray])
            diags.error(Kind.AGENT_START, f"start symbol '{symbol}' of '{ag.name}' is not on the layout{hint}",
                        ag.at("start"))
        elif symbol in grid.start_cells:
            reach |= reachable_floor(grid, grid.start_cells[symbol])
    for symbol, st in station_symbols.items():
        if symbol not in grid.station_cells:
            diags.error(Kind.STATION_NOT_ON_LAYOUT, f"station '{st.name}' ('{symbol}') is not on the layout", st.span)
        elif start_symbols and rectangular and not set(grid.access_cells(symbol)) & reach:
            diags.error(Kind.STATION_UNREACHABLE,
                        f"station '{st.name}' cannot be reached from any agent's floor", st.span)


def _duplicate_stations(sym: Symbols, diags: Diagnostics) -> None:
    """One error per station name declared twice; the uses of names declared nowhere (what the second
    declaration probably meant) are its consequences and are named here instead of reported one by one."""
    unresolved = ", ".join(f"'{name}' (used {n} time{'s' * (n != 1)})" for name, n in sym.unresolved_stations.items())
    for first, again in sym.duplicate_stations:
        hint = f"; no station is named {unresolved}: is that the name of '{again.symbol}'?" if unresolved else ""
        diags.error(Kind.DUPLICATE, f"station '{again.name}' is declared twice (as '{first.symbol}' and "
                    f"'{again.symbol}'){hint}", again.at("name"))
        unresolved = ""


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
