"""Pictures of an explanation: the parse-graph diff of pg^r against the inferred pg^h, and the
fluent change of the human's expected action (before / after).

Renderers return DOT text; pictures are made by :func:`xcook.render.dot.write_picture`, the one
helper that runs the ``dot`` binary. The report takes plain data (:class:`ExplanationPicture`),
not a runtime object: the runtime builds the pictures, render does not import the runtime.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from xcook.compiler import ir
from xcook.diagnostics import XcookError
from xcook.fileio import write_atomic
from xcook.render.aog import GREY, node_label, node_style
from xcook.render.dot import html_escape, quote, write_picture


@dataclass(frozen=True)
class ExplanationPicture:
    """One explanation, as the report draws it."""

    index: int
    time: float
    level: int
    text: str
    trigger: str
    receiver: str
    texts: dict[str, str]  # level -> text
    inferred: str | None  # the candidate the robot inferred
    expected: str | None  # the sub-task pg^r expects of the human (named in the explanation)
    pg_robot: frozenset[str]
    pg_human: frozenset[str]
    before: frozenset[str]  # the world's fluents when it explained
    after: frozenset[str]  # after the human's expected action
    title: str  # the expected action, in words
    wrong: dict[str, bool] = field(default_factory=dict)  # a fluent the human is wrong about -> its truth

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


def fluent_change_dot(before: set[str] | frozenset[str], after: set[str] | frozenset[str], title: str = "",
                      wrong: Mapping[str, bool] | None = None) -> str:
    """Two panels, the fluents before and after an action: deleted ones red, added ones green; a
    fluent the human is wrong about is listed under both, marked with what it really is."""
    wrong = wrong or {}

    def panel(name: str, label: str, atoms: set[str] | frozenset[str], changed: set[str] | frozenset[str],
              colour: str) -> list[str]:
        rows = []
        for a in sorted(atoms):
            text = html_escape(a)
            rows.append(f'<tr><td align="left"><font color="{colour}"><b>{text}</b></font></td></tr>'
                        if a in changed else f'<tr><td align="left">{text}</td></tr>')
        for a, truth in sorted(wrong.items()):
            said = "holds" if truth else "does NOT hold"
            rows.append(f'<tr><td align="left"><font color="#8e44ad"><i>{html_escape(a)} {said} '
                        f'(you believe otherwise)</i></font></td></tr>')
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


def write_report(aog: ir.AoG, pictures: Sequence[ExplanationPicture], directory: str | Path,
                 meta: Mapping[str, object] | None = None) -> list[str]:
    """For each explanation: its parse-graph diff and its fluent change, as DOT (and SVG), plus
    ``explanations.json`` listing them (with ``meta``). Returns the files written."""
    out = Path(directory)
    files: list[str] = []
    entries = []
    for pic in pictures:
        i = pic.index
        diff = parse_graph_diff_dot(aog, set(pic.pg_robot), set(pic.pg_human))
        files += _picture(diff, out / f"explanation-{i:02d}-diff")
        files += _picture(fluent_change_dot(pic.before, pic.after, pic.title, pic.wrong),
                          out / f"explanation-{i:02d}-fluents")
        entries.append({"index": i, "time": pic.time, "level": pic.level, "text": pic.text, "trigger": pic.trigger,
                        "receiver": pic.receiver, "texts": pic.texts, "inferred": pic.inferred,
                        "expected": pic.expected, "wrong_fluents": pic.wrong,
                        "diff": f"explanation-{i:02d}-diff", "fluents": f"explanation-{i:02d}-fluents"})
    index = out / "explanations.json"
    write_atomic(index, json.dumps({**(meta or {}), "explanations": entries}, indent=2) + "\n")
    files.append(str(index))
    return files
