"""Issue 25's moonshot check: does the simulation find what the paper found, at the paper's group
sizes, as often as a well-powered replication would?

It runs the apple-juice study (control 7, heuristic 10, mind 10 by default) on ten study seeds it
draws itself (``secrets``: not chosen by anyone; printed, so a run can be repeated with ``--seeds``)
and prints, per seed, the first order's means, the Tukey mind-control p, the second order's ANOVA p
and the first order's eta^2; then the counts against the issue's targets (mind below control on
order 1 in >= 9/10, Tukey mind-control p < .05 in >= 5/10, no significant order-2 difference in
>= 8/10) and eta^2's mean with a 95% interval over the seeds beside the paper's .15 (and the eta^2
expected with no effect at all, (k - 1) / (N - 1)).

Run: ``.venv/bin/python benchmarks/moonshot.py [--sizes 7,10,10] [--design blocked] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import os
import secrets
import time
from pathlib import Path

import numpy as np
from scipy import stats as st

from xcook.compiler.pipeline import compile_file
from xcook.runtime.params import DEFAULT
from xcook.study.analysis import analyse
from xcook.study.participant import DESIGNS, Participant
from xcook.study.population import DEFAULT_POPULATION, load_population
from xcook.study.study import Design, simulate

ROOT = Path(__file__).resolve().parent.parent
CONDITIONS = ("control", "heuristic", "mind")
PAPER_ETA2 = 0.15  # F(2, 24) = 2.038: eta^2 = 2 F / (2 F + 24)


def eta_squared(groups: list[list[float]]) -> float:
    """The share of the variance of the pooled values that lies between the groups."""
    pooled = np.concatenate([np.asarray(g, dtype=float) for g in groups])
    total = float(np.sum((pooled - pooled.mean()) ** 2))
    between = sum(len(g) * (float(np.mean(g)) - pooled.mean()) ** 2 for g in groups)
    return between / total if total > 0 else 0.0


def order_times(participants: list[Participant], condition: str, k: int) -> list[float]:
    return [p.order_times[k] for p in participants if p.condition == condition and len(p.order_times) > k]


def one_seed(aog: object, design: Design, workers: int) -> dict[str, float]:
    participants = simulate(aog, design, workers=workers, progress=False)  # type: ignore[arg-type]
    stats = analyse(participants, design.describe())
    blocks = {b["order"]: b for b in stats["orders"]}  # type: ignore[attr-defined]
    first = blocks[1]
    tukey = next(t for t in first["tukey"] if {t["a"], t["b"]} == {"control", "mind"})
    means = {c: float(np.mean(order_times(participants, c, 0))) for c in CONDITIONS}
    return {**means, "tukey_p": float(tukey["p"]), "anova1_p": float(first["anova"]["p"]),
            "anova2_p": float(blocks[2]["anova"]["p"]) if 2 in blocks else float("nan"),
            "eta2": eta_squared([order_times(participants, c, 0) for c in CONDITIONS])}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="7,10,10", help="control,heuristic,mind (default the paper's 7,10,10)")
    ap.add_argument("--seeds", help="comma-separated study seeds (default: ten drawn with secrets)")
    ap.add_argument("--n-seeds", type=int, default=10)
    ap.add_argument("--design", choices=DESIGNS, default="blocked")
    ap.add_argument("--population", help="a population JSON (default: the study's default population)")
    ap.add_argument("--spec", default=str(ROOT / "specs" / "apple_juice.xcook"))
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    sizes = [int(x) for x in args.sizes.split(",")]
    seeds = ([int(x) for x in args.seeds.split(",")] if args.seeds else
             [secrets.randbits(31) for _ in range(args.n_seeds)])
    population = load_population(args.population) if args.population else DEFAULT_POPULATION
    aog = compile_file(args.spec).aog
    print(f"{Path(args.spec).name}, sizes {dict(zip(CONDITIONS, sizes, strict=True))}, design {args.design}, "
          f"seeds {','.join(map(str, seeds))}")
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the start")
    print("| seed | order 1: control / heuristic / mind (s) | ANOVA 1 p | Tukey mind-control p | ANOVA 2 p | eta^2 |")
    print("|---|---|---|---|---|---|")
    t0 = time.perf_counter()
    rows = []
    for seed in seeds:
        design = Design(spec=args.spec, conditions=dict(zip(CONDITIONS, sizes, strict=True)), seed=seed,
                        population=population, params=DEFAULT, assignment=args.design)
        r = one_seed(aog, design, args.workers)
        rows.append(r)
        print(f"| {seed} | {r['control']:.1f} / {r['heuristic']:.1f} / {r['mind']:.1f} | {r['anova1_p']:.3f} | "
              f"{r['tukey_p']:.3f} | {r['anova2_p']:.3f} | {r['eta2']:.3f} |", flush=True)
    n = len(rows)
    below = sum(r["mind"] < r["control"] for r in rows)
    tukey = sum(r["tukey_p"] < 0.05 for r in rows)
    null2 = sum(not r["anova2_p"] < 0.05 for r in rows)
    eta = np.array([r["eta2"] for r in rows])
    half = float(st.t.ppf(0.975, n - 1) * eta.std(ddof=1) / np.sqrt(n)) if n > 1 else float("nan")
    print(f"\nmind below control on order 1: {below}/{n} (target >= 9/10)")
    print(f"Tukey mind-control p < .05:    {tukey}/{n} (target >= 5/10)")
    print(f"no significant order-2 ANOVA: {null2}/{n} (target >= 8/10)")
    print(f"order-1 eta^2: mean {eta.mean():.3f}, 95% interval of the mean [{max(eta.mean() - half, 0):.3f}, "
          f"{min(eta.mean() + half, 1):.3f}], range {eta.min():.3f}-{eta.max():.3f}; paper {PAPER_ETA2}; "
          f"expected with no effect {(len(sizes) - 1) / (sum(sizes) - 1):.3f}")
    print(f"{time.perf_counter() - t0:.0f} s wall, load average {os.getloadavg()[0]:.1f} at the end")


if __name__ == "__main__":
    main()
