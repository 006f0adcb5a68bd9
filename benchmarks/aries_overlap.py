"""A minimal reproducer of an Aries soundness bug, ready to report upstream (up-aries 0.5.0,
unified-planning 1.3.0): no xcook inside.

Two agents, two activities, each done by one agent chosen by an activity parameter; an agent does one
activity at a time (a resource fluent of the agent, capacity 1, used by the activity); the chosen
agent's duration comes from a static fluent: t0 takes 3 for either agent, t1 takes 1 for a0 and 2 for
a1. Minimise the makespan. The optimum is 3 (t0 on one agent, t1 on the other). Aries answers
SOLVED_OPTIMALLY with makespan 3 but may put both activities on a0 at once (t0 [0, 3], t1 [2, 3]),
breaking a0's capacity. The answer varies from run to run (on a loaded 2-core machine, 2 of 6 runs
showed it): the script solves the same problem ``--tries`` times (default 10), prints each schedule and
checks each agent's activities for overlap itself. Exit code 1 when the bug shows in some run, 0 when
every schedule was valid. Usage:
    .venv/bin/python benchmarks/aries_overlap.py [--tries 10]
"""

from __future__ import annotations

import argparse
import os
import sys

from unified_planning.model.metrics import MinimizeMakespan
from unified_planning.model.scheduling import SchedulingProblem
from unified_planning.shortcuts import Equals, Fluent, IntType, OneshotPlanner, Or, UserType, get_environment

DURATIONS = {"t0": {"a0": 3, "a1": 3}, "t1": {"a0": 1, "a1": 2}}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="a minimal reproducer of an Aries soundness bug")
    ap.add_argument("--tries", type=int, default=10)
    tries = ap.parse_args(argv).tries
    env = get_environment()
    env.credits_stream = None
    env.factory.add_engine("aries-opt", "up_aries", "AriesOpt")
    os.environ.setdefault("ARIES_PLANNING_HORIZON", "100")
    problem = SchedulingProblem("aries-overlap")
    agent = UserType("Agent")
    agents = {a: problem.add_object(a, agent) for a in ("a0", "a1")}
    free = Fluent("free", IntType(0, 1), a=agent)
    problem.add_fluent(free, default_initial_value=1)
    acts = {}
    for name, durations in DURATIONS.items():
        act = problem.add_activity(name)
        who = act.add_parameter("who", agent)
        act.add_constraint(Or(*(Equals(who, agents[a]) for a in durations)))
        duration = Fluent(f"dur_{name}", IntType(0, 10), a=agent)
        problem.add_fluent(duration, default_initial_value=0)
        for a, d in durations.items():
            problem.set_initial_value(duration(agents[a]), d)
        act.set_fixed_duration(duration(who))
        act.uses(free(who))
        acts[name] = act
    problem.add_quality_metric(MinimizeMakespan())
    bad = 0
    for attempt in range(1, tries + 1):
        with OneshotPlanner(name="aries-opt") as planner:
            result = planner.solve(problem, timeout=10)
        if result.plan is None:
            print(f"run {attempt}: {result.status.name}, no schedule")
            continue
        rows = []
        for name, act in acts.items():
            who = result.plan.get(act.parameters[0]).object().name
            start, end = (int(result.plan.get(tp).constant_value()) for tp in (act.start, act.end))
            rows.append((who, start, end, name))
        shown = ", ".join(f"{name}: {who} [{start}, {end}]" for who, start, end, name in rows)
        overlaps = [(x, y) for x in rows for y in rows if x[3] < y[3] and x[0] == y[0] and x[1] < y[2] and y[1] < x[2]]
        print(f"run {attempt}: {result.status.name}, {shown}" + "".join(
            f"; BUG: {x[0]} does {x[3]} and {y[3]} at once (its capacity is 1)" for x, y in overlaps))
        bad += bool(overlaps)
    print(f"{bad} of {tries} runs returned a schedule in which an agent does two activities at once")
    return 1 if bad else 0

if __name__ == "__main__":
    sys.exit(main())
