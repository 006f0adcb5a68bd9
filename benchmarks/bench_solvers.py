"""Scaling of the planners on seeded random instances, beside their baselines (medians).

Instances: two agents, a random precedence DAG (edge probability 0.15), a quarter of the sub-tasks
restricted to one agent, durations 1-20 ticks of 0.1 s, no travel, no resources (the family of the
issue's reference figures). Columns:
- cpsat: the CP-SAT model with its redundant constraints (per-agent and per-tool load with static heads
  and tails <= makespan, cumulative), symmetry breaking (identical objects and whole orders) and, where
  agents travel, the greedy solution hint; cpsat-plain: the same model without them (the baseline);
- dp: the exact DP with dominance, bounds and symmetry pruning; dijkstra: a plain Dijkstra over
  (done set, agents' running tasks), time-driven, without pruning (the baseline);
- "3 agents": the same family with three agents; "2 res.": two exclusive resources (each sub-task
  uses each with probability 0.3); "travel": four stations on a line (sequence-dependent travel), each
  task's duration including its agent's walk from its start to its end station (as a recipe step's
  does); "travel, tasks carry agents": the same without that walk (a task may move its agent across
  the line faster than walking: the earlier family, kept beside it);
- "10 Or": 26 sub-tasks, ten Or nodes over two groups of 1-2 sub-tasks each (1024 parse graphs); the DP
  chooses the options inside one search; "per graph": the DP run on each parse graph alone (the baseline);
- recipes: apple juice with 2, 3 and 4 unordered orders, two burgers in parallel, both solvers and the
  plain CP-SAT model; the shipped two-order juice task with and without the DP's pruning.
"optimal" counts the instances proven optimal within the time limit; times are medians in seconds
(an unproven instance counts its full time limit). Usage:
    .venv/bin/python benchmarks/bench_solvers.py [--seeds 3] [--time-limit 20] [--quick] [--sizes 50,100]
        [--only dp|cpsat|tools|travel|recipes]
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import re
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from xcook.compiler.parse import parse_spec
from xcook.compiler.pipeline import compile_file, compile_spec
from xcook.diagnostics import XcookError
from xcook.solvers import Problem, Schedule, SolveOptions, problem_from_aog, random_problem, validate_schedule
from xcook.solvers.cpsat import solve_cpsat
from xcook.solvers.dp import solve_dp

ROOT = Path(__file__).parent.parent


def dijkstra(problem: Problem, time_limit: float) -> tuple[int | None, bool]:
    """Plain Dijkstra over (time, done set, each agent's running task): the baseline (no travel)."""
    tasks = list(problem.tasks)
    idx = {t.id: i for i, t in enumerate(tasks)}
    agents = list(problem.agents)
    preds = [0] * len(tasks)
    for a, b in problem.precedences:
        preds[idx[b]] |= 1 << idx[a]
    full = (1 << len(tasks)) - 1
    deadline = time.monotonic() + time_limit
    start: tuple[int, int, int, tuple[tuple[int, int], ...]] = (problem.t0, 0, 0, tuple((-1, 0) for _ in agents))
    heap = [start]
    seen = set()
    while heap:
        if time.monotonic() > deadline:
            return None, False
        t, done, started, running = heapq.heappop(heap)
        if (t, done, started, running) in seen:
            continue
        seen.add((t, done, started, running))
        if done == full:
            return t, True
        idle = [k for k, (task, _) in enumerate(running) if task < 0]
        ready = [j for j in range(len(tasks)) if not started >> j & 1 and preds[j] & ~done == 0]
        options = [[-1] + [j for j in ready if agents[k] in tasks[j].duration] for k in idle]
        for pick in itertools.product(*options):
            chosen = [j for j in pick if j >= 0]
            if len(set(chosen)) < len(chosen):
                continue
            run = list(running)
            st = started
            for k, j in zip(idle, pick, strict=True):
                if j >= 0:
                    run[k] = (j, t + tasks[j].duration[agents[k]])
                    st |= 1 << j
            busy = [e for task, e in run if task >= 0]
            if not busy:
                continue
            nxt = min(busy)
            d = done
            for k, (task, e) in enumerate(run):
                if task >= 0 and e == nxt:
                    d |= 1 << task
                    run[k] = (-1, 0)
            heapq.heappush(heap, (nxt, d, st, tuple(run)))
    return None, True


def per_parse_graph(problem: Problem, time_limit: float) -> tuple[float | None, bool]:
    """The DP run on each parse graph alone (its options forced), the best kept: the baseline of
    choosing inside the search. (best makespan, whether every parse graph was solved in time)."""
    deadline = time.monotonic() + time_limit
    best = None
    for chosen in problem.choice_sets():
        left = deadline - time.monotonic()
        if left <= 0:
            return best, False
        one = replace(problem, forced=chosen)
        if not one.feasible_choice(chosen):
            continue
        try:
            s = solve_dp(one, SolveOptions(time_limit=left, seed=0, workers=1))
        except XcookError:  # no schedule within the time left
            return best, False
        if not s.optimal:
            return best, False
        best = s.makespan if best is None else min(best, s.makespan)
    return best, True


def juice_orders(k: int) -> str:
    """specs/apple_juice.xcook with ``k`` unordered orders (3 apples and a cup each)."""
    text = (ROOT / "specs" / "apple_juice.xcook").read_text()
    head, prob = text[:text.index("(define (problem")], text[text.index("(define (problem"):]
    apples = " ".join(f"apple{i}" for i in range(1, 3 * k + 1))
    cups = " ".join(f"cup{i}" for i in range(1, k + 1))
    init = " ".join([f"(at apple{i} box)" for i in range(1, 3 * k + 1)]
                    + [f"(at cup{i} cups)" for i in range(1, k + 1)])
    orders = " ".join(f"(o{j} (make-juice cup{j} apple{3 * j - 2} apple{3 * j - 1} apple{3 * j}))"
                      for j in range(1, k + 1))
    goal = " ".join(f"(delivered cup{j})" for j in range(1, k + 1))
    prob = re.sub(r"\(:objects.*?- cup\)", f"(:objects {apples} - apple {cups} - cup)", prob, flags=re.S)
    prob = re.sub(r"\(:init.*?\(hand-empty human\)", f"(:init {init} (at knife1 board) (at juicer1 juicer) "
                  "(hand-empty human)", prob, flags=re.S)
    prob = re.sub(r"\(:htn.*?\)\)\)\)\n", f"(:htn :subtasks (and {orders}))\n", prob, flags=re.S)
    prob = re.sub(r"\(:goal.*", f"(:goal (and {goal})))\n", prob, flags=re.S)
    return head + prob


def _plain(problem: Problem, options: SolveOptions) -> Schedule:
    return solve_cpsat(problem, options, redundant=False)


def _median(xs: list[float]) -> float:
    return statistics.median(xs) if xs else float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--sizes", type=lambda v: [int(x) for x in v.split(",")],
                    help="sub-task counts of the plain dp and cpsat rows (comma-separated)")
    ap.add_argument("--only", choices=["dp", "cpsat", "tools", "travel", "recipes"],
                    help="one part of the table (tools, travel: that cpsat row alone)")
    args = ap.parse_args(argv)
    opts = SolveOptions(time_limit=args.time_limit, seed=0, workers=2)
    cp_sizes = [5, 10, 20] if args.quick else [5, 10, 20, 30, 50, 100]
    dp_sizes = [5, 10, 14] if args.quick else [5, 10, 14, 18, 22]
    if args.sizes:
        cp_sizes = dp_sizes = args.sizes
    print(f"{'n':>4} {'solver':<12} {'optimal':>8} {'median s':>9} {'baseline':<12} {'optimal':>8} {'median s':>9}"
          f" {'ratio':>7}")

    def row(n: int, name: str, ok: int, secs: list[float], base: str, bok: int, bsecs: list[float]) -> None:
        m, bm = _median(secs), _median(bsecs)
        print(f"{n:>4} {name:<12} {ok:>4}/{len(secs):<3} {m:>9.3f} {base:<12} {bok:>4}/{len(bsecs):<3} {bm:>9.3f}"
              f" {bm / m if m > 0 else float('inf'):>6.1f}x", flush=True)

    def dijkstra_makespan(p: Problem, limit: float) -> tuple[float | None, bool]:
        value, proved = dijkstra(p, limit)
        return (None if value is None else value / p.ticks_per_second), proved and value is not None

    def dp_rows(label: str, sizes: list[int], base: str = "dijkstra",
                baseline: Callable[[Problem, float], tuple[float | None, bool]] = dijkstra_makespan,
                **family: int) -> None:
        for n in sizes:
            ok = bok = 0
            secs, bsecs = [], []
            for seed in range(args.seeds):
                p = random_problem(n, seed, **{"stations": 0, "resources": 0, **family})
                print(f"  {label} n={n} seed={seed} ...", file=sys.stderr)
                s = solve_dp(p, opts)
                assert validate_schedule(p, s) is None
                ok += s.optimal
                secs.append(s.seconds)
                t = time.monotonic()
                value, proved = baseline(p, args.time_limit)
                bsecs.append(time.monotonic() - t)
                bok += proved
                if proved and value is not None and s.optimal:
                    assert abs(value - s.makespan) < 1e-6, (n, seed, value, s.makespan)
            row(n, label, ok, secs, base, bok, bsecs)

    def cp_rows(label: str, sizes: list[int], gaps: bool = False, own_walk: bool = False, **family: int) -> None:
        """``gaps``: a line per seed with both makespans and the bounds of the unproven ones."""
        for n in sizes:
            ok = bok = 0
            secs: list[float] = []
            bsecs: list[float] = []
            for seed in range(args.seeds):
                p = random_problem(n, seed, own_walk=own_walk, **{"stations": 0, "resources": 0, **family})
                print(f"  {label} n={n} seed={seed} ...", file=sys.stderr)
                found = []
                for redundant in (True, False):
                    t = time.monotonic()
                    try:
                        s = solve_cpsat(p, opts, redundant=redundant)
                    except XcookError:  # no schedule at all within the limit
                        (secs if redundant else bsecs).append(time.monotonic() - t)
                        found.append("no schedule")
                        continue
                    assert validate_schedule(p, s) is None
                    found.append(f"{s.makespan:g}" + (" optimal" if s.optimal else
                                                      f" bound {s.bound:g} (gap {s.makespan / s.bound - 1:.0%})"))
                    if redundant:
                        ok += s.optimal
                        secs.append(s.seconds)
                    else:
                        bok += s.optimal
                        bsecs.append(s.seconds)
                if gaps:
                    print(f"  seed {seed}: cpsat {found[0]}, cpsat-plain {found[1]}", flush=True)
            row(n, label, ok, secs, "cpsat-plain", bok, bsecs)

    part = args.only
    if part in (None, "dp"):
        dp_rows("dp", dp_sizes)
        dp_rows("dp 3 agents", [10] if args.quick else [10, 14], agents=3)
        if not args.quick:
            dp_rows("dp 10 Or", [26], "per graph", per_parse_graph, or_nodes=10)
    every_cpsat_row = part in (None, "cpsat")
    if every_cpsat_row:
        cp_rows("cpsat", cp_sizes)
        cp_rows("cpsat 3 ag.", [20] if args.quick else [30, 50], agents=3)
    if part == "tools" or every_cpsat_row and not args.quick:
        cp_rows("cpsat 2 res.", [50], gaps=True, resources=2)
    if part == "travel" or every_cpsat_row and not args.quick:
        # a task's duration includes its agent's walk between its stations, as a recipe step's does
        cp_rows("cpsat travel", [50], gaps=True, stations=4, own_walk=True)
        # the earlier family: a task may carry its agent across the line faster than it walks (no spec can)
        cp_rows("cpsat travel, tasks carry agents", [50], gaps=True, stations=4)
    if part not in (None, "recipes"):
        return 0
    if not args.quick:
        cp_rows("cpsat 10 Or", [26], or_nodes=10)
    recipes = [(f"apple juice, {k} unordered orders", juice_orders(k)) for k in (2, 3, 4)]
    recipes.append(("two burgers in parallel (specs/burger.xcook)", (ROOT / "specs" / "burger.xcook").read_text()))
    for label, text in recipes:
        aog = compile_spec(parse_spec(text, "bench.xcook")).aog
        problem = problem_from_aog(aog)
        cells = []
        for name, solver in (("dp", solve_dp), ("cpsat", solve_cpsat), ("cpsat-plain", _plain)):
            print(f"  {label}: {name} ...", file=sys.stderr)
            try:
                s = solver(problem, opts)
            except XcookError as err:
                cells.append(f"{name} failed ({err})")
                continue
            assert validate_schedule(problem, s, aog) is None
            proof = "optimal" if s.optimal else f"bound {s.bound:g} s"
            cells.append(f"{name} {s.makespan:g} s ({proof}) in {s.seconds:.2f} s")
        print(f"{label} ({len(problem.tasks)} steps): " + ", ".join(cells), flush=True)
    spec = ROOT / "specs" / "apple_juice.xcook"
    aog = compile_file(spec).aog
    problem = problem_from_aog(aog)
    t = time.monotonic()
    dp = solve_dp(problem, opts)
    took_dp = time.monotonic() - t
    t = time.monotonic()
    try:
        plain = solve_dp(problem, opts, prune=False)
        result = f"{plain.makespan:g} s (optimal {plain.optimal})"
    except XcookError:
        result = "no schedule"
    took = time.monotonic() - t
    print(f"apple juice (two ordered orders), DP {dp.makespan:g} s in {took_dp:.3f} s; without pruning: {result} "
          f"in {took:.3f} s; pruning speed-up {took / max(took_dp, 1e-4):.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
