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
from xcook.render.aog import aog_dot
from xcook.render.dot import html_escape, quote, write_picture

if TYPE_CHECKING:
    from xcook.runtime.episode import Episode

ROBOT_ONLY = "#1f6fd1"  # in pg^r, not in pg^h
HUMAN_ONLY = "#e07b00"  # in pg^h, not in pg^r


def parse_graph_diff_dot(aog: ir.AoG, pg_robot: set[str], pg_human: set[str]) -> str:
    """The AoG with the nodes where the two parse graphs differ highlighted: blue = only in the
    robot's pg^r, orange = only in the inferred human pg^h; nodes in neither are greyed out."""
    highlight = {n: ROBOT_ONLY for n in pg_robot - pg_human}
    highlight.update({n: HUMAN_ONLY for n in pg_human - pg_robot})
    title = "parse-graph diff: blue = robot's pg^r only, orange = inferred pg^h only"
    return aog_dot(aog, parse_graph=pg_robot | pg_human, highlight=highlight, fluents=False, title=title)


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
