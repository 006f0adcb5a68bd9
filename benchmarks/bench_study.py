"""Study throughput: a 30-per-condition simulated apple-juice study (90 participants, both orders)
with 1 and 2 local worker processes, beside each other in the same run, and a check that both
give identical results. Target (issue 14): under 60 s with 2 workers.

Run: ``.venv/bin/python benchmarks/bench_study.py [--participants N] [--workers 1,2]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from pathlib import Path

from xcook.compiler.pipeline import compile_file
from xcook.runtime.params import DEFAULT
from xcook.study.analysis import analyse
from xcook.study.population import DEFAULT_POPULATION
from xcook.study.results import results_csv
from xcook.study.stats import fmt_p
from xcook.study.study import Design, simulate

ROOT = Path(__file__).resolve().parent.parent


def _cpu() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--participants", type=int, default=30, help="per condition (default 30)")
    ap.add_argument("--workers", default="1,2")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args()
    spec = ROOT / "specs" / "apple_juice.xcook"
    aog = compile_file(spec).aog
    design = Design(spec=str(spec.relative_to(ROOT)), conditions=dict.fromkeys(("control", "heuristic", "mind"),
                    args.participants), seed=args.seed, population=DEFAULT_POPULATION, params=DEFAULT)
    n = sum(design.conditions.values())
    print(f"{n} participants (apple juice, two orders, {args.participants} per condition), seed {args.seed}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start "
          "(CPU s = this process and its workers; wall ~ CPU / K only on idle cores)")
    print(f"{'workers':>7} | {'wall (s)':>8} | {'participants/s':>14} | {'vs 1 worker':>11} | {'CPU s':>6} | "
          f"{'CPU s/participant':>17}")
    base, csvs, participants = None, [], []
    for k in [int(x) for x in args.workers.split(",")]:
        t0, c0 = time.perf_counter(), _cpu()
        participants = simulate(aog, design, workers=k, progress=False)
        wall, cpu = time.perf_counter() - t0, _cpu() - c0
        base = base or wall
        csvs.append(results_csv(participants))
        print(f"{k:>7} | {wall:>8.1f} | {n / wall:>14.2f} | {base / wall:>10.2f}x | {cpu:>6.1f} | {cpu / n:>17.2f}")
    print(f"identical results.csv across worker counts: {all(c == csvs[0] for c in csvs)}")
    stats = analyse(participants, design.describe())
    for block in stats["orders"]:  # type: ignore[attr-defined]
        a = block["anova"]
        means = ", ".join(f"{c} {g['mean']:.1f} ± {g['sd']:.1f}" for c, g in block["groups"].items())
        print(f"order {block['order']}: {means} s; F({a['df_between']}, {a['df_within']}) = {a['F']:.2f}, "
              f"{fmt_p(a['p'])}")
        for t in block["tukey"]:
            print(f"    Tukey {t['a']} - {t['b']}: {t['diff']:+.1f} s, {fmt_p(t['p'])}")


if __name__ == "__main__":
    main()
