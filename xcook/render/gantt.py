"""The schedule as a Gantt chart (the paper's Fig. 6): one row per agent, a colour per sub-task.

DOT text with every shape pinned at its position (``layout=neato``, points), so the chart is written
like every other view: ``.dot`` as it is, ``.svg``/``.png``/``.pdf`` through Graphviz. Colours come
from the sub-task's method (all "prepare-lettuce" sub-tasks share a hue, each instance a shade) so
the same kind of work reads alike across agents. The walk between two sub-tasks of an agent (from
where one ends to where the next starts, drawn right after the first ends) is a grey band; walking
inside a sub-task is part of its bar. A sub-task that ends with a passive process (the grill cooks
on its own) has a bar as long as its agent works on it and, from its end, a thin band in its colour
until the process is done, in a lane below the agent's row (so the agent's next bars never hide it;
overlapping processes of one agent get lanes of their own): the agent is free meanwhile. Labels are
never cut: the chart is widened until each label fits its bar (wrapped on up to three lines); a label
that still does not fit is numbered and listed below.
"""

from __future__ import annotations

import colorsys
import hashlib
import math
import re

from xcook.compiler import ir
from xcook.diagnostics import XcookError
from xcook.render.dot import quote
from xcook.solvers.schedule import Schedule, Slot

ROW_H, ROW_GAP, LEFT, TOP, RIGHT, BOTTOM = 40.0, 18.0, 90.0, 44.0, 30.0, 48.0
LANE_H = 5.0  # a process band's height, in a lane of its own below its agent's row
BASE_WIDTH, MAX_WIDTH, PX_PER_S_MAX = 1000.0, 1600.0, 40.0
FONT, CHAR_W, MAX_LINES = 9.0, 0.55, 3  # label font size, glyph width / size, line height
WALK_FILL = "#d9d9d9"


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


def text_width(text: str, size: float = FONT) -> float:
    """A generous estimate of the width of ``text`` in points (sans-serif)."""
    return len(text) * size * CHAR_W


def _pieces(label: str) -> list[tuple[str, str]]:
    """(separator before, piece): a label may break at a space or after a hyphen."""
    out: list[tuple[str, str]] = []
    for i, word in enumerate(label.split(" ")):
        parts = re.findall(r"[^-]+-?|-", word) or [word]
        out += [(" " if i and j == 0 else "", part) for j, part in enumerate(parts)]
    return out


def wrap(label: str, width: float, max_lines: int = MAX_LINES) -> list[str] | None:
    """``label`` broken at spaces and hyphens into at most ``max_lines`` lines that fit ``width``; None
    if it cannot be."""
    lines: list[str] = []
    for sep, piece in _pieces(label):
        if lines and text_width(lines[-1] + sep + piece) <= width:
            lines[-1] += sep + piece
        else:
            lines.append(piece)
    if len(lines) > max_lines or any(text_width(line) > width for line in lines):
        return None
    return lines


def _needed_width(label: str) -> float:
    """The narrowest bar (points, with padding) that shows ``label`` wrapped on up to MAX_LINES lines."""
    longest = max(text_width(piece) for _, piece in _pieces(label))
    total = text_width(label)
    width = max(longest, total / MAX_LINES)
    while wrap(label, width) is None:
        width += FONT * CHAR_W
    return width + 6


def busy_until(slot: Slot) -> float:
    """When the agent's own part of the sub-task ends (before the passive process it started, if any)."""
    return slot.units()[-1][2]


def walks(schedule: Schedule, aog: ir.AoG) -> dict[str, list[tuple[float, float]]]:
    """Per agent, the (start, end) in seconds of each walk between its sub-tasks, from the layout's
    distances; empty when the schedule does not match the AoG's sub-tasks."""
    from xcook.solvers import problem_from_aog

    try:
        problem = problem_from_aog(aog)
    except XcookError:
        return {}
    scale = problem.ticks_per_second
    out: dict[str, list[tuple[float, float]]] = {}
    for agent, slots in schedule.agents.items():
        if agent not in problem.origin:
            continue
        here: str | None = problem.origin[agent]
        free = problem.agent_release(agent) / scale
        segments = []
        for s in slots:
            units = [u[0] for u in s.units()]  # the problem's tasks of the slot: its steps, or itself
            if any(u not in problem.index for u in units):
                return {}
            first, last = problem.task(units[0]), problem.task(units[-1])
            seconds = problem.travel_time(agent, here, first.start_station) / scale
            if seconds > 0:
                segments.append((free, min(free + seconds, s.start)))
            here = last.end_station or last.start_station or here
            free = busy_until(s)
        out[agent] = segments
    return out


