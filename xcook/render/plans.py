"""Views that need a plan: the robot's parse graph pg^r and the schedule's Gantt chart."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.fileio import write_atomic
from xcook.render.aog import aog_dot
from xcook.render.dot import run_dot, write_picture

if TYPE_CHECKING:
    from xcook.solvers import Schedule


def load_or_plan(aog: ir.AoG, solver: str, schedule_path: str | None) -> Schedule:
    from pydantic import ValidationError

    from xcook.solvers import SOLVERS, Schedule, plan

    if schedule_path is not None:
        try:
            return Schedule.model_validate_json(Path(schedule_path).read_text(encoding="utf-8"))
        except OSError as err:
            raise XcookError(f"{schedule_path}: cannot read: {err.strerror}", Kind.IO) from None
        except ValidationError as err:
            raise XcookError(f"{schedule_path}: not a schedule: {err.errors()[0]['msg']}", Kind.BAD_VALUE) from None
    if solver not in SOLVERS:
        raise XcookError(f"unknown solver '{solver}' (choose from {', '.join(SOLVERS)})", Kind.BAD_VALUE)
    return plan(aog, solver=solver)


def render_plan_view(aog: ir.AoG, view: str, out: str, *, solver: str = "dp", schedule_path: str | None = None) -> None:
    schedule = load_or_plan(aog, solver, schedule_path)
    if view == "parse-graph":
        title = f"{aog.name}: the robot's parse graph pg^r (makespan {schedule.makespan:g} s)"
        write_picture(aog_dot(aog, parse_graph=set(schedule.parse_graph), title=title), out)
        return
    from xcook.render.gantt import gantt_svg

    svg = gantt_svg(schedule, aog)
    suffix = Path(out).suffix.lower()
    if suffix == ".svg":
        write_atomic(out, svg)
    elif suffix in (".png", ".pdf"):
        write_atomic(out, _convert_svg(svg, suffix[1:]))
    else:
        raise XcookError(f"{out}: the schedule view writes .svg, .png or .pdf", Kind.IO)


def _convert_svg(svg: str, fmt: str) -> bytes:
    """Embed the SVG in a one-node DOT graph so Graphviz (already a dependency) rasterises it."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "gantt.svg"
        path.write_text(svg, encoding="utf-8")
        dot = f'digraph g {{ graph [margin=0]; n [shape=none, label="", image="{path}"]; }}'
        return run_dot(dot, fmt)
