"""Parse (and check) PDDL/HDDL files with xcook, the PyPI `pddl` package (0.5.1) and unified-planning
(1.3.0), in the same run on the same files; print medians and ratios.

    .venv/bin/python benchmarks/bench_parse.py [--repeat N] [--up-repeat M] [--no-up-pddl] [--hddl-limit K]
                                               [--proc-repeat P]

xcook's time includes the checks (names, arity, types, requirements); `pddl` parses the domain and the
problem (it cannot read HDDL); unified-planning's PDDLReader reads both PDDL and HDDL.

Two xcook columns: "cold" parses and checks the domain and the problem on every run (the domain cache
switched off, as the baselines do); "cached" reuses the parsed and checked domain (xcook keeps error-free
domains per (path, text) within a process), so only the problem is parsed and checked. The ratios
against the baselines are computed on the cold times; the cached ratio is shown for HDDL only.

A second table times the two large PDDL problems end to end, as a user meets them: a fresh process each
(``python -m xcook check -q DOMAIN PROBLEM`` beside ``python -c "parse_domain(...); parse_problem(...)"``
with `pddl`), Python's start-up and the imports included, runs alternating, median of ``--proc-repeat``
(bytecode caching on in the children, as after any ``pip install``).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "tests" / "corpus"
CLASSICAL = DATA / "pddl" / "classical"
HDDL = DATA / "hddl" / "ipc2020"


def median_time(fn: Callable[[], object], repeat: int) -> float | None:
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        try:
            fn()
        except Exception as err:  # noqa: BLE001 - a baseline that cannot read a file is reported, not fatal
            print(f"  ({getattr(fn, '__name__', 'parser')} failed: {type(err).__name__}: {str(err)[:80]})",
                  file=sys.stderr)
            return None
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def xcook_parse(domain: Path, problem: Path, cached: bool = False) -> Callable[[], object]:
    from xcook.compiler.pddl import load, pipeline

    def run() -> object:
        pipeline.use_domain_cache = cached
        if not cached:
            pipeline.clear_domain_cache()
        return load(str(domain), str(problem))

    if cached:
        run()  # fill the cache, as the first problem of a domain does
    return run


def pddl_parse(domain: Path, problem: Path) -> Callable[[], object]:
    from pddl import parse_domain, parse_problem

    def run() -> object:
        return parse_domain(str(domain)), parse_problem(str(problem))

    return run


def up_parse(domain: Path, problem: Path) -> Callable[[], object]:
    from unified_planning.io import PDDLReader

    def run() -> object:
        return PDDLReader().parse_problem(str(domain), str(problem))

    return run


def process_time(cmd: list[str]) -> float:
    """Wall-clock seconds of one fresh process, from spawn to exit."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    t = time.perf_counter()
    proc = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seconds = time.perf_counter() - t
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {proc.stderr.decode()[-500:]}")
    return seconds


def whole_process(files: list[tuple[Path, Path]], repeat: int) -> None:
    head = f"{'whole process':44} {'KB':>6} {'xcook s':>8} {'pddl s':>8} {'pddl/xc':>8}"
    print(f"\n{head}\n{'-' * len(head)}")
    for domain, problem in files:
        ours_cmd = [sys.executable, "-m", "xcook", "check", "-q", str(domain), str(problem)]
        theirs_cmd = [sys.executable, "-c", "import sys; from pddl import parse_domain, parse_problem; "
                      "parse_domain(sys.argv[1]); parse_problem(sys.argv[2])", str(domain), str(problem)]
        process_time(ours_cmd), process_time(theirs_cmd)  # warm the file and bytecode caches
        ours, theirs = [], []
        for _ in range(repeat):
            ours.append(process_time(ours_cmd))
            theirs.append(process_time(theirs_cmd))
        o, t = statistics.median(ours), statistics.median(theirs)
        name = str(problem.relative_to(DATA))[-44:]
        print(f"{name:44} {problem.stat().st_size / 1024:6.0f} {o:8.3f} {t:8.3f} {ratio(t, o):>8}", flush=True)


def fmt(t: float | None) -> str:
    return "-" if t is None else f"{t:.3f}"


