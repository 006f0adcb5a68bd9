"""Runtime latency: one inference update by number of candidates and window length (median, p95),
DTW (dtaidistance C vs numpy), the samplers, and a full simulated two-order apple-juice episode.

Targets (issues 5 and 13): an update under 5 ms median with 8 candidates (20x headroom at 10 Hz),
for each evidence mode, beside the paper's window update (the old engine); a full episode under
10 s. Run: ``.venv/bin/python benchmarks/bench_runtime.py [--quick]`` (``--quick``: the first table).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from xcook.compiler.pipeline import compile_file
from xcook.runtime.dtw import dtw_distance, dtw_numpy
from xcook.runtime.episode import EpisodeConfig, run_episode
from xcook.runtime.humans import HumanTraits
from xcook.runtime.inference import IDLE, OTHER, Candidate, Inference
from xcook.runtime.params import Params
from xcook.runtime.sampling import GridSampler, RRTStarSampler, noisy_path
from xcook.runtime.world import World

ROOT = Path(__file__).resolve().parent.parent


ENGINES = {  # evidence mode -> the parameters it runs with
    "window": {"evidence": "window"},  # the paper's update as written: the old engine's
    "dtw": {"evidence": "dtw", "window": 2.0, "temperature": 0.2},  # params/dtw.json: counted once
    "progress": {"evidence": "progress"},
}


def update_latency(n_candidates: int, window: float, sampler: str, evidence: str = "window") -> tuple[float, float]:
    """Median and p95 (ms) of Inference.observe along walks: ``n_candidates - 2`` sub-task candidates
    spread over the kitchen's 4 stations (candidates with the same target share the likelihood, as
    in the runtime), plus idle and other; the sampler's caches warm up as in an episode."""
    aog = compile_file(ROOT / "specs" / "salad.xcook").aog
    world = World(aog)
    k = world.kitchen
    stations = [s.name for s in aog.layout.stations]
    cands = [Candidate(f"c{i}", f"c{i}", stations[i % len(stations)]) for i in range(n_candidates - 2)]
    cands += [Candidate(IDLE, IDLE, None), Candidate(OTHER, OTHER, None)]
    params = Params.model_validate({**ENGINES[evidence], "window": window, "sampler": sampler})
    samp = GridSampler(k, params.samples, params.sample_noise, 0) if sampler == "grid" else \
        RRTStarSampler(k, 8, params.rrt_iterations, params.rrt_range, 0)
    inf = Inference(k, samp, params, speed=1.0, tick=0.1)
    rng = np.random.default_rng(0)
    times = []
    for _ in range(3):
        path = noisy_path(k, world.cell("human"), k.station_distances(stations[int(rng.integers(4))]), 3.0, rng)
        world.command_path("human", path)
        while world.bodies["human"].moving:
            world.step()
            t0 = time.perf_counter()
            inf.observe(world.t, tuple(world.bodies["human"].pos), cands)
            times.append(time.perf_counter() - t0)
    arr = np.array(times[5:]) * 1e3
    return float(np.median(arr)), float(np.percentile(arr, 95))


def main() -> int:
    print("inference update latency (ms), 8 candidates, salad kitchen: the evidence modes of the one engine")
    print(f"{'evidence':<10} {'window s':>8} {'median':>8} {'p95':>8} {'target':>8} {'ratio':>7} {'vs window':>10}")
    base, _ = update_latency(8, 1.5, "grid", "window")
    for evidence, cfg in ENGINES.items():
        window = float(cfg.get("window", 1.5))  # type: ignore[arg-type]
        med, p95 = update_latency(8, window, "grid", evidence)
        print(f"{evidence:<10} {window:>8.1f} {med:>8.3f} {p95:>8.3f} {5.0:>8.1f} {med / 5.0:>7.3f} "
              f"{med / base:>10.2f}")
    if "--quick" in sys.argv:
        return 0
    print("\ninference update latency (ms), salad kitchen (4 stations), idle and other included")
    print(f"{'sampler':<8} {'cands':>5} {'window s':>8} {'median':>8} {'p95':>8} {'target':>8} {'ratio':>7}")
    for sampler in ("grid", "rrtstar"):
        for n in (4, 8, 16):
            for window in (1.0, 1.5, 3.0):
                med, p95 = update_latency(n, window, sampler)
                print(f"{sampler:<8} {n:>5} {window:>8.1f} {med:>8.3f} {p95:>8.3f} {5.0:>8.1f} {med / 5.0:>7.3f}")

    rng = np.random.default_rng(0)
    pairs = [(rng.normal(size=(16, 2)), rng.normal(size=(16, 2))) for _ in range(200)]
    t0 = time.perf_counter()
    for a, b in pairs:
        dtw_distance(a, b)
    c_time = (time.perf_counter() - t0) / len(pairs) * 1e6
    t0 = time.perf_counter()
    for a, b in pairs:
        dtw_numpy(a, b)
    np_time = (time.perf_counter() - t0) / len(pairs) * 1e6
    print("\nDTW of two 16-point 2-D trajectories (us per call)")
    print(f"{'dtaidistance C':<16} {c_time:>8.1f}   {'numpy baseline':<16} {np_time:>8.1f}   "
          f"speed-up {np_time / c_time:>6.1f}x")

    aog = compile_file(ROOT / "specs" / "salad.xcook").aog
    k = World(aog).kitchen
    t0 = time.perf_counter()
    RRTStarSampler(k, 8, 300, 0.7, 0).paths((2, 2), "board")
    rrt = time.perf_counter() - t0
    t0 = time.perf_counter()
    GridSampler(k, 16, 2.0, 0).paths((2, 2), "board")
    grid = time.perf_counter() - t0
    print("\nsampling one (start, station) pair, cold cache (ms)")
    print(f"{'RRT* (OMPL), 8 trees x 300 it.':<32} {rrt * 1e3:>8.1f}   {'grid, 16 noisy paths':<22} {grid * 1e3:>8.2f}")

    juice = compile_file(ROOT / "specs" / "apple_juice.xcook").aog
    print("\nfull simulated two-order apple-juice episode (wall s; target 10 s)")
    print(f"{'condition':<10} {'belief':<13} {'sampler':<8} {'sim s':>7} {'wall s':>7} {'ratio':>7} "
          f"{'expl':>5} {'replans':>7}")
    for condition, error, sampler in [("control", "none", "grid"), ("mind", "none", "grid"),
                                      ("mind", "precondition", "grid"), ("heuristic", "assignment", "grid"),
                                      ("mind", "none", "rrtstar")]:
        params = Params(sampler=sampler)  # type: ignore[arg-type]
        t0 = time.perf_counter()
        s = run_episode(juice, EpisodeConfig(condition=condition, seed=0, params=params,
                                             traits=HumanTraits(error=error)))  # type: ignore[arg-type]
        wall = time.perf_counter() - t0
        print(f"{condition:<10} {error:<13} {sampler:<8} {s.total_time:>7.1f} {wall:>7.2f} {wall / 10:>7.3f} "
              f"{len(s.explanations):>5} {s.replans:>7}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