def _process_lanes(row: list[Slot]) -> dict[int, int]:
    """Per slot of one agent that ends with a passive process, the lane below the agent's row its band
    goes in: the first lane free by the time the process starts (processes of one agent may overlap,
    and none is hidden under the agent's next bar)."""
    ends: list[float] = []  # per lane, when its last band ends
    out = {}
    for k, s in sorted(enumerate(row), key=lambda ks: busy_until(ks[1])):
        busy = busy_until(s)
        if s.end <= busy + 1e-9:
            continue
        lane = next((j for j, e in enumerate(ends) if e <= busy + 1e-9), len(ends))
        if lane == len(ends):
            ends.append(s.end)
        else:
            ends[lane] = s.end
        out[k] = lane
    return out


def gantt_dot(schedule: Schedule, aog: ir.AoG | None = None) -> str:
    """The Gantt chart of ``schedule`` as DOT with pinned positions; ``aog`` (optional) gives the
    sub-task families and the walks between sub-tasks."""
    agents = list(schedule.agents)
    slots = [s for a in agents for s in schedule.agents[a]]
    t_min = min([0.0, *(s.start for s in slots)])
    span = max(schedule.makespan - t_min, 1e-9)
    base = min(PX_PER_S_MAX, (BASE_WIDTH - LEFT - RIGHT) / span)
    wanted = max([base, *(_needed_width(s.label) / max(busy_until(s) - s.start, 1e-9) for s in slots)])
    scale = min(wanted, max(base, (MAX_WIDTH - LEFT - RIGHT) / span))
    walked = walks(schedule, aog) if aog is not None else {}

    def x(t: float) -> float:
        return LEFT + (t - t_min) * scale

    lanes = {agent: _process_lanes(schedule.agents[agent]) for agent in agents}
    row_top = {}
    axis_y = TOP
    for agent in agents:  # each row, then its process lanes, then the gap to the next row
        row_top[agent] = axis_y
        axis_y += ROW_H + ROW_GAP + len(set(lanes[agent].values())) * (LANE_H + 1)
    unfit = sum(1 for s in slots if wrap(s.label, max((busy_until(s) - s.start) * scale, 1.0) - 6) is None)
    height = axis_y + BOTTOM + 14 * unfit + 6
    pin = _Pins(height)
    notes: list[tuple[int, Slot]] = []
    shapes: list[str] = []
    shades: dict[str, int] = {}
    for i, agent in enumerate(agents):
        y_top = row_top[agent]
        shapes.append(pin.text(f"agent{i}", agent, LEFT - 8 - text_width(agent, 11) / 2, y_top + ROW_H / 2, 11,
                               bold=True))
        for j, (a, b) in enumerate(walked.get(agent, [])):
            shapes.append(pin.box(f"walk{i}_{j}", x(a), y_top + ROW_H * 0.3, (b - a) * scale, ROW_H * 0.4,
                                  WALK_FILL, "", tooltip=f"{agent} walks {a:g}-{b:g} s", dashed=True))
        for k, s in enumerate(schedule.agents[agent]):
            fam = _family(s.subtask, s.label, aog)
            shades[fam] = shades.get(fam, -1) + 1
            busy = busy_until(s)
            w = max((busy - s.start) * scale, 1.0)
            if k in lanes[agent]:  # the process it started runs on while the agent is free: a lane below its row
                lane_y = y_top + ROW_H + 2 + lanes[agent][k] * (LANE_H + 1)
                shapes.append(pin.box(f"process{i}_{k}", x(busy), lane_y, (s.end - busy) * scale,
                                      LANE_H, _colour(fam, shades[fam]), "", dashed=True,
                                      tooltip=f"{s.label} ({s.subtask}): runs on its own {busy:g}-{s.end:g} s"))
            lines = wrap(s.label, w - 6)
            if lines is None:
                notes.append((len(notes) + 1, s))
                label = str(len(notes)) if text_width(str(len(notes))) <= w - 2 else ""
                if not label:  # too narrow even for its number: the number goes above the bar
                    shapes.append(pin.text(f"num{i}_{k}", str(len(notes)), x(s.start) + w / 2, y_top - 6, 8))
            else:
                label = "\n".join(lines)
            shapes.append(pin.box(f"slot{i}_{k}", x(s.start), y_top, w, ROW_H, _colour(fam, shades[fam]), label,
                                  tooltip=f"{s.label} ({s.subtask}): {s.start:g}-{s.end:g} s"))
    step = _tick_step(span)
    t = (t_min // step) * step
    ticks = 0
    while t <= schedule.makespan + 1e-9:
        if t >= t_min - 1e-9:
            shapes.append(pin.line(f"grid{ticks}", x(t), TOP - 4, x(t), axis_y, "#dddddd"))
            shapes.append(pin.text(f"tick{ticks}", f"{t:g}", x(t), axis_y + 12, 10))
            ticks += 1
        t += step
    shapes.append(pin.line("axis", LEFT, axis_y, x(schedule.makespan), axis_y, "black"))
    legend = "   grey dashed bands: walking between sub-tasks" if walked else ""
    if any(s.end > busy_until(s) + 1e-9 for s in slots):
        legend += "   thin bands: a process running on its own"
    shapes.append(pin.text("xlabel", "time (s)" + legend, LEFT + span * scale / 2, axis_y + 28, 10))
    y = axis_y + BOTTOM
    for n, s in notes:
        text = f"{n}: {s.label} ({s.subtask}, {s.start:g}-{s.end:g} s)"
        shapes.append(pin.text(f"note{n}", text, LEFT + text_width(text, 10) / 2, y, 10))
        y += 14
    title = (f"{schedule.problem or 'schedule'} - {schedule.solver}, makespan {schedule.makespan:g} s"
             f"{' (optimal)' if schedule.optimal else f' (bound {schedule.bound:g} s)'}")
    shapes.append(pin.text("title", title, LEFT + text_width(title, 13) / 2, 18, 13, bold=True))
    width = LEFT + span * scale + RIGHT
    body = "\n".join(shapes)
    return ("digraph gantt {\n"
            f'  graph [layout=neato, inputscale=72, splines=line, outputorder=edgesfirst, bgcolor=white, '
            f'pad=0.1, bb="0,0,{width:.1f},{height:.1f}"];\n'
            '  node [fontname="Helvetica", fixedsize=true, margin=0];\n'
            '  edge [arrowhead=none, penwidth=0.8];\n'
            f"{body}\n"
            f'  corner0 [shape=point, style=invis, width=0, pos="0,0!"];\n'
            f'  corner1 [shape=point, style=invis, width=0, pos="{width:.1f},{height:.1f}!"];\n'
            "}\n")


class _Pins:
    """DOT shapes pinned at positions given top-down in points (Graphviz's y axis points up)."""

    def __init__(self, height: float) -> None:
        self.height = height

    def pos(self, x: float, y: float) -> str:
        return f'pos="{x:.1f},{self.height - y:.1f}!"'

    def box(self, name: str, x0: float, y0: float, w: float, h: float, fill: str, label: str, *, tooltip: str,
            dashed: bool = False) -> str:
        style = '"filled,dashed"' if dashed else '"filled,rounded"'
        colour = "#888888" if dashed else "#333333"
        return (f'  {name} [shape=box, style={style}, fillcolor="{fill}", color="{colour}", penwidth=0.6, '
                f"width={w / 72:.4f}, height={h / 72:.4f}, fontsize={FONT:g}, label={quote(label)}, "
                f"tooltip={quote(tooltip)}, {self.pos(x0 + w / 2, y0 + h / 2)}];")

    def text(self, name: str, text: str, cx: float, cy: float, size: float, bold: bool = False) -> str:
        font = ', fontname="Helvetica-Bold"' if bold else ""
        return (f"  {name} [shape=plaintext, fixedsize=false, fontsize={size:g}{font}, label={quote(text)}, "
                f"{self.pos(cx, cy)}];")

    def line(self, name: str, x0: float, y0: float, x1: float, y1: float, colour: str) -> str:
        return (f'  {name}_a [shape=point, width=0.01, color="{colour}", {self.pos(x0, y0)}];\n'
                f'  {name}_b [shape=point, width=0.01, color="{colour}", {self.pos(x1, y1)}];\n'
                f'  {name}_a -> {name}_b [color="{colour}"];')
