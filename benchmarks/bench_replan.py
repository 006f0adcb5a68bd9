"""Replan latency in simulated episodes and in games, exact (today's) beside the serving budget.

Every shipped spec is played by simulated participants (each belief error, each condition, a few
seeds). Two tables:

1. **run** (``xcook run`` / ``xcook study``: the world waits while the robot plans): every replan the
   episodes made is timed as planned (exact: the baseline), then the same problem (state and
   commitments) is solved again within the budget (``Budgeted``'s first answer): latency p50 / p95 /
   max, the share within the budget (+10 ms), the share the budget proved optimal, and how much
   longer the budget's schedule is than the exact one (mean, max).
2. **serve** (``xcook serve``: the world does not wait): the same participants play games
   (:class:`xcook.server.game.Game`, a simulated participant in the person's place) whose ticks are
   computed in a thread pool as the server's (:class:`xcook.server.workers.LocalGame`) are, one game
   after the other, as fast as they go, with the games' planner exact (``--replan-budget 0``, the baseline) or budgeted
   (default). Columns: the compute time of ticks that replanned (p50 / p95 / max), ticks longer than a
   10 Hz tick (100 ms: a participant's stall), improvements adopted, and the event loop's worst lag
   meanwhile (a heartbeat every 10 ms: whether any tick held up the other games).
3. **stress**: the replans of the episodes come late (little work left) and are cheap; a replan early
   in a busy kitchen (3 and 4 juice orders, every shipped and test recipe: at 1 s, each agent committed
   to its first planned sub-task) solved exactly (up to ``--time-limit``) and within the budget.

The machine's load (1-minute average) is printed before and after. Usage:
    .venv/bin/python benchmarks/bench_replan.py [--seeds 2] [--budget 0.1] [--specs specs/soup.xcook,...]
"""

from __future__ import annotations

import argparse
import asyncio
import concurrent.futures as cf
import glob
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from bench_solvers import juice_orders

from xcook.compiler import ir
from xcook.compiler.parse import parse_spec
from xcook.compiler.pipeline import compile_paths, compile_spec
from xcook.runtime.episode import Episode, EpisodeConfig, run_episode
from xcook.runtime.explain import CONDITIONS
from xcook.runtime.humans import ERRORS, HumanTraits
from xcook.runtime.mind import default_planner
from xcook.runtime.params import Params
from xcook.runtime.replanning import IMPROVED, Budgeted, solver_call
from xcook.server.game import Game
from xcook.server.workers import THREADS, Setup, warm_up
from xcook.solvers import Schedule, plan
from xcook.solvers.state import Commitment, WorldState

PERIOD = 0.1  # s: a 10 Hz tick


@dataclass
class Timed:
    """A planner that times its replans (not the first plan) and keeps their problems."""

    inner: object
    seconds: list[float] = field(default_factory=list)
    problems: list[tuple[WorldState, list[Commitment], Schedule]] = field(default_factory=list)

    def __call__(self, aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment]) -> Schedule:
        t0 = time.perf_counter()
        out: Schedule = self.inner(aog, state, commitments)  # type: ignore[operator]
        if state is not None and (state.time > 0 or commitments):
            self.seconds.append(time.perf_counter() - t0)
            self.problems.append((state, list(commitments), out))
        return out


def _configs(seeds: int) -> list[tuple[str, str, int]]:
    return [(c, e, s) for c in CONDITIONS for e in ERRORS for s in range(seeds)]


def _ms(xs: Sequence[float]) -> str:
    if not xs:
        return "- / - / -"
    a = np.array(xs) * 1e3
    return f"{np.percentile(a, 50):.0f} / {np.percentile(a, 95):.0f} / {a.max():.0f}"


def _params(aog: ir.AoG) -> Params:
    from xcook.evaluation.model import runtime_params

    return runtime_params(None, None, aog.name)


def in_run(spec: str, aog: ir.AoG, seeds: int, budget: float) -> list[str]:
    params = _params(aog)
    timed = Timed(default_planner())
    for condition, error, seed in _configs(seeds):
        run_episode(aog, EpisodeConfig(condition=condition, seed=seed, params=params,
                                       traits=HumanTraits(error=error)), planner=timed, spec=spec)
    quick = solver_call()
    lat, proven, excess = [], 0, []
    for state, commitments, exact in timed.problems:
        t0 = time.perf_counter()
        got = quick(aog, state, commitments, budget)
        lat.append(time.perf_counter() - t0)
        proven += got.optimal
        excess.append(100 * (got.makespan / exact.makespan - 1))
    n = len(lat)
    within = sum(x <= budget + 0.01 for x in lat)
    return [spec, str(n), _ms(timed.seconds), _ms(lat), f"{within}/{n}", f"{proven}/{n}",
            f"{np.mean(excess):.1f} / {max(excess):.1f}" if excess else "-"]


