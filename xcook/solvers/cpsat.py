"""The OR-Tools CP-SAT scheduler: an independent exact solver of the same :class:`Problem`.

Per sub-task a presence literal (its Or option), start/end variables and one optional fixed-size
interval per capable agent (exactly one present when the sub-task is); precedences and ``requires``
enforced on presence; per agent a no-overlap and a circuit over its intervals carrying the
sequence-dependent travel times (with ``redundant=True``, for an agent whose walks are metric, setup
times between every two of its sub-tasks instead, one order literal per unordered pair); a
no-overlap per exclusive resource; exactly one option per active Or node. With ``redundant=True``
(the default) the lower bound is tightened by per-agent and per-tool load constraints with static
heads and tails (load <= makespan; with a circuit also over its arcs, with setup times also with
potential bounds on the walks), a cumulative of capacity |agents| over all sub-tasks, the
precedences the graph implies between a tool's users (and an agent's own tasks) and, where a tool is
shared, each agent's and each tool's work among a task's ancestors (before its start) and descendants
(after its end), and symmetry is broken between identical objects and interchangeable blocks of
objects (whole orders: their representative sub-tasks start in order,
:func:`xcook.solvers.symmetry.block_chains`); where agents travel the DP's greedy schedule is a
complete solution hint. Integer ticks, a fixed seed and worker count.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable, Iterable
from graphlib import CycleError, TopologicalSorter

from ortools.sat.python import cp_model

from xcook.diagnostics import Kind, XcookError
from xcook.solvers.dp import greedy_schedule
from xcook.solvers.options import SolveOptions
from xcook.solvers.problem import Problem, Task
from xcook.solvers.schedule import Schedule, build_schedule
from xcook.solvers.symmetry import block_chains


def _max_travel(problem: Problem, agent: str) -> int:
    return max((t for row in problem.travel.get(agent, {}).values() for t in row.values()), default=0)


def _travels(problem: Problem, agent: str, task_ids: list[str]) -> bool:
    """Whether the agent ever needs time to walk between (or to) these sub-tasks."""
    ends = {problem.origin[agent]} | {problem.task(t).end_station for t in task_ids}
    starts = {problem.task(t).start_station for t in task_ids}
    try:
        return any(problem.travel_time(agent, x, y) > 0 for x in ends for y in starts)
    except KeyError:
        return True


def _metric_agents(problem: Problem) -> set[str]:
    """Agents whose travel obeys the triangle inequality (from their origin too), all of whose tasks have
    stations and take at least the walk from their start station to their end station (as a recipe's
    steps do: their duration includes the walks between their actions): walking from one task (or the
    origin) to another never gets shorter by doing something else in between. (A task that "carries" its
    agent across the kitchen faster than it could walk, as random instances' tasks may, would be such a
    short cut.)"""
    out = set()
    for a in problem.agents:
        mine = [t for t in problem.tasks if a in t.duration]
        places = {x for t in mine for x in (t.start_station, t.end_station)}
        if None in places:
            continue
        try:
            if all(problem.travel_time(a, x, z) <= problem.travel_time(a, x, y) + problem.travel_time(a, y, z)
                   for x in places | {problem.origin[a]} for y in places for z in places) and all(
                    t.duration[a] >= problem.travel_time(a, t.start_station, t.end_station) for t in mine):
                out.add(a)
        except KeyError:
            continue
    return out


def _precedence_dag(problem: Problem, ids: list[str]) -> tuple[list[str], dict[str, list[str]],
                                                                 dict[str, list[str]]] | None:
    """The precedences among ``ids``: the tasks in a topological order, each one's predecessors and
    successors; None when they form a cycle (infeasible anyway)."""
    pred: dict[str, list[str]] = {x: [] for x in ids}
    succ: dict[str, list[str]] = {x: [] for x in ids}
    for a, b in problem.precedences:
        if a in pred and b in pred:
            succ[a].append(b)
            pred[b].append(a)
    try:
        return list(TopologicalSorter(pred).static_order()), pred, succ
    except CycleError:
        return None


def _heads_tails(problem: Problem, metric: set[str]) -> tuple[dict[str, int], dict[str, int]]:
    """Static bounds with least durations along precedences over tasks that are always present when the
    task is (no Or option): the earliest start of each task, and the least time from the end of its
    agent's part to the makespan (its process, then its longest chain of successors). Between two tasks
    only one agent can do, that agent's travel counts too, when the agent is ``metric``."""
    least = {t.id: min(t.duration.values()) for t in problem.tasks}
    dag = _precedence_dag(problem, [t.id for t in problem.tasks if t.id not in problem.fixed])
    if dag is None:  # no bounds
        return {t.id: problem.t0 for t in problem.tasks}, {t.id: 0 for t in problem.tasks}
    order, pred, succ = dag

    def gap(t: Task, u: Task) -> int:
        if len(t.duration) == 1 and t.duration.keys() == u.duration.keys() and t.agents[0] in metric:
            return problem.travel_time(t.agents[0], t.end_station, u.start_station)
        return 0

    heads: dict[str, int] = dict.fromkeys(problem.fixed, problem.t0)
    for x in order:
        t = problem.task(x)
        heads[x] = max([problem.t0, *(heads[p] + least[p] + max(problem.task(p).process, gap(problem.task(p), t))
                                      for p in pred[x] if problem.task(p).option is None)])
    tails: dict[str, int] = {x: problem.task(x).process for x in problem.fixed}
    for x in reversed(order):
        t = problem.task(x)
        tails[x] = max([t.process, *(max(t.process, gap(t, problem.task(u))) + least[u] + tails[u]
                                     for u in succ[x] if problem.task(u).option is None)])
    return heads, tails


