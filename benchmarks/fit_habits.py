"""The population's habits fitted from the Overcooked-AI human-human trials (xcook.study.habits):
the fit on the 2019 trials (the population's defaults), the same measurements on the held-out 2020
trials, and whether each held-out value is inside the fit's 95% interval.

Run: ``.venv/bin/python benchmarks/fit_habits.py [TRAINING HELD_OUT]`` (default: tests/corpus/overcooked;
the full release from ``xcook data fetch`` can be given instead).
"""

from __future__ import annotations

import sys
from pathlib import Path

from xcook.logs.overcooked.source import read_trials
from xcook.study.habits import Habits, fit
from xcook.study.population import Population

CORPUS = Path(__file__).resolve().parent.parent / "tests" / "corpus" / "overcooked"


def main() -> None:
    training, held_out = (sys.argv[1:3] if len(sys.argv) >= 3 else
                          (CORPUS / "dummy_2019_hh_trials_all.pickle", CORPUS / "dummy_2020_hh_trials.csv"))
    fitted, other = fit(read_trials(training)), fit(read_trials(held_out))
    holds = fitted.holds(other)
    defaults = Population()
    print(f"training: {Path(training).name} ({fitted.trials} trials, {fitted.pauses} pauses); "
          f"held out: {Path(held_out).name} ({other.trials} trials, {other.pauses} pauses)")
    print("| habit | fit (95% interval) | population default | held out | held out inside the interval |")
    print("|---|---|---|---|---|")
    for name in ("speed_sd", "pause", "pause_spread"):
        lo, hi = getattr(fitted, f"{name}_ci")
        print(f"| {name} | {getattr(fitted, name):.3f} ({lo:.3f}-{hi:.3f}) | {getattr(defaults, name)} | "
              f"{getattr(other, name):.3f} | {'yes' if holds[name] else 'no'} |")
    print(f"speed log-ratios per trial: training {_ratios(fitted)}, held out {_ratios(other)}")


def _ratios(h: Habits) -> str:
    return ", ".join(f"{r:+.2f}" for r in h.ratios)


if __name__ == "__main__":
    main()
