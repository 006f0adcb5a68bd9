"""Pass 4 for HDDL: lower the grounded decomposition graph to the STC-AoG IR.

Compound task -> Or node over its method instances (the And node itself when only one applies);
method -> And node (``order`` from its ordering); primitive action -> Terminal; ``:htn`` -> the root
And node. Ids are pre-order ``n0, n1, ...``; labels are ``name arg1 arg2``. Instances are shared: a task
or action instance is one node, listed as a child of every parent that uses it, and a use of an instance
that is still being expanded (recursion) is a ``back_edges`` entry ``(using And node, ancestor)``.
HDDL has no agents, durations or places: one agent ``agent``, 1.0 s per action, no station, no layout.
"""

from __future__ import annotations

import sys

from xcook.compiler import ir
from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols
from xcook.compiler.pddl.ground import Grounding, Key, MethodInstance
from xcook.compiler.pddl.semantics import effect_literals, literals
from xcook.diagnostics import Diagnostics, Kind

AGENT_NAME = "agent"
DURATION = 1.0


def _source(span: object) -> ir.Source | None:
    line = getattr(span, "line", 0)
    return ir.Source(path=span.path, line=line, col=span.col) if line else None  # type: ignore[attr-defined]


class _Lowerer:
    def __init__(self, sym: Symbols, g: Grounding, diags: Diagnostics) -> None:
        self.sym, self.g, self.diags = sym, g, diags
        self.nodes: list[ir.Terminal | ir.AndNode | ir.OrNode | None] = []
        self.back_edges: list[tuple[str, str]] = []
        self.done: dict[Key, str] = {}
        self.active: dict[Key, str] = {}
        self.reported: set[str] = set()

    def new(self) -> tuple[str, int]:
        self.nodes.append(None)
        return f"n{len(self.nodes) - 1}", len(self.nodes) - 1

    def use(self, key: Key, parent: str) -> str | None:
        if key in self.done:
            return self.done[key]
        if key in self.active:
            self.back_edges.append((parent, self.active[key]))
            return None
        if key in self.g.actions:
            node_id, slot = self.new()
            self.nodes[slot] = self.terminal(node_id, key)
            self.done[key] = node_id
            return node_id
        insts = self.g.methods[key]
        node_id, slot = self.new()
        self.active[key] = node_id
        if len(insts) == 1:
            self.nodes[slot] = self.method(node_id, insts[0], task=key[0])
        else:
            kids = []
            for mi in insts:
                kid, kslot = self.new()
                self.nodes[kslot] = self.method(kid, mi)
                kids.append(kid)
            self.nodes[slot] = ir.OrNode(id=node_id, label=_label(key), task=key[0], children=kids,
                                         probabilities=_probabilities(insts))
        del self.active[key]
        self.done[key] = node_id
        return node_id

    def method(self, node_id: str, mi: MethodInstance, task: str | None = None) -> ir.AndNode:
        m = mi.method
        children = [self.use(c, node_id) for c in mi.children]
        index = {st.id.key: i for i, st in enumerate(m.network.subtasks) if st.id is not None}
        pairs = [(index[o.before.key], index[o.after.key]) for o in m.network.ordering
                 if o.before.key in index and o.after.key in index]
        order = _order(m.network.ordered, children, pairs)
        pre: list[str] = []
        pre_not: list[str] = []
        if m.precondition is not None:
            lits = literals(m.precondition, mi.env, self.sym)
            if lits is None:
                self.unsupported(m.name.key, f"the precondition of method '{m.name.text}' is not a conjunction of "
                                 "literals; the AoG cannot represent it", m.precondition.span)
            else:
                pre, pre_not = lits[0], lits[1]
        kids = [c for c in children if c is not None]
        shown = [mi.env.get(p.name.key, p.name.key) for p in m.params]
        subtask = bool(kids) and all(isinstance(self.nodes[int(c[1:])], ir.Terminal) for c in kids)
        return ir.AndNode(id=node_id, label=" ".join([m.name.key, *shown]), task=task, method=m.name.key,
                          children=kids, order=order, pre=pre, pre_not=pre_not, subtask=subtask,
                          source=_source(m.span))

    def terminal(self, node_id: str, key: Key) -> ir.Terminal:
        a = self.sym.actions[key[0]]
        env = {p.name.key: v for p, v in zip(a.params, key[1], strict=True)}
        lits = literals(a.precondition, env, self.sym)
        eff = effect_literals(a.effect, env, self.sym)
        pre, pre_not = (lits[0], lits[1]) if lits is not None else ([], [])
        if lits is None:
            self.unsupported(a.name.key, f"the precondition of action '{a.name.text}' is not a conjunction of "
                             "literals; the AoG cannot represent it", a.precondition.span if a.precondition else a.span)
        if eff is None:
            self.unsupported(a.name.key + "/effect", f"the effect of action '{a.name.text}' is conditional; the AoG "
                             "cannot represent it", a.effect.span if a.effect else a.span)
        add, delete = eff if eff is not None else ([], [])
        return ir.Terminal(id=node_id, label=_label(key), action=key[0], args=list(key[1]), agents=[AGENT_NAME],
                           duration={AGENT_NAME: DURATION}, station=None, pre=_unique(pre), pre_not=_unique(pre_not),
                           add=_unique(add), delete=_unique(delete), source=_source(a.span))

    def unsupported(self, key: str, message: str, span: object) -> None:
        if key not in self.reported:
            self.reported.add(key)
            self.diags.error(Kind.UNSUPPORTED, message, span)  # type: ignore[arg-type]


