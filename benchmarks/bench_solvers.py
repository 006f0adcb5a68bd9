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
- "orders": :func:`partial_order_orders`, 2-4 identical orders of a random dish (6-10 sub-tasks under a
  random partial order, an Or node for who fetches each shelf item, a stove of capacity 1), compiled from
  the spec text; dp, cpsat and cpsat-plain on every seed, a line per seed, and the solvers' agreement
  checked wherever two of them prove;
- "aries": the peer (benchmarks/aries_peer.py: Aries through unified-planning, the ``bench`` extra) on the
  random instances it can express (no travel; with and without two tools), beside CP-SAT in the same run:
  proven / valid / invalid (xcook's validator rejects it: benchmarks/aries_overlap.py), median seconds,
  and the median ratio of its valid makespans to CP-SAT's;
- recipes: apple juice with 2, 3 and 4 unordered orders, two burgers in parallel, two plated burgers with
  partially ordered sub-tasks and Or nodes (tests/data/burger_plates.xcook), both solvers and the
  plain CP-SAT model; the shipped two-order juice task with and without the DP's pruning.
Every row ends with the machine's load average (1 min) at its start and end: the runs share the cores.
"optimal" counts the instances proven optimal within the time limit; times are medians in seconds
(an unproven instance counts its full time limit). Usage:
    .venv/bin/python benchmarks/bench_solvers.py [--seeds 3] [--time-limit 20] [--quick] [--sizes 50,100]
        [--only dp|cpsat|tools|travel|orders|aries|recipes] [--orders 2,3,4]
"""

from __future__ import annotations

import argparse
import heapq
import itertools
import os
import random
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


ORDERS_DOMAIN = """; {title}
(define (domain kitchen-orders)
  (:requirements :typing :negative-preconditions :hierarchy :xcook)
  (:types item - object)
  (:predicates (at ?o - object ?s - station) (holding ?a - agent ?o - object) (hand-empty ?a - agent)
               (chopped ?i - item) (cooked ?i - item))
  (:action pick
    :parameters (?a - agent ?i - item ?s - station)
    :location ?s
    :duration ((human 1.0) (robot 1.5))
    :precondition (and (at ?i ?s) (hand-empty ?a))
    :effect (and (holding ?a ?i) (not (at ?i ?s)) (not (hand-empty ?a))))
  (:action place
    :parameters (?a - agent ?i - item ?s - station)
    :location ?s
    :duration ((human 1.0) (robot 1.5))
    :precondition (holding ?a ?i)
    :effect (and (at ?i ?s) (hand-empty ?a) (not (holding ?a ?i))))
  (:action chop
    :parameters (?a - agent ?i - item)
    :location board
    :agents (human)
    :duration ((human 2.5))
    :precondition (and (at ?i board) (hand-empty ?a) (not (chopped ?i)))
    :effect (chopped ?i))
  (:action cook
    :parameters (?a - agent ?i - item)
    :location stove
    :passive
    :duration 6.0
    :precondition (and (at ?i stove) (hand-empty ?a) (not (cooked ?i)))
    :effect (cooked ?i))
  (:task fetch :parameters (?i - item))
  (:task prep :parameters (?i - item))
  (:task heat :parameters (?i - item))
  (:task dish :parameters ({params}))
  (:method dish-in-parts
    :parameters ({params})
    :task (dish {args})
    :subtasks (and {subtasks})
    :ordering (and {ordering}))
  ; who fetches is a choice of method (an Or node)
  (:method fetch-by-human
    :parameters (?i - item)
    :task (fetch ?i)
    :ordered-subtasks (and (pick human ?i shelf) (place human ?i counter)))
  (:method fetch-by-robot
    :parameters (?i - item)
    :task (fetch ?i)
    :ordered-subtasks (and (pick robot ?i shelf) (place robot ?i counter)))
  (:method chop-at-board
    :parameters (?i - item ?a - agent)
    :task (prep ?i)
    :ordered-subtasks (and (pick ?a ?i fridge) (place ?a ?i board) (chop ?a ?i) (pick ?a ?i board)
                           (place ?a ?i counter)))
  (:method cook-on-stove
    :parameters (?i - item ?a - agent)
    :task (heat ?i)
    :ordered-subtasks (and (pick ?a ?i fridge) (place ?a ?i stove) (cook ?a ?i))))

(define (problem orders)
  (:domain kitchen-orders)
  (:objects {objects} - item)
  (:agents (human :start h :speed 1.0) (robot :start r :speed 0.8))
  (:layout "XXFXXSXXBX"
           "X        X"
           "X h    r X"
           "X        X"
           "XXXXGXXCXX")
  (:stations (F fridge) (S shelf) (B board) (G stove :capacity 1) (C counter))
  (:init {init} (hand-empty human) (hand-empty robot))
  (:htn :subtasks (and {orders}))
  (:goal (and {goal})))
"""


def partial_order_orders(k: int, seed: int, parts: int | None = None, edge_p: float = 0.3) -> str:
    """A spec of ``k`` identical orders of one random dish: 6-10 sub-tasks (or ``parts``) under a random
    partial order (each pair ordered with probability ``edge_p``); each sub-task fetches an item from
    the shelf (an Or node: the human's method or the robot's), chops one at the board (the human only)
    or cooks one on the stove (a passive process, capacity 1)."""
    rng = random.Random(seed)
    m = parts if parts is not None else rng.randint(6, 10)
    kinds = [rng.choice(["fetch", "prep", "heat"]) for _ in range(m)]
    params = " ".join(f"?x{i} - item" for i in range(m))
    edges = [(i, j) for i in range(m) for j in range(i + 1, m) if rng.random() < edge_p]
    subtasks = " ".join(f"(s{i} ({kind} ?x{i}))" for i, kind in enumerate(kinds))
    ordering = " ".join(f"(< s{i} s{j})" for i, j in edges)
    objects = [[f"o{j}i{i}" for i in range(m)] for j in range(1, k + 1)]
    home = {"fetch": "shelf", "prep": "fridge", "heat": "fridge"}
    made = {"fetch": "(at {x} counter)", "prep": "(chopped {x})", "heat": "(cooked {x})"}
    init = " ".join(f"(at {x} {home[kind]})" for obj in objects for x, kind in zip(obj, kinds, strict=True))
    goal = " ".join(made[kind].format(x=x) for obj in objects for x, kind in zip(obj, kinds, strict=True))
    orders = " ".join(f"(d{j} (dish {' '.join(obj)}))" for j, obj in enumerate(objects, 1))
    title = f"{k} orders of a random dish of {m} partially ordered sub-tasks (seed {seed})"
    return ORDERS_DOMAIN.format(title=title, params=params, args=" ".join(f"?x{i}" for i in range(m)),
                                subtasks=subtasks, ordering=ordering or "", objects=" ".join(sum(objects, [])),
                                init=init, goal=goal, orders=orders)


def _plain(problem: Problem, options: SolveOptions) -> Schedule:
    return solve_cpsat(problem, options, redundant=False)


def _median(xs: list[float]) -> float:
    return statistics.median(xs) if xs else float("nan")


def order_rows(counts: list[int], seeds: int, opts: SolveOptions) -> None:
    """The partial-order family: a line per seed (each solver's makespan and proof) and a row per order
    count: dp, cpsat (proven, median s) beside cpsat-plain (the baseline)."""
    for k in counts:
        load = os.getloadavg()[0]
        proven: dict[str, int] = {"dp": 0, "cpsat": 0, "cpsat-plain": 0}
        secs: dict[str, list[float]] = {name: [] for name in proven}
        for seed in range(seeds):
            aog = compile_spec(parse_spec(partial_order_orders(k, seed), "orders.xcook")).aog
            problem = problem_from_aog(aog)
            cells, optima = [], set()
            for name, solver in (("dp", solve_dp), ("cpsat", solve_cpsat), ("cpsat-plain", _plain)):
                print(f"  orders k={k} seed={seed}: {name} ...", file=sys.stderr)
                t = time.monotonic()
                try:
                    s = solver(problem, opts)
                except XcookError:  # no schedule within the limit
                    secs[name].append(time.monotonic() - t)
                    cells.append(f"{name} no schedule")
                    continue
                assert validate_schedule(problem, s, aog) is None
                secs[name].append(s.seconds)
                proven[name] += s.optimal
                if s.optimal:
                    optima.add(s.makespan)
                cells.append(f"{name} {s.makespan:g}" + (" optimal" if s.optimal else f" bound {s.bound:g}")
                             + f" {s.seconds:.1f} s")
            assert len(optima) <= 1, (k, seed, cells)  # the solvers that prove agree
            print(f"  orders k={k} seed {seed} ({len(problem.tasks)} steps, {len(problem.or_groups())} Or): "
                  + ", ".join(cells), flush=True)
        n = len(secs["dp"])
        print(f"orders k={k}: dp {proven['dp']}/{n} {_median(secs['dp']):.2f} s, cpsat {proven['cpsat']}/{n} "
              f"{_median(secs['cpsat']):.2f} s; baseline cpsat-plain {proven['cpsat-plain']}/{n} "
              f"{_median(secs['cpsat-plain']):.2f} s  load {load:.1f}-{os.getloadavg()[0]:.1f}", flush=True)


def aries_rows(families: list[tuple[int, int]], seeds: int, opts: SolveOptions) -> None:
    """The peer beside CP-SAT on random instances without travel: ``(n, tools)`` per row."""
    try:
        from aries_peer import out_of_reach, solve_aries  # benchmarks/ is on the path when this file runs
    except ImportError as err:
        print(f"aries: not installed ({err}); pip install -e '.[bench]'")
        return
    for n, tools in families:
        load = os.getloadavg()[0]
        proven = valid = invalid = cp_proven = 0
        secs, cp_secs, ratios = [], [], []
        for seed in range(seeds):
            problem = random_problem(n, seed, stations=0, resources=tools)
            assert not out_of_reach(problem), out_of_reach(problem)
            print(f"  aries n={n} tools={tools} seed={seed} ...", file=sys.stderr)
            cp = solve_cpsat(problem, opts)
            cp_proven += cp.optimal
            cp_secs.append(cp.seconds)
            t = time.monotonic()
            try:
                peer, status = solve_aries(problem, opts.time_limit)
            except Exception as err:  # the peer's own failures are part of the row, not a crash of the run
                peer, status = None, f"error: {err}"
            secs.append(time.monotonic() - t)
            why = validate_schedule(problem, peer) if peer is not None else None
            if peer is None:
                verdict = f"no schedule ({status})"
            elif why is not None:
                invalid += 1
                verdict = f"INVALID {peer.makespan:g} ({status}): {why.kind}: {why.message}"
            else:
                valid += 1
                proven += peer.optimal
                ratios.append(peer.makespan / cp.makespan)
                verdict = f"{peer.makespan:g} ({status})"
            print(f"  aries n={n} tools={tools} seed {seed}: aries {verdict} in {secs[-1]:.1f} s; cpsat {cp.makespan:g}"
                  f" ({'optimal' if cp.optimal else f'bound {cp.bound:g}'}) in {cp.seconds:.2f} s", flush=True)
        ratio = f"{_median(ratios):.2f}x" if ratios else "-"
        print(f"aries n={n} tools={tools}: proven {proven}/{seeds}, valid {valid}/{seeds}, invalid {invalid}, median "
              f"{_median(secs):.2f} s, makespan {ratio} CP-SAT's; cpsat proven {cp_proven}/{seeds}, median "
              f"{_median(cp_secs):.2f} s  load {load:.1f}-{os.getloadavg()[0]:.1f}", flush=True)
    for spec in sorted((ROOT / "specs").glob("*.xcook")):  # what the translation leaves out of the recipes
        why = out_of_reach(problem_from_aog(compile_file(spec).aog))
        print(f"aries: {spec.name} {'out of reach: ' + why if why else 'in reach'}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--sizes", type=lambda v: [int(x) for x in v.split(",")],
                    help="sub-task counts of the plain dp and cpsat rows (comma-separated)")
    ap.add_argument("--only", choices=["dp", "cpsat", "tools", "travel", "orders", "aries", "recipes"],
                    help="one part of the table (tools, travel: that cpsat row alone)")
    ap.add_argument("--orders", type=lambda v: [int(x) for x in v.split(",")], default=[2, 3, 4],
                    help="order counts of the partial-order family (comma-separated)")
    args = ap.parse_args(argv)
    opts = SolveOptions(time_limit=args.time_limit, seed=0, workers=2)
    cp_sizes = [5, 10, 20] if args.quick else [5, 10, 20, 30, 50, 100]
    dp_sizes = [5, 10, 14] if args.quick else [5, 10, 14, 18, 22]
    if args.sizes:
        cp_sizes = dp_sizes = args.sizes
    print(f"{'n':>4} {'solver':<12} {'optimal':>8} {'median s':>9} {'baseline':<12} {'optimal':>8} {'median s':>9}"
          f" {'ratio':>7}")

    load_at = [os.getloadavg()[0]]  # the load when the current row started

    def row(n: int, name: str, ok: int, secs: list[float], base: str, bok: int, bsecs: list[float]) -> None:
        m, bm = _median(secs), _median(bsecs)
        now = os.getloadavg()[0]
        print(f"{n:>4} {name:<12} {ok:>4}/{len(secs):<3} {m:>9.3f} {base:<12} {bok:>4}/{len(bsecs):<3} {bm:>9.3f}"
              f" {bm / m if m > 0 else float('inf'):>6.1f}x  load {load_at[0]:.1f}-{now:.1f}", flush=True)
        load_at[0] = now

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
    if part in (None, "orders"):
        order_rows(args.orders, args.seeds, opts)
    if part in (None, "aries"):
        aries_rows([(10, 0), (20, 0), (50, 0), (50, 2)], args.seeds, opts)
    if part not in (None, "recipes"):
        return 0
    if not args.quick:
        cp_rows("cpsat 10 Or", [26], or_nodes=10)
    recipes = [(f"apple juice, {k} unordered orders", juice_orders(k)) for k in (2, 3, 4)]
    recipes.append(("two burgers in parallel (specs/burger.xcook)", (ROOT / "specs" / "burger.xcook").read_text()))
    recipes.append(("two plated burgers, partial order and Or nodes (tests/data/burger_plates.xcook)",
                    (ROOT / "tests" / "data" / "burger_plates.xcook").read_text()))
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
