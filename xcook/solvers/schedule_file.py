"""Reading a schedule file: the boundary for ``xcook validate SPEC SCHEDULE`` and ``render --schedule``.

A file holds a bare :class:`Schedule` or the output of ``xcook plan --json`` (one schedule per solver).
Everything is checked before a solver-side function sees it: the JSON (strict: no NaN/Infinity, bounded
nesting), the format version, every field's type, every time finite and in [0, MAX_TIME], the tick rate,
and, given the AoG, that the schedule is one of this spec (its problem name, sub-tasks, choices and
parse graph name nodes of the AoG). Each problem is a diagnostic naming the file and the field.
"""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from xcook.compiler import ir
from xcook.diagnostics import Diagnostics, Kind, Span, XcookError
from xcook.inputs import check_number, load_json, locate_key, read_input
from xcook.solvers.schedule import Schedule

FORMAT = "xcook-schedule/1"
MAX_TIME = 1e9  # seconds: any start, end, makespan or bound
MAX_TICKS_PER_SECOND = 10_000


def _candidates(doc: Any) -> list[tuple[str, Any]]:
    """(name, raw schedule) pairs: a bare schedule, or each solver's ``schedule`` in ``plan --json`` output."""
    if isinstance(doc, dict) and "agents" in doc and "makespan" in doc:
        return [("schedule", doc)]
    if isinstance(doc, dict):
        return [(name, value["schedule"]) for name, value in doc.items()
                if isinstance(value, dict) and "schedule" in value]
    return []


def _numbers(raw: dict[str, Any], where: str, diags: Diagnostics, span: Any) -> None:
    def check(value: object, what: str, low: float, high: float, integer: bool = False) -> None:
        problem = check_number(value, what, low=low, high=high, integer=integer)
        if problem is not None:
            diags.error(Kind.BAD_VALUE, problem, span(what.rsplit(".", 1)[-1]))

    for key in ("makespan", "bound", "seconds"):
        if key in raw:
            check(raw[key], f"{where}.{key}", 0, MAX_TIME)
    if "ticks_per_second" in raw:
        check(raw["ticks_per_second"], f"{where}.ticks_per_second", 1, MAX_TICKS_PER_SECOND, integer=True)
    agents = raw.get("agents")
    if isinstance(agents, dict):
        for agent, slots in agents.items():
            if not isinstance(slots, list):
                continue
            for k, slot in enumerate(slots):
                if isinstance(slot, dict):
                    for key in ("start", "end"):
                        if key in slot:
                            check(slot[key], f"{where}.agents.{agent}.{k}.{key}", 0, MAX_TIME)


def _against(schedule: Schedule, aog: ir.AoG, where: str, diags: Diagnostics, span: Span) -> None:
    if schedule.problem and schedule.problem != aog.name:
        diags.error(Kind.DOMAIN_MISMATCH, f"{where} is a schedule of '{schedule.problem}', not of this spec's "
                    f"problem '{aog.name}'", span)
        return
    for agent, slots in schedule.agents.items():
        for s in slots:
            if s.subtask not in aog.index:
                diags.error(Kind.DOMAIN_MISMATCH, f"{where}: sub-task '{s.subtask}' of {agent} is not a node of "
                            "this spec's AoG", span)
                return
    bad = [n for n in [*schedule.parse_graph, *schedule.choices, *schedule.choices.values()] if n not in aog.index]
    if bad:
        diags.error(Kind.DOMAIN_MISMATCH, f"{where}: the parse graph or choices name {', '.join(bad[:5])}"
                    f"{' ...' if len(bad) > 5 else ''}, not nodes of this spec's AoG", span)


def read_schedules(path: str, aog: ir.AoG | None = None) -> list[tuple[str, Schedule]]:
    """Every schedule in the file at ``path``, checked (against ``aog`` when given); else XcookError."""
    text = read_input(path, "schedule")
    doc = load_json(text, path, Kind.PLAN)
    found = _candidates(doc)
    if not found:
        raise XcookError(f"{path}: no schedule in this JSON document (expected a schedule or the output of "
                         "xcook plan --json)", Kind.PLAN)
    diags = Diagnostics()
    out: list[tuple[str, Schedule]] = []
    for name, raw in found:
        def span(key: str) -> Span:
            return Span(path, *locate_key(text, key))

        if not isinstance(raw, dict):
            diags.error(Kind.PLAN, f"{name}: a schedule is a JSON object", span(name))
            continue
        fmt = raw.get("format", FORMAT)
        if fmt != FORMAT:
            diags.error(Kind.PLAN, f"{name}.format: {str(fmt)[:60]!r} is not a format xcook reads (expected "
                        f"'{FORMAT}')", span("format"))
            continue
        before = len(diags.errors)
        _numbers(raw, name, diags, span)
        if len(diags.errors) > before:
            continue
        try:
            schedule = Schedule.model_validate(raw)
        except ValidationError as err:
            for e in err.errors()[:20]:
                field = ".".join(str(p) for p in e["loc"])
                last = next((str(p) for p in reversed(e["loc"]) if isinstance(p, str)), name)
                diags.error(Kind.PLAN, f"not a schedule: {name}.{field}: {e['msg']}", span(last))
            continue
        if aog is not None:
            _against(schedule, aog, name, diags, span(name) if name != "schedule" else Span(path, 1, 1))
        out.append((name, schedule))
    diags.check()
    return out
