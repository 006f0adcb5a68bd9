"""xcook's extensions of HDDL, checked: who acts and how long (``:agent``, ``:agents``, ``:duration``,
``:passive``), where (``:location``, stations, the layout, agents' start cells and speeds), sub-tasks, phrases
and display names. The HTN checks (:mod:`xcook.compiler.validate`) call these at each declaration, so the
diagnostics come in the order they always did."""

from __future__ import annotations

import math
import re

from xcook.compiler import spec as S
from xcook.compiler.layout import COUNTER, FLOOR, reachable_floor, read_grid
from xcook.compiler.resolve import Scope, Symbols, an, key, term_type
from xcook.diagnostics import Diagnostics, Kind, Span
from xcook.inputs import MAX_SECONDS, MAX_SPEED, MIN_SPEED, TICK_SECONDS


def acting_param(action: S.Action, sym: Symbols) -> S.TypedName | None:
    """The parameter that is the acting agent: ``:agent ?x`` or the first parameter of type agent."""
    if action.agent is not None:
        return next((p for p in action.parameters if key(p.name) == key(action.agent)), None)
    return next((p for p in action.parameters if sym.is_subtype(key(p.type), "agent")), None)



def check_action(action: S.Action, scope: Scope, sym: Symbols, diags: Diagnostics) -> None:
    """The acting agent, who may act, the durations, a passive process's duration, the location."""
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


def actions_only(m: S.Method, sym: Symbols, diags: Diagnostics) -> None:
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


# -- phrases and display names -------------------------------------------------------------------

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


def check_phrases(d: S.Domain, diags: Diagnostics) -> None:
    for kind, items in (("predicate", d.predicates), ("action", d.actions), ("task", d.tasks),
                        ("method", d.methods)):
        for item in items:
            _phrase(f"{kind} '{item.name}'", item, diags)


def check_names(p: S.Problem, sym: Symbols, diags: Diagnostics) -> None:
    for obj, text in p.names.items():
        if key(obj) not in sym.objects:
            diags.error(Kind.UNKNOWN_OBJECT, f"a display name for unknown object '{obj}'",
                        p.spans.get(f"names.{obj}.key", p.at("names")))
        elif not text.strip():
            diags.error(Kind.BAD_VALUE, f"the display name of '{obj}' is empty", p.spans.get(f"names.{obj}",
                                                                                            p.at("names")))


# -- agents, stations, layout ---------------------------------------------------------------------

def check_problem(p: S.Problem, sym: Symbols, diags: Diagnostics) -> None:
    """The agents (declared, their speeds and kinds), the layout and the stations' capacities."""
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


def duplicate_stations(sym: Symbols, diags: Diagnostics) -> None:
    """One error per station name declared twice; the uses of names declared nowhere (what the second
    declaration probably meant) are its consequences and are named here instead of reported one by one."""
    unresolved = ", ".join(f"'{name}' (used {n} time{'s' * (n != 1)})" for name, n in sym.unresolved_stations.items())
    for first, again in sym.duplicate_stations:
        hint = f"; no station is named {unresolved}: is that the name of '{again.symbol}'?" if unresolved else ""
        diags.error(Kind.DUPLICATE, f"station '{again.name}' is declared twice (as '{first.symbol}' and "
                    f"'{again.symbol}'){hint}", again.at("name"))
        unresolved = ""
