"""Pass 6: causal checks on the lowered AoG, so that ``check`` rejects what planning would reject later.

- *Needs that can never hold.* Delete-relaxed reachability over the AoG's actions, per performing
  agent: an agent for whom some precondition of an action can never hold (not in ``:init``, and no
  action that can run ever makes it, e.g. ``(hand-empty robot)`` missing from ``:init``) can never
  perform it; it is dropped from the action's agents with a warning, and an action that no agent can
  ever perform is an error.
- *Needs made too late.* A precondition that is not in ``:init`` and that only actions ordered after
  the action needing it make (an assembly order that places the producer after the consumer; actions
  in other branches of an Or node above both do not count) is an error: no schedule can satisfy it.

Both are reported once per source position (every grounded instance of a method shares its spans).
"""

from __future__ import annotations

from graphlib import CycleError, TopologicalSorter

from xcook.compiler import ir
from xcook.diagnostics import Diagnostics, Kind, Span

MAX_ORDER_CHECK_NODES = 5_000  # the order check keeps a bit set per node (quadratic memory): skipped above


def _span(node: ir.Terminal | ir.AndNode | ir.OrNode) -> Span | None:
    return Span(node.source.path, node.source.line, node.source.col) if node.source else None


def check_causal(aog: ir.AoG, diags: Diagnostics) -> ir.AoG:
    """Report needs that can never hold or are made too late; returns the AoG with the agents that can
    never perform an action removed from it."""
    aog = _restrict_agents(aog, diags)
    if len(aog.nodes) <= MAX_ORDER_CHECK_NODES:
        _made_too_late(aog, diags)
    return aog


# -- needs that can never hold ----------------------------------------------------------------------

def relaxed_reachable(aog: ir.AoG) -> set[str]:
    """Every atom some sequence of the AoG's actions can make true, ignoring deletes and order."""
    reached = set(aog.init)
    pending = [(t, agent) for t in aog.terminals() for agent in t.agents]
    changed = True
    while changed:
        changed = False
        left = []
        for t, agent in pending:
            if all(ir.bind_agent(a, agent) in reached for a in t.pre):
                reached.update(ir.bind_agent(a, agent) for a in t.add)
                changed = True
            else:
                left.append((t, agent))
        pending = left
    return reached


def _restrict_agents(aog: ir.AoG, diags: Diagnostics) -> ir.AoG:
    reached = relaxed_reachable(aog)
    makers: dict[str, list[ir.Terminal]] = {}
    for t in aog.terminals():
        for agent in t.agents:
            for a in t.add:
                makers.setdefault(ir.bind_agent(a, agent), []).append(t)
    # one diagnostic per agent (or group of agents), at the first action in pre-order: the earliest step,
    # whose missing need is the cause; the later actions it blocks are counted, not reported
    first: dict[tuple[bool, tuple[str, ...]], tuple[ir.Terminal, str]] = {}  # (nobody else, agents) -> cause
    blocked: dict[tuple[bool, tuple[str, ...]], int] = {}
    replaced: dict[str, ir.Terminal] = {}
    for t in aog.terminals():
        missing = {agent: next((b for a in t.pre if (b := ir.bind_agent(a, agent)) not in reached), None)
                   for agent in t.agents}
        never = {agent: atom for agent, atom in missing.items() if atom is not None}
        if not never:  # (an action with no agent at all is reported by lower)
            continue
        everyone = len(never) == len(t.agents)
        for group in [tuple(never)] if everyone else [(agent,) for agent in never]:
            group_key = (everyone, group)
            first.setdefault(group_key, (t, never[group[0]]))
            blocked[group_key] = blocked.get(group_key, 0) + 1
        if not everyone:
            keep = [a for a in t.agents if a not in never]
            replaced[t.id] = t.model_copy(update={"agents": keep, "duration": {a: t.duration[a] for a in keep}})
    for group_key, (t, atom) in first.items():
        more = blocked[group_key] - 1
        also = f" ({more} more action{'s' * (more != 1)} cannot be performed because of it)" if more else ""
        everyone, group = group_key
        if everyone:
            diags.error(Kind.UNREACHABLE_FLUENT, f"'{t.label}' can never be performed by {'/'.join(group)}: "
                        f"it needs {atom}, {_why(atom, makers)}{also}", _span(t))
        else:
            diags.warning(Kind.UNREACHABLE_FLUENT, f"agent '{group[0]}' can never perform '{t.label}': it needs "
                          f"{atom}, {_why(atom, makers)}{also}", _span(t))
    if not replaced:
        return aog
    restricted = aog.model_copy(update={"nodes": [replaced.get(n.id, n) for n in aog.nodes]})
    restricted.__dict__.pop("index", None)  # the cached id -> node map of the old nodes
    return restricted


