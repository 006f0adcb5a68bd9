"""The OR-Tools CP-SAT scheduler: an independent exact solver of the same :class:`Problem`.

Per sub-task a presence literal (its Or option), start/end variables and one optional fixed-size
interval per capable agent (exactly one present when the sub-task is); precedences and ``requires``
enforced on presence; per agent a circuit over its intervals carrying the sequence-dependent travel
times, plus a no-overlap; a no-overlap per exclusive resource; exactly one option per active Or
node. With ``redundant=True`` (the default) the lower bound is tightened by per-agent and
per-resource load constraints (load <= makespan) and a cumulative of capacity |agents| over all
sub-tasks, and symmetry breaking between identical objects (their representative sub-tasks start in
object order, as in the DP); ``hint=True`` adds the DP's greedy schedule as a solution hint. Integer
ticks, a fixed seed and worker count.
"""

from __future__ import annotations

import itertools
import math
import time

from ortools.sat.python import cp_model

from xcook.diagnostics import Kind, XcookError
from xcook.solvers.dp import greedy_schedule
from xcook.solvers.options import SolveOptions
from xcook.solvers.problem import Problem
from xcook.solvers.schedule import Schedule, build_schedule
from xcook.solvers.symmetry import symmetry_chains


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


def solve_cpsat(problem: Problem, options: SolveOptions | None = None, *, redundant: bool = True,
                hint: bool = False) -> Schedule:
    """Build and solve the CP-SAT model; ``redundant=False`` is the plain-model baseline (no redundant
    constraints, no symmetry breaking). ``hint=True`` starts the search from the DP's greedy schedule
    (off by default: measured slower, see docs/planning.md)."""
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

    start, end, busy_end, choose = {}, {}, {}, {}
    agent_iv: dict[str, list[tuple[str, cp_model.IntervalVar]]] = {a: [] for a in agents}
    task_iv: dict[str, cp_model.IntervalVar] = {}
    busy_iv = []
    waiting = {w.task for w in problem.waits}  # committed tasks whose end waits for a producer
    for t in tasks:
        lo = problem.fixed[t.id][1] if t.id in problem.fixed else problem.t0
        s = m.new_int_var(lo, horizon, f"s[{t.id}]")
        ae = m.new_int_var(lo, horizon, f"ae[{t.id}]")  # the agent's part ends
        size = m.new_int_var(0, horizon if t.id in waiting else max(t.duration.values()), f"d[{t.id}]")
        start[t.id], busy_end[t.id] = s, ae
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
            m.add(end[c] >= end[p] + lag).only_enforce_if(present[p])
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
                length = m.new_int_var(0, horizon, f"len[{tid},{a}]")
                blocks.append(m.new_optional_interval_var(start[tid], length, busy_end[final], choose[tid, a],
                                                          f"span[{tid},{a}]"))
        m.add_no_overlap(blocks)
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
        for i, (ti, _) in enumerate(ivs, start=1):
            xi = choose[ti, a]
            arcs.append((i, i, ~xi))
            first = m.new_bool_var(f"first[{a},{ti}]")
            arcs.append((0, i, first))
            arcs.append((i, 0, m.new_bool_var(f"last[{a},{ti}]")))
            if a in fixed_on:
                m.add(first == (1 if ti == fixed_on[a] else 0))
            else:
                origin_travel = problem.travel_time(a, problem.origin[a], problem.task(ti).start_station)
                m.add(start[ti] >= problem.agent_release(a) + origin_travel).only_enforce_if(first)
            for j, (tj, _) in enumerate(ivs, start=1):
                if i == j or tj == fixed_on.get(a):
                    continue
                lit = m.new_bool_var(f"next[{a},{ti},{tj}]")
                arcs.append((i, j, lit))
                gap = problem.travel_time(a, problem.task(ti).end_station, problem.task(tj).start_station)
                m.add(start[tj] >= busy_end[ti] + gap).only_enforce_if(lit)
                if nxt[ti] == tj:  # the next step of its sub-task comes right after it
                    m.add(lit == xi)
        m.add_circuit(arcs)

    resources = sorted({r for t in tasks for r in t.resources})
    for r in resources:  # a tool is held from the task's start to its end (its process included)
        m.add_no_overlap([task_iv[t.id] for t in tasks if r in t.resources])
    for c, room in sorted(problem.capacity.items()):  # processes at a station of limited capacity
        cap_ivs = [task_iv[t.id] for t in tasks if t.station_use == c]
        if cap_ivs:
            m.add_cumulative(cap_ivs, [1] * len(cap_ivs), room)

    makespan = m.new_int_var(base, horizon, "makespan")
    for t in tasks:
        m.add(makespan >= end[t.id]).only_enforce_if(present[t.id])
    if redundant:
        for a in agents:
            # load <= makespan, each sub-task counting its duration and the least travel into it
            first_at = problem.fixed[fixed_on[a]][1] if a in fixed_on else problem.agent_release(a)
            mine = [t for t in tasks if a in t.duration]
            walk_in = {t.id: 0 if t.id in problem.fixed else min(
                [problem.travel_time(a, problem.origin[a], t.start_station)]
                + [problem.travel_time(a, u.end_station, t.start_station) for u in mine if u.id != t.id])
                for t in mine}
            m.add(makespan >= first_at + sum((t.duration[a] + walk_in[t.id]) * choose[t.id, a] for t in mine))
        m.add_cumulative(busy_iv, [1] * len(busy_iv), len(agents))
        for r in resources:
            users = [t for t in tasks if r in t.resources]
            if not any(u.id in problem.fixed for u in users):
                m.add(makespan >= problem.t0 + sum((d + u.process) * choose[u.id, a] for u in users
                                                   for a, d in u.duration.items()))
    if redundant:
        # identical objects (the apples): their representative sub-tasks start in object order
        for chain in symmetry_chains(problem):
            for a, b in itertools.pairwise(chain):
                if a in start and b in start:
                    m.add(start[a] <= start[b]).only_enforce_if([present[a], present[b]])
    if hint:  # the DP's greedy schedule as a solution hint
        greedy = greedy_schedule(problem)
        if greedy is not None:
            chosen, placed = greedy
            for o, lit in opt_lit.items():
                m.add_hint(lit, o in chosen)
            for t in tasks:
                if t.id in placed:
                    agent, at = placed[t.id]
                    m.add_hint(start[t.id], at)
                    for a in t.duration:
                        m.add_hint(choose[t.id, a], a == agent)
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
    return build_schedule(problem, "cpsat", assignment, chosen, optimal=optimal, bound=bound,
                          seconds=time.monotonic() - t_start)
