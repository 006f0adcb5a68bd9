"""Large AoGs as pictures: a summary by lifted identity, or one sub-tree in full.

Graphviz needs minutes on AoGs of thousands of nodes (a ground HDDL problem easily has 10^4-10^6), so
``xcook render --view aog`` draws, above ``--max-nodes`` nodes, a *summary*: the nodes are grouped by
their lifted identity - the action of a terminal, the task of an Or node, the method of an And node (the
root is its own group), not the ground arguments - and each group is one DOT node showing how many
ground instances it stands for. Edges between groups carry counts: child edges (``x n``: n ground
edges), Or alternatives (with the mean branch probability) and recursion back-edges. The summary has at
most one node per task, method and action of the domain, whatever the size of the problem.

:func:`subtree` cuts the AoG down to the nodes within ``depth`` child edges of one node, which the full
view (:func:`xcook.render.aog.aog_dot`) then draws as usual.
"""

from __future__ import annotations

from collections import Counter, deque
from dataclasses import dataclass

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.render.aog import AND_STYLE, OR_STYLE, SUBTASK_STYLE, TERMINAL_STYLE
from xcook.render.dot import quote

DEFAULT_MAX_NODES = 400
ROOT_STYLE = 'shape=box, style="rounded,filled,bold", fillcolor="#b9d3ee", penwidth=2'

GroupKey = tuple[str, str]  # (kind, lifted name): kind is "root", "and", "or" or "terminal"


@dataclass(frozen=True)
class Group:
    """All ground nodes of one lifted identity."""

    key: GroupKey
    count: int
    subtask: bool = False  # every member is a schedulable sub-task (And nodes)


@dataclass(frozen=True)
class GroupEdge:
    """``count`` ground edges of ``kind`` ("child" or "back") from members of ``src`` to members of ``dst``."""

    src: GroupKey
    dst: GroupKey
    kind: str
    count: int
    probability: float | None = None  # Or alternatives: the mean branch probability


@dataclass(frozen=True)
class Summary:
    name: str
    total_nodes: int
    root: GroupKey
    groups: tuple[Group, ...]  # in the order of their first member in the AoG
    edges: tuple[GroupEdge, ...]


def lifted_key(aog: ir.AoG, n: ir.Terminal | ir.AndNode | ir.OrNode) -> GroupKey:
    """The node's identity without its ground arguments."""
    if n.id == aog.root:
        return ("root", n.label)
    if isinstance(n, ir.Terminal):
        return ("terminal", n.action)
    if isinstance(n, ir.OrNode):
        return ("or", n.task)
    return ("and", n.method or n.task or n.label)


def summarise(aog: ir.AoG) -> Summary:
    """Group the AoG's nodes by :func:`lifted_key` and count members and edges between groups."""
    key_of = {n.id: lifted_key(aog, n) for n in aog.nodes}
    counts: Counter[GroupKey] = Counter(key_of.values())
    subtask: dict[GroupKey, bool] = {}
    child: Counter[tuple[GroupKey, GroupKey]] = Counter()
    prob: dict[tuple[GroupKey, GroupKey], float] = {}
    for n in aog.nodes:
        k = key_of[n.id]
        if isinstance(n, ir.AndNode):
            subtask[k] = subtask.get(k, True) and n.subtask
        if isinstance(n, ir.OrNode):
            for c, p in zip(n.children, n.probabilities, strict=True):
                e = (k, key_of[c])
                child[e] += 1
                prob[e] = prob.get(e, 0.0) + p
        elif isinstance(n, ir.AndNode):
            for c in n.children:
                child[(k, key_of[c])] += 1
    back: Counter[tuple[GroupKey, GroupKey]] = Counter((key_of[a], key_of[b]) for a, b in aog.back_edges)
    groups = tuple(Group(k, c, subtask.get(k, False)) for k, c in counts.items())
    edges = [GroupEdge(s, d, "child", c, prob[(s, d)] / c if (s, d) in prob else None) for (s, d), c in child.items()]
    edges += [GroupEdge(s, d, "back", c) for (s, d), c in back.items()]
    return Summary(aog.name, len(aog.nodes), key_of[aog.root], groups, tuple(edges))