def _reach(order: Iterable[str], step: dict[str, list[str]], through: Callable[[str], bool] = lambda _: True,
           ) -> dict[str, set[str]]:
    """For each task, the tasks reachable from it along ``step`` (its successors, or its predecessors),
    going on only through tasks that pass ``through``; ``order`` visits every task after those it steps to."""
    out: dict[str, set[str]] = {}
    for x in order:
        out[x] = set(step[x]).union(*(out[y] for y in step[x] if through(y)))
    return out


def _group_order(problem: Problem) -> set[tuple[str, str]]:
    """Pairs of sub-tasks (g, h) such that, whenever both are present, a step of g precedes a step of h
    through a chain of precedences whose inner tasks are always present: one agent doing both does g
    first (a sub-task's steps are consecutive on its agent)."""
    dag = _precedence_dag(problem, [t.id for t in problem.tasks])
    if dag is None:
        return set()
    order, _, succ = dag
    reach = _reach(reversed(order), succ, lambda y: problem.task(y).option is None)
    return {(problem.task(x).sub, problem.task(y).sub) for x in order for y in reach[x]
            if problem.task(x).sub != problem.task(y).sub}


def _potential_walks(problem: Problem, agent: str, mine: list[Task]) -> list[tuple[int, dict[str, int]]]:
    """Lower bounds on a metric agent's walks between its tasks (from its origin on), linear in which
    tasks it does: for a potential pi over its places with pi(t) - pi(s) <= travel(s, t) from the origin
    and every end station to every start station, the walks along any sequence telescope to at least
    sum(pi(start) - pi(end)) over its tasks + min pi(end stations) - pi(origin). The potentials: the
    distance from each place, and minus the distance to it. Each bound is (constant, task -> coefficient).
    (The circuit's LP relaxation gives such bounds too; the setup-time model has no circuit.)"""
    origin = problem.origin[agent]
    ends = {str(t.end_station) for t in mine}
    starts = {str(t.start_station) for t in mine}
    places = sorted({origin, *starts, *ends})
    out = []
    for x, sign in itertools.product(places, (1, -1)):
        try:  # (the travel into the origin may be unknown: no potential there)
            pi = {y: problem.travel_time(agent, x, y) if sign > 0 else -problem.travel_time(agent, y, x)
                  for y in places}
        except KeyError:
            continue
        if all(pi[t] - pi[s] <= problem.travel_time(agent, s, t) for s in ends | {origin} for t in starts):
            out.append((min(pi[e] for e in ends) - pi[origin],
                        {t.id: pi[str(t.start_station)] - pi[str(t.end_station)] for t in mine}))
    return out


