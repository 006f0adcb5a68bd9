"""Views that need a plan: the robot's parse graph pg^r and the schedule's Gantt chart."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.render.aog import aog_dot
from xcook.render.dot import write_picture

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
    from xcook.render.gantt import gantt_dot

    write_picture(gantt_dot(schedule, aog), out)