def _group_label(g: Group, alternatives: int) -> str:
    kind, name = g.key
    if kind == "root":
        return f"{name}\n(root)"
    if kind == "terminal":
        return f"{name}\nx {g.count} ground action{'s' if g.count != 1 else ''}"
    if kind == "or":
        per = f", {alternatives / g.count:.1f} alternatives each" if g.count else ""
        return f"task {name}\nx {g.count} Or node{'s' if g.count != 1 else ''}{per}"
    return f"{name}\nx {g.count} method instance{'s' if g.count != 1 else ''}"


def summary_dot(summary: Summary, *, title: str | None = None) -> str:
    """DOT text of a summary: one node per group (same shapes as the full view), edges with counts."""
    ids = {g.key: f"g{i}" for i, g in enumerate(summary.groups)}
    heading = (f"{title or summary.name}: summary of {summary.total_nodes} nodes in {len(summary.groups)} groups "
               "(one node per task / method / action; x n = ground instances)")
    lines = [
        "digraph aog_summary {",
        f'  graph [rankdir=TB, fontname="Helvetica", nodesep=0.3, ranksep=0.5, label={quote(heading)}, labelloc=t];',
        '  node [fontname="Helvetica", fontsize=11];',
        '  edge [fontname="Helvetica", fontsize=9, arrowsize=0.6];',
    ]
    alternatives = Counter[GroupKey]()
    for e in summary.edges:
        if e.kind == "child" and e.src[0] == "or":
            alternatives[e.src] += e.count
    for g in summary.groups:
        style = {"root": ROOT_STYLE, "terminal": TERMINAL_STYLE, "or": OR_STYLE}.get(
            g.key[0], SUBTASK_STYLE if g.subtask else AND_STYLE)
        lines.append(f"  {ids[g.key]} [label={quote(_group_label(g, alternatives[g.key]))}, {style}];")
    for e in summary.edges:
        a, b = ids[e.src], ids[e.dst]
        if e.kind == "back":
            lines.append(f'  {a} -> {b} [style=dotted, color="#a04040", constraint=false, '
                         f'label="recurse x {e.count}"];')
        elif e.probability is not None:
            lines.append(f'  {a} -> {b} [label="x {e.count}, p {e.probability:.2f}", color="#c08a20"];')
        else:
            lines.append(f'  {a} -> {b} [label="x {e.count}"];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def subtree(aog: ir.AoG, root: str | None, depth: int | None) -> ir.AoG:
    """The AoG cut to the nodes within ``depth`` child edges of ``root`` (None: the AoG's root / no bound).

    A kept node keeps only its kept children (Or edges keep their original probabilities); a node whose
    children are not all drawn says how many are left out. Order pairs and back-edges between kept
    nodes are kept. An unknown ``root`` is an error.
    """
    start = root if root is not None else aog.root
    if start not in aog.index:
        raise XcookError(f"--root {start}: no node with that id in '{aog.name}' (ids are n0 ... "
                         f"n{len(aog.nodes) - 1})", Kind.BAD_VALUE)
    if depth is not None and depth < 0:
        raise XcookError(f"--depth {depth}: must be >= 0", Kind.BAD_VALUE)
    level = {start: 0}
    queue = deque([start])
    while queue:
        nid = queue.popleft()
        n = aog.index[nid]
        if isinstance(n, ir.Terminal) or (depth is not None and level[nid] >= depth):
            continue
        for c in n.children:
            if c not in level:
                level[c] = level[nid] + 1
                queue.append(c)
    nodes: list[ir.Terminal | ir.AndNode | ir.OrNode] = []
    for n in aog.nodes:
        if n.id not in level:
            continue
        if isinstance(n, ir.Terminal):
            nodes.append(n)
            continue
        kept = [i for i, c in enumerate(n.children) if c in level]
        if len(kept) == len(n.children):
            nodes.append(n)
            continue
        cut = len(n.children) - len(kept)
        update: dict[str, object] = {"children": [n.children[i] for i in kept],
                                     "label": f"{n.label}\n... {cut} child{'ren' if cut != 1 else ''} not drawn"}
        if isinstance(n, ir.OrNode):
            update["probabilities"] = [n.probabilities[i] for i in kept]
        else:
            update["order"] = [(a, b) for a, b in n.order if a in level and b in level]
        nodes.append(n.model_copy(update=update))
    back = [(a, b) for a, b in aog.back_edges if a in level and b in level]
    fields = {k: getattr(aog, k) for k in ir.AoG.model_fields}  # not model_copy: it would copy the cached index
    return ir.AoG.model_construct(**{**fields, "root": start, "nodes": nodes, "back_edges": back})