def _walk_in(problem: Problem, agent: str, mine: list[Task]) -> dict[str, int]:
    """The least travel into each of the agent's tasks from a task it can follow (a later step only
    follows its previous step; a first step follows the last step of another sub-task); the travel from
    the agent's origin is accounted for separately (only its first task has it)."""
    prev = {then: t for t in mine if (then := problem.next_step(t.id)) is not None}
    lasts = [t for t in mine if problem.next_step(t.id) is None]
    out: dict[str, int] = {}
    for t in mine:
        if t.id in problem.fixed:
            out[t.id] = 0
        elif t.id in prev:
            out[t.id] = problem.travel_time(agent, prev[t.id].end_station, t.start_station)
        else:
            out[t.id] = min((problem.travel_time(agent, u.end_station, t.start_station) for u in lasts
                             if u.sub != t.sub), default=0)
    return out


def implied_precedences(problem: Problem, groups: list[set[str]]) -> dict[tuple[str, str], int]:
    """Redundant precedences inside each group of tasks that never overlap (the users of one tool, the
    tasks only one agent can do): ``(u, v) -> delay`` when a chain of precedences over always-present
    tasks leads from u to v, so that v starts at least ``delay`` ticks (the chain's least durations and
    processes) after u ends. The precedence graph already implies them; stated directly they let the
    group's no-overlap (the tool's, the agent's) reason with the order of its members and the gaps
    between them. Direct precedences without a gap are left out."""
    present = [t.id for t in problem.tasks if t.option is None and t.id not in problem.fixed]
    least = {t.id: min(t.duration.values()) + t.process for t in problem.tasks}
    dag = _precedence_dag(problem, present)
    if dag is None:
        return {}
    order, _, succ = dag
    pos = {x: i for i, x in enumerate(order)}
    out: dict[tuple[str, str], int] = {}
    for users in groups:
        for u in sorted(users & set(present)):
            gap = {u: 0}  # the longest chain from u's end to each task's start
            for x in order[pos[u]:]:
                if x in gap:
                    for y in succ[x]:
                        gap[y] = max(gap.get(y, 0), gap[x] + (least[x] if x != u else 0))
            for v in sorted(users & gap.keys() - {u}):
                if gap[v] > 0 or v not in succ[u]:
                    out[u, v] = max(out.get((u, v), 0), gap[v])
    return out


def ancestor_sets(problem: Problem) -> dict[str, tuple[set[str], set[str]]]:
    """For each always-present task, its transitive predecessors and successors over always-present
    tasks (the precedences among them are enforced whenever the task is present)."""
    present = [t.id for t in problem.tasks if t.option is None and t.id not in problem.fixed]
    dag = _precedence_dag(problem, present)
    if dag is None:
        return {}
    order, pred, succ = dag
    before, after = _reach(order, pred), _reach(reversed(order), succ)
    return {x: (before[x], after[x]) for x in order}


