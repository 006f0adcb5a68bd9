"""Whole-process start-up of xcook commands beside a bare ``python -c pass``, in the same run; print
medians, minima and ratios.

    .venv/bin/python benchmarks/bench_startup.py [--repeat N]

Each row is a fresh process (``python -m xcook ...``, what the ``xcook`` script runs), timed from spawn
to exit; the rows are run in turn, N rounds, so they share the machine's load. Targets (issue 10):
``--version`` within 5x ``python -c pass``; ``check specs/salad.xcook`` under 0.3 s. The parser tables
are cached on disk after the first run (``$XCOOK_CACHE``, see xcook/compiler/grammar.py); the "cold
cache" row gives each run an empty cache folder, as the very first run after installing does. The children
run with bytecode caching on (``PYTHONDONTWRITEBYTECODE`` removed), as after any ``pip install``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
XCOOK = [PY, "-m", "xcook"]

# (label, command, target in seconds or as a multiple of `python -c pass`, cold parser cache)
ROWS: list[tuple[str, list[str], str, bool]] = [
    ("python -c pass", [PY, "-c", "pass"], "", False),
    ("xcook --version", [*XCOOK, "--version"], "5x", False),
    ("xcook --help", [*XCOOK, "--help"], "", False),
    ("xcook plan --help", [*XCOOK, "plan", "--help"], "", False),
    ("xcook check specs/salad.xcook", [*XCOOK, "check", "specs/salad.xcook"], "0.3", False),
    ("xcook check specs/salad.xcook, cold cache", [*XCOOK, "check", "specs/salad.xcook"], "", True),
    ("xcook check specs/apple_juice.xcook", [*XCOOK, "check", "specs/apple_juice.xcook"], "", False),
    ("xcook plan specs/salad.xcook --solver dp", [*XCOOK, "plan", "specs/salad.xcook", "--solver", "dp"], "", False),
]


def run_once(cmd: list[str], cold: bool) -> tuple[float, float]:
    """Wall-clock and CPU (user + system) seconds of one run."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as tmp:
        if cold:
            env["XCOOK_CACHE"] = tmp
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        seconds = time.perf_counter() - t
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({proc.returncode}): {proc.stderr.decode()[-500:]}")
    return seconds, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--repeat", type=int, default=10, help="rounds (median and minimum over them)")
    args = ap.parse_args()
    for _, cmd, _, cold in ROWS:  # warm the OS file cache and the parser cache once
        run_once(cmd, cold)
    times: list[list[float]] = [[] for _ in ROWS]
    cpu: list[list[float]] = [[] for _ in ROWS]
    load = os.getloadavg()[0]
    for _ in range(args.repeat):
        for i, (_, cmd, _, cold) in enumerate(ROWS):
            wall, used = run_once(cmd, cold)
            times[i].append(wall)
            cpu[i].append(used)
    base = statistics.median(times[0])
    head = f"{'command':46} {'median s':>9} {'min s':>7} {'cpu s':>7} {'/ python':>9} {'target':>8} {'met':>4}"
    print(head)
    print("-" * len(head))
    for (label, _, target, _), ts, cs in zip(ROWS, times, cpu, strict=True):
        med = statistics.median(ts)
        met = ""
        if target.endswith("x"):
            met = "yes" if med <= float(target[:-1]) * base else "NO"
        elif target:
            met = "yes" if med < float(target) else "NO"
        shown = f"< {target} s" if target and not target.endswith("x") else (f"<= {target}" if target else "")
        print(f"{label:46} {med:9.3f} {min(ts):7.3f} {statistics.median(cs):7.3f} {med / base:8.1f}x {shown:>8} "
              f"{met:>4}")
    print(f"\n{args.repeat} rounds, wall-clock medians (targets judged on them) and minima, CPU medians; ratios over "
          f"`python -c pass`'s median; python {sys.version.split()[0]}; load average {load:.1f} at the start "
          f"on {os.cpu_count()} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
