"""Aries (up-aries, through unified-planning's scheduling API) as a peer of xcook's solvers.

:func:`to_up` translates the instances it covers (:func:`out_of_reach` says why one is left out: Or
nodes, passive processes and station capacity, travel, commitments, multi-step sub-tasks) - every
agent chooses among the tasks it can do (an agent parameter on each activity, a per-agent duration),
each agent and each tool does one thing at a time, precedences - into a ``SchedulingProblem``
minimising the makespan. Travel (setup times guarded by the agents) and Or nodes that only choose the
performer could be expressed too; this translation does not do it yet, so no recipe is in reach.
:func:`solve_aries` runs Aries' optimising engine on it and turns its answer into an xcook
``Schedule``, which the caller validates with xcook's validator (an invalid one counts as a failure:
see benchmarks/aries_overlap.py for the soundness bug that makes this necessary). The ``bench`` extra
installs both packages; without them the row says so.
"""

from __future__ import annotations

import os
import time
from typing import Any

from xcook.solvers import Problem, Schedule
from xcook.solvers.schedule import build_schedule


def out_of_reach(problem: Problem) -> str:
    """Why ``problem`` is out of the peer's reach ("" when it is in)."""
    if problem.options:
        return "Or nodes"
    if any(t.process for t in problem.tasks) or problem.capacity:
        return "passive processes"
    if problem.fixed or problem.waits:
        return "commitments"
    if any(problem.travel_time(a, t.end_station, u.start_station)
           for a in problem.agents for t in problem.tasks for u in problem.tasks):
        return "travel"
    if any(t.group for t in problem.tasks):
        return "sub-tasks of several steps"
    return ""


def to_up(problem: Problem) -> tuple[Any, dict[str, Any]]:
    """The scheduling problem, and the activity of each task id."""
    from unified_planning.model.metrics import MinimizeMakespan
    from unified_planning.model.scheduling import SchedulingProblem
    from unified_planning.shortcuts import LE, Equals, Fluent, IntType, Or, UserType

    up_problem = SchedulingProblem(problem.name)
    agent_type = UserType("Agent")
    agents = {a: up_problem.add_object(a, agent_type) for a in problem.agents}
    free = Fluent("free", IntType(0, 1), a=agent_type)  # each agent does one task at a time
    up_problem.add_fluent(free, default_initial_value=1)
    names = sorted({r for t in problem.tasks for r in t.resources})
    tools = {r: up_problem.add_resource(f"tool_{r}", 1) for r in names}
    acts: dict[str, Any] = {}
    for t in problem.tasks:
        act = up_problem.add_activity(t.id.replace(".", "_"))
        who = act.add_parameter("who", agent_type)
        act.add_constraint(Or(*(Equals(who, agents[a]) for a in t.duration)))
        # the chosen agent's duration: a static fluent of the agent
        duration = Fluent(f"dur_{act.name}", IntType(0, max(t.duration.values())), a=agent_type)
        up_problem.add_fluent(duration, default_initial_value=0)
        for a, d in t.duration.items():
            up_problem.set_initial_value(duration(agents[a]), d)
        act.set_fixed_duration(duration(who))
        act.uses(free(who))
        for r in sorted(t.resources):
            act.uses(tools[r])
        act.add_release_date(problem.t0)
        acts[t.id] = act
    for a, b in problem.precedences:
        up_problem.add_constraint(LE(acts[a].end, acts[b].start))
    up_problem.add_quality_metric(MinimizeMakespan())
    return up_problem, acts


def solve_aries(problem: Problem, time_limit: float) -> tuple[Schedule | None, str]:
    """Aries' optimising engine on ``problem`` (one that :func:`out_of_reach` lets through): the schedule
    (or None) and Aries' status. Its planning horizon is raised above a serial schedule of every task
    (below it, Aries answers "unsolvable")."""
    from unified_planning.engines import PlanGenerationResultStatus as Status
    from unified_planning.shortcuts import OneshotPlanner, get_environment

    env = get_environment()
    env.credits_stream = None
    if "aries-opt" not in env.factory.engines:
        env.factory.add_engine("aries-opt", "up_aries", "AriesOpt")
    serial = problem.t0 + sum(max(t.duration.values()) for t in problem.tasks)
    os.environ["ARIES_PLANNING_HORIZON"] = str(max(10_000, 2 * serial))
    up_problem, acts = to_up(problem)
    t = time.monotonic()
    with OneshotPlanner(name="aries-opt") as planner:
        result = planner.solve(up_problem, timeout=time_limit)
    seconds = time.monotonic() - t
    if result.plan is None:
        return None, result.status.name
    plan = result.plan
    assignment = {tid: (str(plan.get(act.parameters[0]).object().name), _ticks(plan.get(act.start)))
                  for tid, act in acts.items()}
    optimal = result.status == Status.SOLVED_OPTIMALLY
    makespan = max([problem.t0, *(s + problem.task(tid).duration[a] for tid, (a, s) in assignment.items())])
    return build_schedule(problem, "aries", assignment, frozenset(), optimal=optimal,
                          bound=makespan if optimal else problem.t0, seconds=seconds), result.status.name


def _ticks(value: Any) -> int:
    """An integer time point of Aries' answer (an int constant, or a rational one that is whole)."""
    number = value.constant_value()
    if int(number) != number:
        raise ValueError(f"Aries returned a time point that is not a whole tick: {number}")
    return int(number)