def solve_cpsat(problem: Problem, options: SolveOptions | None = None, *, redundant: bool = True,
                hint: bool | None = None) -> Schedule:
    """Build and solve the CP-SAT model; ``redundant=False`` is the plain-model baseline (no redundant
    constraints, no symmetry breaking, no hint). ``hint`` starts the search from the DP's greedy
    schedule; ``None`` (default): only where an agent travels (measured: faster there, slower elsewhere;
    docs/planning.md)."""
    options = options or SolveOptions()
    t_start = time.monotonic()
    m = cp_model.CpModel()
    agents = list(problem.agents)
    tasks = list(problem.tasks)
    base = max([problem.t0, *problem.release.values(),
                *(s + problem.task(t).duration[a] for t, (a, s) in problem.fixed.items())])
    horizon = base + sum(max(t.duration.values()) + t.process + max(_max_travel(problem, a) for a in agents)
                         for t in tasks)

    opt_lit = {o.id: m.new_bool_var(f"opt[{o.id}]") for o in problem.options}
    for _or_node, (parent, opts) in problem.or_groups().items():
        m.add(sum(opt_lit[o] for o in opts) == (opt_lit[parent] if parent is not None else 1))
    for o in problem.forced:
        m.add(opt_lit[o] == 1)
    true = m.new_bool_var("true")
    m.add(true == 1)
    present = {t.id: opt_lit[t.option] if t.option is not None else true for t in tasks}

    start, end, busy_end, choose, sizes = {}, {}, {}, {}, {}
    agent_iv: dict[str, list[tuple[str, cp_model.IntervalVar]]] = {a: [] for a in agents}
    task_iv: dict[str, cp_model.IntervalVar] = {}
    busy_iv = []
    waiting = {w.task for w in problem.waits}  # committed tasks whose end waits for a producer
    for t in tasks:
        lo = problem.fixed[t.id][1] if t.id in problem.fixed else problem.t0
        s = m.new_int_var(lo, horizon, f"s[{t.id}]")
        ae = m.new_int_var(lo, horizon, f"ae[{t.id}]")  # the agent's part ends
        size = m.new_int_var(0, horizon if t.id in waiting else max(t.duration.values()), f"d[{t.id}]")
        start[t.id], busy_end[t.id], sizes[t.id] = s, ae, size
        lits = []
        for a, d in t.duration.items():
            x = m.new_bool_var(f"x[{t.id},{a}]")
            choose[t.id, a] = x
            lits.append((x, d))
            if t.id in waiting:  # busy (holding its object) until it ends
                agent_iv[a].append((t.id, m.new_optional_interval_var(s, size, ae, x, f"iv[{t.id},{a}]")))
            else:
                agent_iv[a].append((t.id, m.new_optional_fixed_size_interval_var(s, d, x, f"iv[{t.id},{a}]")))
        m.add(sum(x for x, _ in lits) == present[t.id])
        if t.id in waiting:
            m.add(size >= sum(d * x for x, d in lits))
        else:
            m.add(size == sum(d * x for x, d in lits))
        m.add(ae == s + size)
        if t.process:
            eff = m.new_int_var(lo, horizon, f"e[{t.id}]")
            m.add(eff == ae + t.process)
        else:
            eff = ae
        end[t.id] = eff
        task_iv[t.id] = m.new_optional_interval_var(s, size + t.process, eff, present[t.id], f"task[{t.id}]")
        busy_iv.append(m.new_optional_interval_var(s, size, ae, present[t.id], f"busy[{t.id}]"))
        if t.id in problem.fixed:
            agent, at = problem.fixed[t.id]
            m.add(s == at)
            m.add(choose[t.id, agent] == 1)
    nxt = {t.id: problem.next_step(t.id) for t in tasks}
    for prev, then in nxt.items():  # the steps of a sub-task: one agent
        if then is not None:
            for a in problem.task(prev).duration:
                m.add(choose[then, a] == choose[prev, a]) if (then, a) in choose else m.add(choose[prev, a] == 0)

    for a, b in problem.precedences:
        if a in start and b in start:
            m.add(end[a] <= start[b]).only_enforce_if([present[a], present[b]])
    for (p, c), lag in problem.lags().items():
        if p in end and c in end:  # a committed task ends after what it waits for is made
            m.add(busy_end[c] >= end[p] + lag).only_enforce_if(present[p])
    for c, producers in problem.requires:
        if c in present:
            ps = [present[p] for p in producers if p in present]
            if ps:
                m.add_bool_or(ps).only_enforce_if(present[c])
            else:
                m.add(present[c] == 0)

    for g in problem.goals:  # the goal holds at the end (breakers come before makers: precedences)
        makers = [present[tid] for tid in g.makers if tid in present]
        breakers = [present[tid] for tid in g.breakers if tid in present] if g.holds else [true]
        for lit in breakers:
            if makers:
                m.add_bool_or(makers).only_enforce_if(lit)
            else:
                m.add(lit == 0)

    fixed_on = {a: t for t, (a, _) in problem.fixed.items()}
    heads = {t.id: t.id for t in tasks}
    for t in sorted(tasks, key=lambda t: t.step):
        follow = nxt[t.id]
        if follow is not None:
            heads[follow] = heads[t.id]
    lasts = {heads[t.id]: t.id for t in sorted(tasks, key=lambda t: t.step)}
    lengths: dict[tuple[str, str], cp_model.IntVar] = {}
    arcs_of: dict[str, dict[tuple[str | None, str | None], cp_model.IntVar]] = {}  # None: the depot
    walks: dict[str, list[tuple[int, cp_model.IntVar]]] = {}
    groups = problem.groups()
    metric = _metric_agents(problem) if redundant else set()
    group_order = _group_order(problem) if metric else set()
    before: dict[tuple[str, str], cp_model.IntVar] = {}  # sub-task g before h on whichever agent does both
    travelling = False  # some agent's sequence carries travel (circuit or setup times)
    for a in agents:
        ivs = agent_iv[a]
        # one sub-task at a time: its steps' span (the agent may wait inside it) never overlaps another
        blocks = []
        for tid, iv in ivs:
            if heads[tid] != tid:
                continue
            final = lasts[tid]
            if final == tid:
                blocks.append(iv)
            else:
                length = lengths[tid, a] = m.new_int_var(0, horizon, f"len[{tid},{a}]")
                blocks.append(m.new_optional_interval_var(start[tid], length, busy_end[final], choose[tid, a],
                                                          f"span[{tid},{a}]"))
        m.add_no_overlap(blocks)
        if a in metric:
            # a metric agent: a setup time (its walk_to) between every two of its sub-tasks, in the order they
            # come (exact: walking via other work is never shorter), and from its origin or commitment
            travelling |= _travels(problem, a, [tid for tid, _ in ivs])

            def walk_to(here: str, there: str, who: str = a) -> int:  # from the end of one task to another's start
                return problem.travel_time(who, problem.task(here).end_station, problem.task(there).start_station)

            own = [sub for sub, steps in groups.items() if (steps[0], a) in choose]
            committed = problem.task(fixed_on[a]).sub if a in fixed_on else None
            for sub in own:
                steps, x = groups[sub], choose[groups[sub][0], a]
                for done, then in itertools.pairwise(steps):
                    m.add(start[then] >= busy_end[done] + walk_to(done, then)).only_enforce_if(x)
                if committed is None:
                    m.add(start[steps[0]] >= problem.agent_release(a) + problem.travel_time(
                        a, problem.origin[a], problem.task(steps[0]).start_station)).only_enforce_if(x)
                elif sub != committed:
                    last = groups[committed][-1]
                    m.add(start[steps[0]] >= busy_end[last] + walk_to(last, steps[0])).only_enforce_if(x)
            for one, two in itertools.combinations([sub for sub in own if sub != committed], 2):
                first1, last1, first2, last2 = groups[one][0], groups[one][-1], groups[two][0], groups[two][-1]
                both = [choose[first1, a], choose[first2, a]]
                there, back = walk_to(last1, first2), walk_to(last2, first1)
                if (one, two) in group_order:
                    if there:
                        m.add(start[first2] >= busy_end[last1] + there).only_enforce_if(both)
                elif (two, one) in group_order:
                    if back:
                        m.add(start[first1] >= busy_end[last2] + back).only_enforce_if(both)
                elif there or back:
                    if (one, two) not in before:
                        before[one, two] = m.new_bool_var(f"before[{one},{two}]")
                    ahead = before[one, two]
                    m.add(start[first2] >= busy_end[last1] + there).only_enforce_if([ahead, *both])
                    m.add(start[first1] >= busy_end[last2] + back).only_enforce_if([~ahead, *both])
            continue
        instant = any(problem.task(tid).duration[a] == 0 for tid, _ in ivs)
        if not _travels(problem, a, [tid for tid, _ in ivs]) and not (instant and len(blocks) < len(ivs)):
            # no travel: the no-overlap is the whole sequencing constraint (no circuit needed), unless an
            # instant (a process start) could slip between two steps of a sub-task
            for tid, _ in ivs:
                if tid == fixed_on.get(a):
                    continue
                x = choose[tid, a]
                if a in fixed_on:
                    m.add(start[tid] >= busy_end[fixed_on[a]]).only_enforce_if(x)
                else:
                    m.add(start[tid] >= problem.agent_release(a)).only_enforce_if(x)
            continue
        arcs: list[tuple[int, int, cp_model.LiteralT]] = []
        idle = m.new_bool_var(f"idle[{a}]")
        arcs.append((0, 0, idle))
        named = arcs_of[a] = {(None, None): idle}
        walking: list[tuple[int, cp_model.IntVar]] = []  # (travel, arc literal) over the agent's arcs
        for i, (ti, _) in enumerate(ivs, start=1):
            xi = choose[ti, a]
            arcs.append((i, i, ~xi))
            first = named[None, ti] = m.new_bool_var(f"first[{a},{ti}]")
            arcs.append((0, i, first))
            named[ti, None] = m.new_bool_var(f"last[{a},{ti}]")
            arcs.append((i, 0, named[ti, None]))
            if a in fixed_on:
                m.add(first == (1 if ti == fixed_on[a] else 0))
            else:
                origin_travel = problem.travel_time(a, problem.origin[a], problem.task(ti).start_station)
                m.add(start[ti] >= problem.agent_release(a) + origin_travel).only_enforce_if(first)
                walking.append((origin_travel, first))
            for j, (tj, _) in enumerate(ivs, start=1):
                if i == j or tj == fixed_on.get(a):
                    continue
                lit = named[ti, tj] = m.new_bool_var(f"next[{a},{ti},{tj}]")
                arcs.append((i, j, lit))
                gap = problem.travel_time(a, problem.task(ti).end_station, problem.task(tj).start_station)
                walking.append((gap, lit))
                m.add(start[tj] >= busy_end[ti] + gap).only_enforce_if(lit)
                if nxt[ti] == tj:  # the next step of its sub-task comes right after it
                    m.add(lit == xi)
        m.add_circuit(arcs)
        travelling = True
        walks[a] = walking

    resources = sorted({r for t in tasks for r in t.resources})
    for r in resources:  # a tool is held from the task's start to its end (its process included)
        m.add_no_overlap([task_iv[t.id] for t in tasks if r in t.resources])
    for c, room in sorted(problem.capacity.items()):  # processes at a station of limited capacity
        cap_ivs = [task_iv[t.id] for t in tasks if t.station_use == c]
        if cap_ivs:
            m.add_cumulative(cap_ivs, [1] * len(cap_ivs), room)
            if redundant and room == 1:  # the same as a no-overlap, which propagates more
                m.add_no_overlap(cap_ivs)
    # groups of tasks that never overlap, start to end: a tool's users; with ``redundant`` also the
    # processes of a station that runs one at a time (the same rule), for the redundant constraints below
    exclusive = {("tool", r): [t for t in tasks if r in t.resources] for r in resources}
    if redundant:
        exclusive.update({("station", c): [t for t in tasks if t.station_use == c]
                          for c, room in sorted(problem.capacity.items()) if room == 1})

    makespan = m.new_int_var(base, horizon, "makespan")
    for t in tasks:
        m.add(makespan >= end[t.id]).only_enforce_if(present[t.id])
    flags: dict[tuple[str, str], cp_model.IntVar] = {}  # per agent, per resource: is it used at all
    if redundant:
        est, tails = _heads_tails(problem, metric)
        for a in agents:
            # load <= makespan: the agent's sub-tasks and the least travel into each, from the earliest
            # its first one can start, plus the least that must follow its last one
            mine = [t for t in tasks if a in t.duration]
            if not mine:
                continue
            walk = _walk_in(problem, a, mine)
            if a in fixed_on:
                earliest = problem.fixed[fixed_on[a]][1]
            else:
                release = problem.agent_release(a)
                earliest = min(max(release + problem.travel_time(a, problem.origin[a], t.start_station), est[t.id])
                               - walk[t.id] for t in mine)
            after = min(tails[t.id] for t in mine)
            works = flags["agent", a] = m.new_bool_var(f"works[{a}]")  # the bound holds once the agent does something
            m.add_max_equality(works, [choose[t.id, a] for t in mine])
            m.add(makespan >= earliest + after + sum((t.duration[a] + walk[t.id]) * choose[t.id, a] for t in mine)
                  ).only_enforce_if(works)
            if walks.get(a):  # the same with the travel of the sequence itself (the circuit's arcs)
                first_at = problem.fixed[fixed_on[a]][1] if a in fixed_on else problem.agent_release(a)
                m.add(makespan >= first_at + after + sum(t.duration[a] * choose[t.id, a] for t in mine)
                      + sum(g * lit for g, lit in walks[a] if g)).only_enforce_if(works)
            if a in metric and a not in fixed_on:  # the same with a potential bound on the walks between
                for const, coef in _potential_walks(problem, a, mine):
                    m.add(makespan >= problem.agent_release(a) + after + const + sum(
                        (t.duration[a] + coef[t.id]) * choose[t.id, a] for t in mine)).only_enforce_if(works)
        m.add_cumulative(busy_iv, [1] * len(busy_iv), len(agents))
        for (kind, r), users in exclusive.items():
            if users and not any(u.id in problem.fixed for u in users):
                earliest = min(est[u.id] for u in users)
                after = min(tails[u.id] - u.process for u in users)
                used = flags[kind, r] = m.new_bool_var(f"used[{kind},{r}]")
                m.add_max_equality(used, [present[u.id] for u in users])
                m.add(makespan >= earliest + after + sum((d + u.process) * choose[u.id, a] for u in users
                                                         for a, d in u.duration.items())).only_enforce_if(used)
    shared = [users for users in exclusive.values() if len(users) > 1]
    if redundant and shared:  # measured on the two-tool family only (docs/planning.md)
        # a group that never overlaps (an agent's tasks, a tool's users) does its members among a task's
        # predecessors one after another before the task starts, and those among its successors after it
        # ends. Per group and member: its use ((ticks, literal) per agent) and the least time from the end
        # of its use to the makespan (a tool is held through its users' processes)
        serial: list[dict[str, tuple[list[tuple[int, cp_model.IntVar]], int]]] = [
            {t.id: ([(t.duration[a], choose[t.id, a])], tails[t.id]) for t in tasks if a in t.duration}
            for a in agents]
        serial += [{t.id: ([(d + t.process, choose[t.id, b]) for b, d in t.duration.items()], tails[t.id] - t.process)
                    for t in users} for users in shared]
        family = ancestor_sets(problem)
        for group in serial:
            for tid, (ancestors, descendants) in family.items():
                early, late = ancestors & group.keys(), descendants & group.keys()
                if len(early) >= 2:
                    m.add(start[tid] >= min(est[j] for j in early)
                          + sum(w * lit for j in early for w, lit in group[j][0]))
                if len(late) >= 2:
                    m.add(makespan >= end[tid] + min(group[j][1] for j in late)
                          + sum(w * lit for j in late for w, lit in group[j][0]))
    if redundant:  # measured: faster proofs with tools, neutral without (docs/planning.md)
        disjoint = [{t.id for t in users} for users in exclusive.values()]  # a tool's users, a station's
        disjoint += [{t.id for t in tasks if t.agents == (a,)} for a in agents]  # what only one agent can do
        for (earlier, later), delay in implied_precedences(problem, disjoint).items():
            m.add(start[later] >= end[earlier] + delay)
        # identical objects (the apples): their representative sub-tasks start in object order
        for chain in block_chains(problem):
            for a, b in itertools.pairwise(chain):
                if a in start and b in start:
                    m.add(start[a] <= start[b]).only_enforce_if([present[a], present[b]])
    if hint is None:  # measured: it helps where travel makes first solutions hard, slows down elsewhere
        hint = redundant and travelling
    if hint:  # the DP's greedy schedule as a solution hint (every variable, unless a task waits)
        greedy = greedy_schedule(problem)
        if greedy is not None:
            chosen, placed = greedy
            value: dict[cp_model.IntVar, int] = {lit: o in chosen for o, lit in opt_lit.items()}
            where = {t.id: placed.get(t.id, ("", problem.t0)) for t in tasks}  # absent: no agent
            for t in tasks:
                agent, at = where[t.id]
                value[start[t.id]] = at
                value.update({choose[t.id, a]: a == agent for a in t.duration})
            if not problem.waits:  # (a waiting task's end depends on its producers: no more than that)
                for t in tasks:
                    agent, at = where[t.id]
                    d = t.duration.get(agent, 0)
                    value[sizes[t.id]], value[busy_end[t.id]], value[end[t.id]] = d, at + d, at + d + t.process
                for (tid, _), length in lengths.items():
                    value[length] = max(0, value[busy_end[lasts[tid]]] - value[start[tid]])
                for a, named in arcs_of.items():
                    order = sorted((tid for tid, (who, _) in placed.items() if who == a), key=lambda tid: (
                        value[start[tid]], value[busy_end[tid]], problem.task(tid).step))
                    path = set(itertools.pairwise([None, *order, None])) if order else {(None, None)}
                    value.update({lit: arc in path for arc, lit in named.items()})
                for (one, two), lit in before.items():
                    value[lit] = value[start[groups[one][0]]] <= value[start[groups[two][0]]]
                for (kind, key), lit in flags.items():
                    value[lit] = any(key in (t.resources if kind == "tool" else {t.station_use} if kind == "station"
                                             else {placed[t.id][0]}) for t in tasks if t.id in placed)
                value[makespan] = max([base, *(value[end[tid]] for tid in placed)])
            for var, v in value.items():
                m.add_hint(var, int(v))
    m.minimize(makespan)

    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = options.time_limit
    solver.parameters.num_workers = options.workers
    solver.parameters.random_seed = options.seed
    solver.parameters.linearization_level = 2  # measured: tighter bounds on the random benchmark family
    status = solver.solve(m)
    if status == cp_model.INFEASIBLE:
        why = problem.infeasible_reason()
        raise XcookError(f"{problem.name}: no feasible schedule (CP-SAT proved it infeasible"
                         f"{': ' + why if why else ''})", Kind.PLAN)
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        raise XcookError(f"{problem.name}: CP-SAT found no schedule within {options.time_limit:g} s", Kind.PLAN)
    chosen = frozenset(o for o, lit in opt_lit.items() if solver.value(lit))
    assignment = {t.id: (a, solver.value(start[t.id])) for t in tasks for a in t.duration
                  if solver.value(choose[t.id, a])}
    optimal = status == cp_model.OPTIMAL
    bound = solver.value(makespan) if optimal else math.ceil(solver.best_objective_bound - 1e-6)
    real = max([base, *(solver.value(end[t.id]) for t in tasks if solver.value(present[t.id]))])
    if optimal and solver.value(makespan) != real:  # sound bounds never lift it above the schedule's end
        raise XcookError(f"{problem.name}: internal error: CP-SAT's makespan {solver.value(makespan)} exceeds its "
                         f"schedule's end {real} (ticks): a redundant constraint is unsound; please report it "
                         "with the spec", Kind.PLAN)
    return build_schedule(problem, "cpsat", assignment, chosen, optimal=optimal, bound=bound,
                          seconds=time.monotonic() - t_start)
