"""``make demo``: the main job on the bundled specs, written into build/demo/ with a short summary.

Usage: python -m xcook.demo SPECS_DIR OUT_DIR
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

from xcook.compiler import compile_file
from xcook.compiler.emit import aog_json
from xcook.compiler.ir import AoG
from xcook.diagnostics import XcookError
from xcook.fileio import write_atomic
from xcook.render.aog import aog_dot
from xcook.render.dot import write_picture
from xcook.render.layout import layout_dot

Step = Callable[[Path, AoG, Path], list[str]]


def compile_and_render(spec: Path, aog: AoG, out: Path) -> list[str]:
    write_atomic(out / f"{spec.stem}.aog.json", aog_json(aog))
    write_picture(aog_dot(aog, title=aog.name), str(out / f"{spec.stem}.aog.svg"))
    write_picture(layout_dot(aog), str(out / f"{spec.stem}.layout.svg"))
    subtasks = sum(1 for n in aog.nodes if n.kind == "and" and n.subtask)  # type: ignore[union-attr]
    return [f"AoG: {len(aog.nodes)} nodes, {subtasks} sub-tasks, {len(aog.terminals())} actions "
            f"-> {spec.stem}.aog.json, {spec.stem}.aog.svg, {spec.stem}.layout.svg"]


STEPS: list[Step] = [compile_and_render]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    specs_dir, out = Path(args[0] if args else "specs"), Path(args[1] if len(args) > 1 else "build/demo")
    specs = sorted(p for p in specs_dir.iterdir() if p.suffix == ".xcook")
    out.mkdir(parents=True, exist_ok=True)
    print(f"xcook demo: {len(specs)} specs from {specs_dir}/ into {out}/")
    failed = False
    for spec in specs:
        t0 = time.perf_counter()
        try:
            aog = compile_file(spec).aog
            lines = [line for step in STEPS for line in step(spec, aog, out)]
        except XcookError as err:
            print(err.render(), file=sys.stderr)
            failed = True
            continue
        print(f"  {spec.name} ({time.perf_counter() - t0:.1f} s)")
        for line in lines:
            print(f"    {line}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