def _why(atom: str, makers: dict[str, list[ir.Terminal]]) -> str:
    if atom not in makers:
        return "which nothing in :init provides and no action makes"
    labels = sorted({f"'{t.label}'" for t in makers[atom]})
    return (f"which nothing in :init provides, and the actions that make it ({', '.join(labels[:3])}"
            f"{', ...' if len(labels) > 3 else ''}) can never run before it")


# -- needs made too late ----------------------------------------------------------------------------

def _shape(atom: str, agents: set[str]) -> str:
    """The atom with every agent replaced by the placeholder: whose hand it is does not matter here."""
    pred, *args = ir.atom_parts(atom)
    return ir.atom(pred, [ir.AGENT if a in agents else a for a in args])


def _after(aog: ir.AoG) -> dict[str, int] | None:
    """Per terminal, a bit set of the terminals ordered after it (bit i: the i-th terminal); None when
    the order is cyclic (reported by validate)."""
    succ: dict[tuple[str, str], list[tuple[str, str]]] = {}

    def edge(a: tuple[str, str], b: tuple[str, str]) -> None:
        succ.setdefault(a, []).append(b)
        succ.setdefault(b, [])

    for n in aog.nodes:
        edge(("s", n.id), ("e", n.id))
        if isinstance(n, ir.AndNode | ir.OrNode):
            for c in n.children:
                edge(("s", n.id), ("s", c))
                edge(("e", c), ("e", n.id))
        if isinstance(n, ir.AndNode):
            for a, b in n.order:
                edge(("e", a), ("s", b))
    bit = {t.id: 1 << i for i, t in enumerate(aog.terminals())}
    try:  # successors first: each node's successors are its "predecessors" for the sorter
        order = list(TopologicalSorter(succ).static_order())
    except CycleError:
        return None
    below: dict[tuple[str, str], int] = {}
    for v in order:
        reach = 0
        for s in succ[v]:
            reach |= below[s] | (bit.get(s[1], 0) if s[0] == "s" else 0)
        below[v] = reach
    return {t: below[("e", t)] for t in bit}


def _branches(aog: ir.AoG) -> dict[str, dict[str, str]]:
    """Per node, the child taken at each Or node above it."""
    out: dict[str, dict[str, str]] = {aog.root: {}}
    for n in aog.nodes:  # pre-order: a parent comes before its children
        for c in n.children if isinstance(n, ir.AndNode | ir.OrNode) else []:
            out[c] = {**out[n.id], n.id: c} if isinstance(n, ir.OrNode) else out[n.id]
    return out


def _compatible(a: dict[str, str], b: dict[str, str]) -> bool:
    """Two nodes can be in one parse graph: no Or node above both takes different children to them."""
    return all(b.get(o, c) == c for o, c in a.items())


def _made_too_late(aog: ir.AoG, diags: Diagnostics) -> None:
    agents = {a.name for a in aog.agents}
    terminals = aog.terminals()
    initial = {_shape(a, agents) for a in aog.init}
    makers: dict[str, list[int]] = {}
    for i, t in enumerate(terminals):
        for a in t.add:
            makers.setdefault(_shape(a, agents), []).append(i)
    after = _after(aog)
    if after is None:
        return
    branch = _branches(aog)
    reported: set[object] = set()
    for t in terminals:
        for atom in t.pre:
            shape = _shape(atom, agents)
            if shape in initial or t.source in reported:
                continue
            producers = [i for i in makers.get(shape, []) if _compatible(branch[t.id], branch[terminals[i].id])]
            if not producers:
                continue  # never made at all is the reachability check's to report
            if all(after[t.id] >> i & 1 for i in producers):
                reported.add(t.source)
                made = sorted({terminals[i].label for i in producers})
                first = terminals[producers[0]]
                line = f" (line {first.source.line})" if first.source else ""
                what = (f"the only action that makes it, '{made[0]}'{line}, is" if len(made) == 1 else
                        f"every action that makes it ({', '.join(repr(m) for m in made[:3])}) is")
                diags.error(Kind.NEED_AFTER, f"'{t.label}' needs {atom}, which is not in "
                            f":init, but {what} ordered after it", _span(t))
