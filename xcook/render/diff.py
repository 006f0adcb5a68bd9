"""Pictures of an explanation: the parse-graph diff of pg^r against the inferred pg^h, and the
fluent change of the human's expected action (before / after).

Renderers return DOT text; pictures are made by :func:`xcook.render.dot.write_picture`, the one
helper that runs the ``dot`` binary.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

from xcook.compiler import ir
from xcook.diagnostics import XcookError
from xcook.fileio import write_atomic
from xcook.render.aog import GREY, node_label, node_style
from xcook.render.dot import html_escape, quote, write_picture

if TYPE_CHECKING:
    from xcook.runtime.episode import Episode

ROBOT_ONLY = "#1f6fd1"  # in pg^r, not in pg^h
HUMAN_ONLY = "#e07b00"  # in pg^h, not in pg^r


def parse_graph_diff_dot(aog: ir.AoG, pg_robot: set[str], pg_human: set[str]) -> str:
    """The part of the AoG where the two parse graphs differ, with its context: each node in one parse
    graph only (blue = the robot's pg^r only, orange = the inferred pg^h only) that has no such parent,
    its ancestors up to the root, and per drawn node its other children collapsed into one box saying
    how many there are. What lies below a highlighted node is collapsed too (its count is in its box)."""
    changed = (pg_robot - pg_human) | (pg_human - pg_robot)
    parent: dict[str, str] = {}
    for n in aog.nodes:
        for c in _children(n):
            parent.setdefault(c, n.id)
    tops = [n.id for n in aog.nodes if n.id in changed and parent.get(n.id) not in changed]
    keep = {aog.root}
    for top in tops:
        up = top
        while up not in keep:
            keep.add(up)
            up = parent[up]
    both = pg_robot & pg_human
    title = ("parse-graph diff: blue = robot's pg^r only, orange = inferred pg^h only" if tops else
             "parse-graph diff: the two parse graphs agree")
    lines = ["digraph diff {",
             f'  graph [rankdir=TB, fontname="Helvetica", nodesep=0.25, ranksep=0.45, label={quote(title)}, '
             "labelloc=t];",
             '  node [fontname="Helvetica", fontsize=11];',
             '  edge [fontname="Helvetica", fontsize=9, arrowsize=0.6];']
    for n in aog.nodes:
        if n.id not in keep:
            continue
        label = node_label(n, fluents=False)
        style = node_style(n)
        if n.id in changed:
            below = len(_subtree(aog, n.id)) - 1
            label += f"\n(+{below} node{'s' * (below != 1)} below)" if below else ""
            colour = ROBOT_ONLY if n.id in pg_robot else HUMAN_ONLY
            style += f', color="{colour}", penwidth=3'
        elif n.id not in both:
            style += ", " + GREY
        lines.append(f"  {n.id} [label={quote(label)}, {style}];")
        if n.id in changed:
            continue
        kids = _children(n)
        probability = dict(zip(kids, n.probabilities, strict=True)) if isinstance(n, ir.OrNode) else {}
        for c in kids:
            if c in keep:
                edge = f' [label="{probability[c]:.2f}"]' if c in probability else ""
                lines.append(f"  {n.id} -> {c}{edge};")
        if isinstance(n, ir.AndNode):
            for a, b in n.order:
                if a in keep and b in keep:
                    lines.append(f'  {a} -> {b} [style=dashed, color="#7a7a7a", constraint=false];')
        rest = [c for c in kids if c not in keep]
        if rest:
            shared = sum(1 for c in rest if c in both)
            first = aog.node(rest[0]).label
            what = (f"{len(rest)} other {'child' if len(rest) == 1 else 'children'}"
                    f"\n({first}{', ...' if len(rest) > 1 else ''})")
            detail = f"\n{shared} in both parse graphs" if shared else "\nin neither parse graph"
            lines.append(f"  {n.id}_rest [label={quote(what + detail)}, shape=box, style=dashed, "
                         'color="#999999", fontcolor="#666666", fontsize=9];')
            lines.append(f'  {n.id} -> {n.id}_rest [style=dashed, color="#999999"];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def _children(n: ir.Terminal | ir.AndNode | ir.OrNode) -> list[str]:
    return list(n.children) if isinstance(n, ir.AndNode | ir.OrNode) else []


def _subtree(aog: ir.AoG, node_id: str) -> set[str]:
    out: set[str] = set()
    stack = [node_id]
    while stack:
        n = stack.pop()
        if n not in out:
            out.add(n)
            stack.extend(_children(aog.node(n)))
    return out


def fluent_change_dot(before: set[str], after: set[str], title: str = "") -> str:
    """Two panels, the fluents before and after an action: deleted ones red, added ones green."""

    def panel(name: str, label: str, atoms: set[str], changed: set[str], colour: str) -> list[str]:
        rows = []
        for a in sorted(atoms):
            text = html_escape(a)
            rows.append(f'<tr><td align="left"><font color="{colour}"><b>{text}</b></font></td></tr>'
                        if a in changed else f'<tr><td align="left">{text}</td></tr>')
        body = "".join(rows) or "<tr><td>(nothing)</td></tr>"
        return [f'  {name} [shape=plaintext, label=<<table border="1" cellborder="0" cellspacing="2">'
                f'<tr><td><b>{html_escape(label)}</b></td></tr>{body}</table>>];']

    lines = ["digraph fluents {", '  graph [rankdir=LR, fontname="Helvetica"'
             + (f", label={quote(title)}, labelloc=t" if title else "") + "];",
             '  node [fontname="Helvetica", fontsize=11];']
    lines += panel("before", "before", before, before - after, "#c0392b")
    lines += panel("after", "after", after, after - before, "#1e8449")
    lines += ['  before -> after [label="action"];', "}"]
    return "\n".join(lines) + "\n"


def _picture(dot_text: str, stem: Path) -> list[str]:
    """Write ``stem.dot`` and, when Graphviz is installed, ``stem.svg``; the files written."""
    written = [str(stem.with_suffix(".dot"))]
    write_atomic(written[0], dot_text)
    try:
        write_picture(dot_text, str(stem.with_suffix(".svg")))
        written.append(str(stem.with_suffix(".svg")))
    except XcookError:
        pass  # no dot binary: the DOT text is there
    return written


def write_report(ep: Episode, directory: str | Path) -> list[str]:
    """For each explanation of an episode: its parse-graph diff and its fluent change, as DOT (and
    SVG), plus ``explanations.json`` listing them. Returns the files written."""
    out = Path(directory)
    files: list[str] = []
    entries = []
    for i, (rec, snap) in enumerate(zip(ep.explanations, ep.snapshots, strict=True), start=1):
        diff = parse_graph_diff_dot(ep.aog, snap.pg_robot, snap.pg_human)
        files += _picture(diff, out / f"explanation-{i:02d}-diff")
        after = (snap.fluents - set(snap.content.after_delete)) | set(snap.content.after_add)
        title = snap.content.human_action_text or "no expected action"
        files += _picture(fluent_change_dot(snap.fluents, after, title), out / f"explanation-{i:02d}-fluents")
        entries.append({"index": i, "time": rec.time, "level": rec.level, "text": rec.text,
                        "trigger": rec.trigger, "texts": {str(k): snap.content.text(k) for k in (1, 2, 3)},
                        "inferred": snap.inferred, "expected": snap.content.human_subtask,
                        "diff": f"explanation-{i:02d}-diff", "fluents": f"explanation-{i:02d}-fluents"})
    index = out / "explanations.json"
    write_atomic(index, json.dumps({"spec": ep.spec, "condition": ep.config.condition, "seed": ep.config.seed,
                                    "explanations": entries}, indent=2) + "\n")
    files.append(str(index))
    return files
