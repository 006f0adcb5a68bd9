"""Record what the compiler's commands print on every shipped input, to compare before and after a change.

    .venv/bin/python benchmarks/compiler_snapshot.py OUT [--full]
    diff -r OUT_BEFORE OUT_AFTER

``xcook schema``; for every spec under specs/ and tests/ (``.xcook``, ``.yaml``, ``.yml``): ``xcook check``,
``xcook compile --with-spans`` (the emitted IR JSON), ``xcook plan --solver dp --json`` and ``xcook fmt``. For
every PDDL/HDDL domain under tests/ with each problem beside it: ``xcook check DOMAIN PROBLEM``; for HDDL
problems also ``xcook compile --with-spans`` (problems up to SMALL bytes, all with ``--full``) and ``xcook
plan`` (up to PLAN bytes). Each run writes its exit code, stdout and stderr to one file; the commands run in
this process (``xcook.cli.main``), so a run over everything takes about a minute, not the quarter of an hour
that one process per command would. Times in the output (``"seconds"``, ``in 2.3 s``) are replaced by ``<t>``,
and the search nodes of a search that ran out of time by ``<n>``: they differ between any two runs (and so
does whether ``compile`` reports a grounding slower than 2 s: that line is left out).
"""

from __future__ import annotations

import argparse
import contextlib
import io
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMALL = 8000
PLAN = 3000
_DEFINE = re.compile(r"\(\s*define\s*\(\s*(domain|problem)\b", re.I)
_COMMENT = re.compile(r";[^\n]*")
_SLOW = re.compile(r"^.*: grounded \d+ task and \d+ method instances .* in <t> s\n", re.M)  # only past 2 s
_TIMES = [(re.compile(r'"seconds": [0-9.e-]+'), '"seconds": <t>'), (re.compile(r"\b\d+\.\d+ s\b"), "<t> s"),
          (re.compile(r"in \d+(\.\d+)?s\b"), "in <t>s"), (re.compile(r"\(\d+ search nodes\)"), "(<n> search nodes)")]


def run(argv: list[str]) -> str:
    from xcook.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code: int | str = main(argv)
        except SystemExit as exit_:
            code = str(exit_.code)
        except Exception as exc:  # noqa: BLE001 - a traceback is a result to record, not to stop at
            code = f"traceback {type(exc).__name__}: {exc}"
    text = f"$ xcook {' '.join(argv)}\nexit {code}\n--- stdout\n{out.getvalue()}--- stderr\n{err.getvalue()}"
    for pattern, repl in _TIMES:
        text = pattern.sub(repl, text)
    return _SLOW.sub("", text)


def kind(path: Path) -> str:
    head = _COMMENT.sub("", path.read_text(encoding="utf-8", errors="replace")[:20000])
    m = _DEFINE.search(head)
    return m.group(1).lower() if m else ""


def specs() -> list[Path]:
    found = [p for folder in ("specs", "tests") for ext in ("xcook", "yaml", "yml")
             for p in (ROOT / folder).rglob(f"*.{ext}")]
    return sorted(p for p in found if "__pycache__" not in p.parts)


def pddl_pairs() -> list[tuple[Path, Path | None]]:
    """Each domain with the problems in its folder (a feature test's ``NAME-domain.hddl`` with ``NAME.hddl``)."""
    files = sorted(p for ext in ("pddl", "hddl") for p in (ROOT / "tests").rglob(f"*.{ext}"))
    kinds = {p: kind(p) for p in files}
    pairs: list[tuple[Path, Path | None]] = []
    for domain in (p for p in files if kinds[p] == "domain"):
        siblings = [p for p in files if p.parent == domain.parent and kinds[p] == "problem"]
        if domain.name.endswith("-domain.hddl") or domain.name.endswith("-domain.pddl"):
            stem = domain.name.replace("-domain", "")
            mine = [p for p in siblings if p.name == stem]
            if not mine:
                prefix = domain.name.split("-domain")[0]
                mine = [p for p in siblings if p.name.startswith(prefix)]
            siblings = mine
        pairs += [(domain, p) for p in siblings] or [(domain, None)]
    return pairs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--full", action="store_true", help="compile every HDDL problem (slow), not only small ones")
    args = ap.parse_args()
    jobs: list[list[str]] = [["schema"]]
    for spec in specs():
        s = str(spec.relative_to(ROOT))
        jobs += [["check", s], ["compile", "--with-spans", s], ["plan", "--solver", "dp", "--json", s], ["fmt", s]]
    for domain, problem in pddl_pairs():
        d = str(domain.relative_to(ROOT))
        if problem is None:
            jobs.append(["check", d])
            continue
        p = str(problem.relative_to(ROOT))
        jobs.append(["check", d, p])
        size = problem.stat().st_size
        if problem.suffix == ".hddl" and (args.full or size <= SMALL):
            jobs.append(["compile", "--with-spans", d, p])
        if problem.suffix == ".hddl" and size <= PLAN:
            jobs.append(["plan", "--time-limit", "20", d, p])
    args.out.mkdir(parents=True, exist_ok=True)
    for i, argv in enumerate(jobs):
        name = f"{i:04d}-{argv[0]}-" + re.sub(r"[^A-Za-z0-9_.-]+", "_", argv[-1])
        (args.out / f"{name}.txt").write_text(run(argv), encoding="utf-8")
    print(f"{len(jobs)} runs recorded in {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
