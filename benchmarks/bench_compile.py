"""Time to compile each shipped spec, by pass: median of repeated warm runs (the parser is built once).

Target (issue 2): apple_juice compiles in under 50 ms warm. Run: .venv/bin/python benchmarks/bench_compile.py
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from xcook.compiler.ground import ground
from xcook.compiler.lower import lower
from xcook.compiler.pipeline import load_spec
from xcook.compiler.resolve import resolve
from xcook.compiler.validate import validate
from xcook.diagnostics import Diagnostics

ROOT = Path(__file__).resolve().parent.parent
REPEATS = 30
TARGET_MS = {"apple_juice.xcook": 50.0}


def one(path: Path) -> dict[str, float]:
    t = [time.perf_counter()]
    spec = load_spec(path)
    t.append(time.perf_counter())
    diags = Diagnostics()
    sym = resolve(spec, diags)
    validate(spec, sym, diags)
    t.append(time.perf_counter())
    g = ground(spec, sym, diags)
    lower(spec, sym, g, diags)
    t.append(time.perf_counter())
    diags.check()
    return {"parse": t[1] - t[0], "validate": t[2] - t[1], "ground+lower": t[3] - t[2], "total": t[3] - t[0]}


def main() -> int:
    specs = sorted(p for p in (ROOT / "specs").iterdir() if p.suffix in (".xcook", ".yaml"))
    t0 = time.perf_counter()
    one(specs[0])  # builds the grammar once: the cold cost
    cold = time.perf_counter() - t0
    print(f"cold first compile (grammar build included): {cold * 1000:.1f} ms\n")
    header = (f"{'spec':<20} {'parse ms':>9} {'validate ms':>12} {'ground+lower ms':>16} {'total ms':>9} "
              f"{'target ms':>10}  ok")
    print(header)
    print("-" * len(header))
    failed = False
    for path in specs:
        runs = [one(path) for _ in range(REPEATS)]
        med = {k: statistics.median(r[k] for r in runs) * 1000 for k in runs[0]}
        target = TARGET_MS.get(path.name)
        ok = "" if target is None else ("yes" if med["total"] < target else "NO")
        failed |= ok == "NO"
        print(f"{path.name:<20} {med['parse']:>9.2f} {med['validate']:>12.2f} {med['ground+lower']:>16.2f} "
              f"{med['total']:>9.2f} {'' if target is None else f'{target:.0f}':>10}  {ok}")
    print(f"\nmedian of {REPEATS} warm runs per spec, on this machine")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
