"""Bad and oversized inputs: wall time and peak memory of each xcook process, beside the start-up baseline.

    .venv/bin/python benchmarks/bench_inputs.py

Each case runs ``python -m xcook ...`` in a subprocess (peak resident memory from ``wait4``); the baseline
rows are ``xcook --version`` (start-up: imports only) and ``xcook check specs/salad.xcook`` (a real spec),
measured in the same run. A case "fails fast" when its time and memory are close to the baseline's.
The inputs are generated into a temporary folder; see docs/reliability.md for the limits.
"""

from __future__ import annotations

import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SALAD, SALAD_YAML = ROOT / "specs" / "salad.xcook", ROOT / "specs" / "salad.yaml"
PDDL = ROOT / "tests" / "data" / "pddl"
ROUTE_D, ROUTE_P = PDDL / "route-domain.hddl", PDDL / "route-problem.hddl"


_LAUNCHER = ("import os, subprocess, sys, time; t = time.perf_counter(); "
             "p = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL); "
             "_, status, usage = os.wait4(p.pid, 0); "
             "print(time.perf_counter() - t, usage.ru_maxrss, os.waitstatus_to_exitcode(status))")


def measure(argv: list[str]) -> tuple[float, float, int]:
    """(seconds, peak MB, exit code) of ``python -m xcook argv``, launched from a small process (a child's
    peak memory counts what it inherited from its parent before exec)."""
    out = subprocess.run([sys.executable, "-c", _LAUNCHER, sys.executable, "-m", "xcook", *argv],
                         capture_output=True, text=True, cwd=ROOT, check=True).stdout.split()
    return float(out[0]), int(out[1]) / 1024, int(out[2])


def inputs(tmp: Path) -> list[tuple[str, list[str]]]:
    rng = random.Random(1)
    big_spec, big_hddl, rand_hddl = tmp / "50mb.xcook", tmp / "50mb.hddl", tmp / "rand30mb.hddl"
    block = b"(define (domain d) (:predicates (p ?x)))\n" * 1000
    with big_spec.open("wb") as s, big_hddl.open("wb") as h:
        for _ in range(50 * (1 << 20) // len(block)):
            s.write(block)
            h.write(block)
    alphabet = "abc() ;:-?\n\"xyz0123"
    rand_hddl.write_text("".join(rng.choices(alphabet, k=30_000_000)))
    objects = tmp / "objects.xcook"
    names = " ".join(f"l{i}" for i in range(125_000))
    objects.write_text(SALAD.read_text().replace("(:objects lettuce1 lettuce2 lettuce3 - lettuce",
                                                 f"(:objects lettuce1 lettuce2 lettuce3 {names} - lettuce"))
    bomb = SALAD_YAML.read_text()
    bomb = bomb.replace("        - {id: t1, task: (prepare lettuce1)}\n",
                        "        - &s {id: t1, task: (prepare lettuce1)}\n" + "        - *s\n" * 999, 1)
    bomb = bomb.replace("    - name: make-salad-with-plate\n", "    - &m\n      name: make-salad-with-plate\n", 1)
    bomb = bomb.replace("    # the Or node of the paper", "    - *m\n" * 1000 + "    # the Or node", 1)
    (tmp / "bomb.yaml").write_text(bomb)
    deep_hddl = tmp / "deep.hddl"
    deep = "(and " * 20_000 + "(at ?from)" + ")" * 20_000
    deep_hddl.write_text(ROUTE_D.read_text().replace(":precondition (and", f":precondition (and {deep}", 1))
    plan = subprocess.run([sys.executable, "-m", "xcook", "plan", str(SALAD), "--json"], capture_output=True,
                          text=True, cwd=ROOT, check=True).stdout
    schedule = json.loads(plan)["dp"]["schedule"]
    (tmp / "huge.json").write_text(json.dumps({**schedule, "makespan": 1e300}))
    (tmp / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    return [
        ("baseline: xcook --version", ["--version"]),
        ("baseline: check salad.xcook", ["check", str(SALAD)]),
        ("50 MB spec", ["check", str(big_spec)]),
        ("50 MB HDDL", ["check", str(big_hddl)]),
        ("30 MB random HDDL (under the limit)", ["check", str(rand_hddl)]),
        ("0.9 MB spec, 125k objects (under the limit)", ["check", str(objects)]),
        ("26 kB YAML alias bomb (1M sub-tasks)", ["check", str(tmp / "bomb.yaml")]),
        ("HDDL nested 20,000 deep", ["check", str(deep_hddl), str(ROUTE_P)]),
        ("render schedule, makespan 1e300", ["render", str(SALAD), "--view", "schedule", "--schedule",
                                             str(tmp / "huge.json"), "-o", str(tmp / "g.svg")]),
        ("validate schedule nested 100k deep", ["validate", str(SALAD), str(tmp / "deep.json")]),
    ]


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        cases = inputs(Path(folder))
        rows = [(name, *measure(argv)) for name, argv in cases]
    base_s, base_mb = rows[0][1], rows[0][2]
    print(f"{'case':<46} {'exit':>4} {'seconds':>8} {'x start-up':>10} {'peak MB':>8} {'x start-up':>10}")
    for name, seconds, mb, code in rows:
        print(f"{name:<46} {code:>4} {seconds:>8.2f} {seconds / base_s:>10.2f} {mb:>8.0f} {mb / base_mb:>10.2f}")


if __name__ == "__main__":
    main()