def ratio(base: float | None, ours: float | None) -> str:
    return "-" if base is None or not ours else f"{base / ours:.1f}x"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--repeat", type=int, default=5, help="runs per file for xcook and pddl (median)")
    ap.add_argument("--up-repeat", type=int, default=1, help="runs per file for unified-planning (median)")
    ap.add_argument("--no-up-pddl", action="store_true", help="skip unified-planning on the two large PDDL files")
    ap.add_argument("--hddl-limit", type=int, default=0, help="only the first K HDDL problems (0 = all)")
    ap.add_argument("--proc-repeat", type=int, default=5, help="whole-process runs per tool and file (median)")
    args = ap.parse_args()
    if not DATA.exists():
        print(f"no corpus at {DATA}", file=sys.stderr)
        return 1
    import logging

    logging.disable(logging.WARNING)
    import unified_planning.shortcuts as up

    up.get_environment().credits_stream = None

    pddl_files = [(CLASSICAL / "visitall-sat14-strips" / "domain.pddl", CLASSICAL / "visitall-sat14-strips" /
                   "pfile65.pddl"), (CLASSICAL / "nomystery-sat11-strips" / "domain.pddl",
                                     CLASSICAL / "nomystery-sat11-strips" / "p09.pddl")]
    hddl_files = [(p.parent / "domain.hddl", p) for p in sorted(HDDL.glob("*/*/*.hddl")) if p.name != "domain.hddl"
                  and (p.parent / "domain.hddl").exists()]
    hddl_files += [(d, d.with_name(d.name.replace("-domain", ""))) for d in sorted(HDDL.glob("tests/*/*-domain.hddl"))
                   if d.with_name(d.name.replace("-domain", "")).exists()]
    if args.hddl_limit:
        hddl_files = hddl_files[:args.hddl_limit]
    xcook_parse(*pddl_files[0])()  # import and warm up once, as every run after the first does

    head = (f"{'file':44} {'KB':>6} {'xc cold':>8} {'xc cach':>8} {'pddl s':>8} {'pddl/xc':>8} {'UP s':>8} "
            f"{'UP/cold':>8} {'UP/cach':>8}")
    print(head)
    print("-" * len(head))
    hddl_ratios: list[float] = []
    cached_ratios: list[float] = []
    cold_times: list[float] = []
    for i, (domain, problem) in enumerate(pddl_files + hddl_files):
        is_pddl = i < len(pddl_files)
        ours = median_time(xcook_parse(domain, problem), args.repeat)
        warm = None if is_pddl else median_time(xcook_parse(domain, problem, cached=True), args.repeat)
        theirs = median_time(pddl_parse(domain, problem), args.repeat) if is_pddl else None
        skip_up = is_pddl and args.no_up_pddl
        up_t = None if skip_up else median_time(up_parse(domain, problem), args.up_repeat)
        if not is_pddl and up_t and ours and warm:
            hddl_ratios.append(up_t / ours)
            cached_ratios.append(up_t / warm)
            cold_times.append(ours)
        name = str(problem.relative_to(DATA))[-44:]
        print(f"{name:44} {problem.stat().st_size / 1024:6.0f} {fmt(ours):>8} {fmt(warm):>8} {fmt(theirs):>8} "
              f"{ratio(theirs, ours):>8} {fmt(up_t):>8} {ratio(up_t, ours):>8} {ratio(up_t, warm):>8}", flush=True)
    if hddl_ratios:
        n = len(hddl_ratios)
        print(f"\nHDDL, unified-planning / xcook cold over {n} problems: min {min(hddl_ratios):.1f}x, "
              f"median {statistics.median(hddl_ratios):.1f}x, max {max(hddl_ratios):.1f}x; "
              f"{sum(r >= 20 for r in hddl_ratios)} of {n} at >= 20x")
        print(f"HDDL, unified-planning / xcook cached over {n} problems: min {min(cached_ratios):.1f}x, "
              f"median {statistics.median(cached_ratios):.1f}x, max {max(cached_ratios):.1f}x")
        print(f"HDDL, xcook cold: {min(cold_times) * 1000:.1f}-{max(cold_times) * 1000:.1f} ms")
    whole_process(pddl_files, args.proc_repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