def _unique(xs: list[str]) -> list[str]:
    return list(dict.fromkeys(xs))


def _label(key: Key) -> str:
    return " ".join([key[0], *key[1]])


def _order(ordered: bool, children: list[str | None], pairs: list[tuple[int, int]]) -> list[tuple[str, str]]:
    """Ordering pairs among the children that are nodes (a back-edge child drops out, order bridged)."""
    n = len(children)
    if ordered:
        pairs = [(i, i + 1) for i in range(n - 1)]
    after = {i: set() for i in range(n)}  # type: dict[int, set[int]]
    for a, b in pairs:
        after[a].add(b)
    closure = {i: _reach(after, i) for i in range(n)}
    keep = [i for i in range(n) if children[i] is not None]
    out: list[tuple[str, str]] = []
    for a in keep:
        for b in keep:
            if b in closure[a] and not any(c in closure[a] and b in closure[c] for c in keep if c not in (a, b)):
                out.append((children[a], children[b]))  # type: ignore[arg-type]
    return list(dict.fromkeys(out))


def _reach(after: dict[int, set[int]], i: int) -> set[int]:
    seen: set[int] = set()
    todo = list(after[i])
    while todo:
        j = todo.pop()
        if j not in seen:
            seen.add(j)
            todo.extend(after[j])
    return seen


def _probabilities(insts: list[MethodInstance]) -> list[float]:
    """HDDL has no probabilities: uniform over the methods, each share split over its bindings."""
    counts: dict[str, int] = {}
    for mi in insts:
        counts[mi.method.name.key] = counts.get(mi.method.name.key, 0) + 1
    raw = [1.0 / len(counts) / counts[mi.method.name.key] for mi in insts]
    total = sum(raw)
    return [r / total for r in raw]


def lower(sym: Symbols, problem: M.Problem, g: Grounding, init: list[str], diags: Diagnostics) -> ir.AoG:
    lw = _Lowerer(sym, g, diags)
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 50_000))
    try:
        root_id, slot = lw.new()
        children = [lw.use(k, root_id) if (k in g.actions or k in g.methods) else None for k in g.root]
    finally:
        sys.setrecursionlimit(old)
    for k, c in zip(g.root, children, strict=True):
        if c is None and k not in g.actions and k not in g.methods:
            span = next((st.span for st in g.root_network.subtasks
                         if (st.call.name.key, tuple(a.key for a in st.call.args)) == k), problem.name.span)
            diags.error(Kind.NO_METHOD, f"no decomposition of ({_label(k)}) reaches primitive actions", span)
    net = g.root_network
    index = {st.id.key: i for i, st in enumerate(net.subtasks) if st.id is not None}
    pairs = [(index[o.before.key], index[o.after.key]) for o in net.ordering
             if o.before.key in index and o.after.key in index]
    kids = [c for c in children if c is not None]
    lw.nodes[slot] = ir.AndNode(id=root_id, label=problem.name.key, children=kids,
                                order=_order(net.ordered, children, pairs),
                                subtask=bool(kids) and all(isinstance(lw.nodes[int(c[1:])], ir.Terminal) for c in kids),
                                source=_source(net.span))
    goal_pos: list[str] = []
    goal_neg: list[str] = []
    if problem.goal is not None:
        lits = literals(problem.goal, {}, sym)
        if lits is None:
            diags.error(Kind.UNSUPPORTED, "the goal is not a conjunction of literals; the AoG cannot represent it",
                        problem.goal.span)
        else:
            goal_pos, goal_neg = lits[0], lits[1]
    nodes = [n for n in lw.nodes if n is not None]
    fluents = set(init) | set(goal_pos) | set(goal_neg)
    for n in nodes:
        if isinstance(n, ir.Terminal):
            fluents.update(n.pre, n.pre_not, n.add, n.delete)
        elif isinstance(n, ir.AndNode):
            fluents.update(n.pre, n.pre_not)
    types = {t: (sorted(p)[0] if p else None) for t, p in sorted(sym.parents.items())}
    return ir.AoG(name=problem.name.key, domain=sym.domain.name.key, root=root_id, nodes=nodes,
                  back_edges=lw.back_edges, types=types, objects=dict(sorted(sym.objects.items())),
                  fluents=sorted(fluents), init=init, goal=goal_pos, goal_not=goal_neg,
                  agents=[ir.Agent(name=AGENT_NAME, speed=1.0, start=(0, 0))],
                  layout=ir.Layout(rows=[], stations=[], distances={}))
