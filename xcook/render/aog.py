"""The STC-AoG as DOT, in the style of Fig. 2 of the paper.

And nodes are boxes, Or nodes diamonds with the branch probabilities on their edges, terminal
actions ellipses with their fluent changes (+ added, - deleted). Temporal order is a dashed edge
between siblings, a recursive back-edge a dotted one. A parse graph (one child per Or node) can be
emphasised: the nodes outside it are greyed out; a diff highlights chosen nodes in colour.
"""

from __future__ import annotations

from xcook.compiler import ir
from xcook.render.dot import quote

AND_STYLE = 'shape=box, style="rounded,filled", fillcolor="#dbe8f7"'
SUBTASK_STYLE = 'shape=box, style="rounded,filled,bold", fillcolor="#c6dbf2"'
OR_STYLE = 'shape=diamond, style=filled, fillcolor="#fde9c4"'
TERMINAL_STYLE = 'shape=ellipse, style=filled, fillcolor="#e3f1df", fontsize=10'
GREY = 'color="#bbbbbb", fontcolor="#bbbbbb", fillcolor="#f4f4f4"'


def _fluent_lines(t: ir.Terminal, limit: int = 4) -> list[str]:
    changes = [f"+ {a}" for a in t.add] + [f"- {a}" for a in t.delete]
    if len(changes) > limit:
        changes = changes[:limit] + [f"... {len(changes) - limit} more"]
    return changes


def node_label(n: ir.Terminal | ir.AndNode | ir.OrNode, fluents: bool = True) -> str:
    if isinstance(n, ir.Terminal):
        who = "/".join(n.agents) if n.agents else "nobody"
        lines = [n.label, f"[{who}]"]
        if fluents:
            lines += _fluent_lines(n)
        return "\n".join(lines)
    return n.label


def node_style(n: ir.Terminal | ir.AndNode | ir.OrNode) -> str:
    if isinstance(n, ir.Terminal):
        return TERMINAL_STYLE
    if isinstance(n, ir.OrNode):
        return OR_STYLE
    return SUBTASK_STYLE if n.subtask else AND_STYLE


def aog_dot(aog: ir.AoG, *, parse_graph: set[str] | None = None, highlight: dict[str, str] | None = None,
            fluents: bool = True, title: str | None = None) -> str:
    """DOT text of the AoG. ``parse_graph``: node ids to keep in full colour; ``highlight``: id -> colour."""
    highlight = highlight or {}
    lines = [
        "digraph aog {",
        '  graph [rankdir=TB, fontname="Helvetica", nodesep=0.25, ranksep=0.45'
        + (f", label={quote(title)}, labelloc=t" if title else "") + "];",
        '  node [fontname="Helvetica", fontsize=11];',
        '  edge [fontname="Helvetica", fontsize=9, arrowsize=0.6];',
    ]
    for n in aog.nodes:
        style = node_style(n)
        extra = ""
        if parse_graph is not None and n.id not in parse_graph:
            extra = ", " + GREY
        if n.id in highlight:
            extra = f', color="{highlight[n.id]}", penwidth=3'
        lines.append(f"  {n.id} [label={quote(node_label(n, fluents))}, {style}{extra}];")
    for n in aog.nodes:
        if isinstance(n, ir.OrNode):
            for child, p in zip(n.children, n.probabilities, strict=True):
                grey = parse_graph is not None and child not in parse_graph
                lines.append(f'  {n.id} -> {child} [label="{p:.2f}"{", " + GREY if grey else ""}];')
        elif isinstance(n, ir.AndNode):
            for child in n.children:
                lines.append(f"  {n.id} -> {child};")
            for a, b in n.order:
                lines.append(f'  {a} -> {b} [style=dashed, color="#7a7a7a", constraint=false];')
    for a, b in aog.back_edges:
        lines.append(f'  {a} -> {b} [style=dotted, color="#a04040", constraint=false, label="recurse"];')
    lines.append("}")
    return "\n".join(lines) + "\n"
