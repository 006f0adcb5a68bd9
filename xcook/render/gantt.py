"""The schedule as a Gantt chart (the paper's Fig. 6): one row per agent, a colour per sub-task.

Pure SVG text; colours come from the sub-task's method (all "prepare-lettuce" sub-tasks share a
hue, each instance a shade) so that the same kind of work reads alike across agents.
"""

from __future__ import annotations

import colorsys
import hashlib
import math
from html import escape

from xcook.compiler import ir
from xcook.solvers.schedule import Schedule

ROW_H, ROW_GAP, LEFT, TOP, RIGHT, PX_PER_S_MAX, WIDTH = 34, 14, 90, 40, 30, 40.0, 1000


def _colour(family: str, shade: int) -> str:
    h = int(hashlib.sha1(family.encode()).hexdigest()[:6], 16) / 0xFFFFFF
    lightness = 0.55 + 0.12 * ((shade % 3) - 1)
    r, g, b = colorsys.hls_to_rgb(h, lightness, 0.55)
    return f"#{int(r * 255):02x}{int(g * 255):02x}{int(b * 255):02x}"


def _family(subtask: str, label: str, aog: ir.AoG | None) -> str:
    if aog is not None and subtask in aog.index:
        node = aog.node(subtask)
        if isinstance(node, ir.AndNode) and node.method:
            return node.method
        if isinstance(node, ir.Terminal):
            return node.action
    return label.split(" ")[0] if label else subtask


def _tick_step(span: float) -> float:
    """The smallest 1, 2 or 5 times a power of ten (at least 0.1 s) giving at most 12 axis ticks."""
    decade = 10.0 ** max(-1, math.floor(math.log10(max(span, 1e-9) / 12)))
    for factor in (1, 2, 5, 10):
        if span / (decade * factor) <= 12:
            return decade * factor
    return decade * 10  # pragma: no cover - factor 10 always fits


def gantt_svg(schedule: Schedule, aog: ir.AoG | None = None) -> str:
    """An SVG Gantt chart of ``schedule``; ``aog`` (optional) gives the sub-task families."""
    agents = list(schedule.agents)
    starts = [s.start for slots in schedule.agents.values() for s in slots]
    t_min = min([0.0, *starts])
    span = max(schedule.makespan - t_min, 1e-9)
    scale = min(PX_PER_S_MAX, (WIDTH - LEFT - RIGHT) / span)
    width = LEFT + span * scale + RIGHT
    height = TOP + len(agents) * (ROW_H + ROW_GAP) + 40

    def x(t: float) -> float:
        return LEFT + (t - t_min) * scale

    shades: dict[str, int] = {}
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width:.0f}" height="{height:.0f}" '
           f'viewBox="0 0 {width:.0f} {height:.0f}" font-family="sans-serif" font-size="11">',
           '<rect width="100%" height="100%" fill="white"/>',
           f'<text x="{LEFT}" y="18" font-size="13" font-weight="bold">{escape(schedule.problem or "schedule")}'
           f' - {escape(schedule.solver)}, makespan {schedule.makespan:g} s'
           f'{" (optimal)" if schedule.optimal else f" (bound {schedule.bound:g} s)"}</text>']
    axis_y = TOP + len(agents) * (ROW_H + ROW_GAP)
    step = _tick_step(span)
    t = (t_min // step) * step
    while t <= schedule.makespan + 1e-9:
        if t >= t_min - 1e-9:
            out.append(f'<line x1="{x(t):.1f}" y1="{TOP - 4}" x2="{x(t):.1f}" y2="{axis_y}" stroke="#ddd"/>')
            out.append(f'<text x="{x(t):.1f}" y="{axis_y + 14}" text-anchor="middle">{t:g}</text>')
        t += step
    out.append(f'<line x1="{LEFT}" y1="{axis_y}" x2="{x(schedule.makespan):.1f}" y2="{axis_y}" stroke="black"/>')
    out.append(f'<text x="{LEFT + span * scale / 2:.1f}" y="{axis_y + 30}" text-anchor="middle">time (s)</text>')
    for i, agent in enumerate(agents):
        y = TOP + i * (ROW_H + ROW_GAP)
        out.append(f'<text x="{LEFT - 8}" y="{y + ROW_H / 2 + 4}" text-anchor="end" '
                   f'font-weight="bold">{escape(agent)}</text>')
        for s in schedule.agents[agent]:
            fam = _family(s.subtask, s.label, aog)
            shades[fam] = shades.get(fam, -1) + 1
            w = max((s.end - s.start) * scale, 1.0)
            out.append(f'<g><title>{escape(s.label)} ({escape(s.subtask)}): {s.start:g}-{s.end:g} s</title>'
                       f'<rect x="{x(s.start):.1f}" y="{y}" width="{w:.1f}" height="{ROW_H}" rx="3" '
                       f'fill="{_colour(fam, shades[fam])}" stroke="#333" stroke-width="0.6"/>')
            text = s.label if len(s.label) * 6 < w else (s.label[: max(int(w / 6) - 1, 0)] + "…" if w > 18 else "")
            out.append(f'<text x="{x(s.start) + 3:.1f}" y="{y + ROW_H / 2 + 4}" font-size="10">'
                       f'{escape(text)}</text></g>')
    out.append("</svg>")
    return "\n".join(out) + "\n"
