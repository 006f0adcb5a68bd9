"""Compile IPC 2020 HDDL problems to AoGs with xcook's grounder and with its previous grounder (static
pruning only: ``ground.REACHABILITY = False``), in the same run; print times, AoG sizes and ratios.

    .venv/bin/python benchmarks/bench_hddl.py [--all] [--baseline-timeout S]

Each compile runs in its own process (so peak memory is per problem); the time is that of
``compile_hddl`` (parse, check, ground, lower). The baseline stops at its limit of 1,000,000 method
instances or after ``--baseline-timeout`` seconds (default 120). Without ``--all``, a selection from small
to the largest problem of each domain.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "tests" / "corpus"
HDDL = DATA / "hddl" / "ipc2020"
SELECTION = [("total-order/Transport", f"pfile{n:02d}") for n in (10, 20, 30, 35, 38, 40)] + \
    [("total-order/Depots", f"p{n:02d}") for n in (5, 10, 15, 20, 22, 23, 24, 26, 28, 30)]


def one(mode: str, domain: str, problem: str) -> None:
    """Child process: compile once and print a JSON line."""
    from xcook.compiler.pddl import compile_hddl
    from xcook.compiler.pddl import ground as G
    from xcook.diagnostics import XcookError

    G.REACHABILITY = mode == "xcook"
    t = time.perf_counter()
    try:
        nodes: int | str = len(compile_hddl(domain, problem).aog.nodes)
    except XcookError as err:
        nodes = "over limit" if "exceeds" in str(err) else "error"
    print(json.dumps({"nodes": nodes, "s": time.perf_counter() - t,
                      "mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss // 1024}))


def run(mode: str, domain: Path, problem: Path, timeout: float) -> dict[str, object]:
    try:
        out = subprocess.run([sys.executable, __file__, "--one", mode, str(domain), str(problem)],
                             capture_output=True, text=True, timeout=timeout, check=True).stdout
    except subprocess.TimeoutExpired:
        return {"nodes": f"> {timeout:.0f} s", "s": None, "mb": None}
    return dict(json.loads(out.splitlines()[-1]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--all", action="store_true", help="every IPC problem, not the selection")
    ap.add_argument("--baseline-timeout", type=float, default=120.0)
    ap.add_argument("--one", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        one(*args.one)
        return 0
    if not HDDL.exists():
        print(f"corpus folder {HDDL} is absent; nothing to measure", file=sys.stderr)
        return 0
    if args.all:
        pairs = [(d.parent, p.stem) for d in sorted(HDDL.glob("*/*/domain.hddl"))
                 for p in sorted(d.parent.glob("*.hddl")) if p.name != "domain.hddl"]
    else:
        pairs = [(HDDL / d, p) for d, p in SELECTION]
    print(f"{'problem':<28} {'baseline nodes':>16} {'s':>7} {'MB':>6} | {'xcook nodes':>11} {'s':>7} {'MB':>6} | "
          f"{'speedup':>7} {'nodes':>6}")
    for folder, name in pairs:
        domain, problem = folder / "domain.hddl", folder / f"{name}.hddl"
        base = run("baseline", domain, problem, args.baseline_timeout)
        new = run("xcook", domain, problem, 3600)
        speed = f"{base['s'] / new['s']:.1f}x" if isinstance(base["nodes"], int) and new["s"] else "-"
        shrink = f"{base['nodes'] / new['nodes']:.1f}x" if isinstance(base["nodes"], int) and \
            isinstance(new["nodes"], int) else "-"

        def cell(v: object, fmt: str) -> str:
            return format(v, fmt) if isinstance(v, int | float) else "-"

        label = f"{folder.parent.name[:2].upper()} {folder.name} {name}"
        print(f"{label:<28} {str(base['nodes']):>16} {cell(base['s'], '.2f'):>7} {cell(base['mb'], 'd'):>6} | "
              f"{str(new['nodes']):>11} {cell(new['s'], '.2f'):>7} {cell(new['mb'], 'd'):>6} | {speed:>7} {shrink:>6}",
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