async def _serve(games: list[Game]) -> tuple[list[float], list[float], float, int]:
    """Tick each game to its end in a thread pool, as ``serve`` does; returns the compute times of
    the ticks that replanned, of all ticks, the event loop's worst lag, and improvements adopted."""
    pool = cf.ThreadPoolExecutor(THREADS, thread_name_prefix="bench-tick")
    replanned: list[float] = []
    every: list[float] = []
    lag = 0.0
    running = True

    async def heartbeat() -> None:
        nonlocal lag
        while running:
            t0 = time.perf_counter()
            await asyncio.sleep(0.01)
            lag = max(lag, time.perf_counter() - t0 - 0.01)

    async def play(game: Game) -> None:
        while not game.done():
            t0 = time.perf_counter()
            record, _, _ = await asyncio.wrap_future(pool.submit(game.step))
            took = time.perf_counter() - t0
            every.append(took)
            if "replan" in record.extra:
                replanned.append(took)

    beat = asyncio.create_task(heartbeat())
    for game in games:  # one after the other: each tick's time is its own (no other game's contention)
        await play(game)
    running = False
    await beat
    pool.shutdown()
    improved = sum(r.reason.startswith(IMPROVED) for g in games for r in g.episode.mind.replans)
    return replanned, every, lag, improved


def _game(aog: ir.AoG, spec: str, params: Params, condition: str, error: str, seed: int,
          budget: float | None) -> Game:
    """A game whose participant is a simulated human with this belief error (in the person's place)."""
    game = Game(aog, spec, "main", condition, seed, params, "bench", replan_budget=budget)
    planner = game.episode.mind.planner
    game.episode = Episode(aog, EpisodeConfig(condition=condition, seed=seed, params=params,
                                              traits=HumanTraits(error=error)), planner, spec=spec)
    return game


def in_serve(spec: str, aog: ir.AoG, seeds: int, budget: float | None) -> list[str]:
    params = _params(aog)
    warm_up(Setup(aog, spec, params, 60.0))  # as serve does before it serves (imports, word tables)
    games = [_game(aog, spec, params, c, e, s, budget) for c, e, s in _configs(seeds)]
    replanned, every, lag, improved = asyncio.run(_serve(games))
    stalls = sum(x > PERIOD for x in every)
    return [spec, "exact" if budget is None else f"{budget:g} s", str(len(replanned)), _ms(replanned),
            f"{stalls}/{len(every)}", str(improved), f"{lag * 1e3:.0f}"]


def stress(label: str, aog: ir.AoG, budget: float, limit: float) -> list[str]:
    """A replan early in a busy kitchen: at 1 s, from the start, each agent committed to its first
    planned sub-task (where most of the work is still ahead, unlike the episodes' replans)."""
    first = plan(aog, time_limit=limit)
    commitments = [Commitment(agent=a, subtask=slots[0].subtask, start=1.0)
                   for a, slots in first.agents.items() if slots]
    state = WorldState(time=1.0)
    solve = solver_call()
    t0 = time.perf_counter()
    exact = solve(aog, state, commitments, limit)
    t1 = time.perf_counter()
    quick = solve(aog, state, commitments, budget)
    t2 = time.perf_counter()
    return [label, str(len(aog.nodes)), f"{(t1 - t0) * 1e3:.0f}", "yes" if exact.optimal else "no",
            f"{(t2 - t1) * 1e3:.0f}", "yes" if quick.optimal else "no",
            f"{100 * (quick.makespan / exact.makespan - 1):.1f}"]


def table(head: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    return "\n".join(lines + ["| " + " | ".join(r) + " |" for r in rows])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=2)
    ap.add_argument("--budget", type=float, default=Budgeted().budget)
    ap.add_argument("--specs", default=",".join(sorted(glob.glob("specs/*.xcook"))))
    ap.add_argument("--stress", default=",".join(sorted(glob.glob("specs/*.xcook") + glob.glob("tests/data/*.xcook"))),
                    help="specs for the stress table (besides 3 and 4 juice orders)")
    ap.add_argument("--time-limit", type=float, default=20.0, help="the exact replans' time limit in the stress table")
    args = ap.parse_args()
    specs = [s for s in args.specs.split(",") if s]
    print(f"load {os.getloadavg()[0]:.2f}; {len(_configs(args.seeds))} participants per spec; "
          f"budget {args.budget:g} s", flush=True)
    rows = []
    for spec in specs:
        rows.append(in_run(spec, compile_paths([spec]).aog, args.seeds, args.budget))
        print(f"  run: {spec} done", flush=True)
    print("\nrun: replan latency (ms, p50 / p95 / max), exact (the baseline) vs the same problems within the budget")
    print(table(["spec", "replans", "exact", "budget", "within budget", "budget proven",
                 "budget longer (%: mean / max)"], rows))
    rows = []
    for spec in specs:
        aog = compile_paths([spec]).aog
        for budget in (None, args.budget):
            rows.append(in_serve(spec, aog, args.seeds, budget))
        print(f"  serve: {spec} done", flush=True)
    print("\nserve: the spec's games, one after the other, ticks computed in the thread pool; stalls = ticks "
          "over 100 ms")
    print(table(["spec", "replan budget", "ticks that replanned", "their ms (p50 / p95 / max)", "stalls",
                 "improved", "loop lag max (ms)"], rows))
    rows = []
    for label, text in [(f"apple juice, {k} unordered orders", juice_orders(k)) for k in (3, 4)]:
        rows.append(stress(label, compile_spec(parse_spec(text, "bench.xcook")).aog, args.budget, args.time_limit))
    for spec in args.stress.split(","):
        if spec:
            rows.append(stress(spec, compile_paths([spec]).aog, args.budget, args.time_limit))
    print(f"\nstress: a replan at 1 s of a busy kitchen, exact (time limit {args.time_limit:g} s) vs the budget "
          "(ms; longer = the budget's schedule above the exact one's, %)")
    print(table(["recipe", "AoG nodes", "exact ms", "proven", "budget ms", "proven", "longer %"], rows))
    print(f"\nload {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
