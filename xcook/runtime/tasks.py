"""The runtime's view of an AoG: sub-tasks, their atomic actions in order, who may do them, and
what must be complete before each can start.

A sub-task is an And node marked ``subtask`` (an And node right above the actions). Its
terminals run in the order of the node's temporal relation, by one agent (the method's ``?a``).
Readiness follows the AoG's temporal order: a sub-task is ready when every node that must come
before it or before one of its ancestors is complete (an Or node is complete when one of its
alternatives is). Alternatives of an Or node exclude each other: once one has started, the others
are dead.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import networkx as nx

from xcook.compiler import ir

AVAILABLE_MEMO = 1024  # answers of TaskModel.available remembered (forgotten all at once beyond)


@dataclass(frozen=True)
class SubTask:
    id: str
    label: str
    terminals: tuple[str, ...]
    agents: frozenset[str]
    choices: tuple[tuple[str, str], ...] = ()  # (or node, chosen child) on the path from the root


@dataclass
class TaskModel:
    """Sub-tasks of an AoG with their precedence, built once per AoG."""

    aog: ir.AoG
    subtasks: dict[str, SubTask] = field(default_factory=dict)
    parent: dict[str, str] = field(default_factory=dict)
    before: dict[str, list[str]] = field(default_factory=dict)  # node -> siblings that precede it
    subtask_of: dict[str, str] = field(default_factory=dict)  # terminal -> sub-task
    _available: dict[tuple[str, frozenset[str], frozenset[str], frozenset[str] | None], list[str]] = field(
        default_factory=dict, repr=False, compare=False)  # see available()

    @cached_property
    def agents(self) -> list[str]:
        return [a.name for a in self.aog.agents]

    def terminal(self, tid: str) -> ir.Terminal:
        node = self.aog.node(tid)
        assert isinstance(node, ir.Terminal)
        return node

    def ancestors(self, node_id: str) -> list[str]:
        out = []
        while node_id in self.parent:
            node_id = self.parent[node_id]
            out.append(node_id)
        return out

    # -- state queries -----------------------------------------------------------------------

    def complete(self, node_id: str, done: set[str] | frozenset[str]) -> bool:
        node = self.aog.node(node_id)
        if isinstance(node, ir.Terminal):
            return node_id in done
        if isinstance(node, ir.OrNode):
            return any(self.complete(c, done) for c in node.children)
        return all(self.complete(c, done) for c in node.children)

    def started(self, sid: str, done: set[str] | frozenset[str]) -> bool:
        return any(t in done for t in self.subtasks[sid].terminals)

    def finished(self, sid: str, done: set[str] | frozenset[str]) -> bool:
        return all(t in done for t in self.subtasks[sid].terminals)

    def next_terminal(self, sid: str, done: set[str] | frozenset[str]) -> str | None:
        for t in self.subtasks[sid].terminals:
            if t not in done:
                return t
        return None

    def dead(self, sid: str, begun: set[str] | frozenset[str]) -> bool:
        """Another alternative of one of this sub-task's Or choices has started (``begun``: the
        actions started so far, done or running)."""
        for or_id, child in self.subtasks[sid].choices:
            node = self.aog.node(or_id)
            assert isinstance(node, ir.OrNode)
            for other in node.children:
                if other != child and any(self.started(s, begun) for s in self.subtasks_under(other)):
                    return True
        return False

    def ready(self, sid: str, done: set[str] | frozenset[str]) -> bool:
        """Every node ordered before the sub-task (or before an ancestor) is complete."""
        for node in [sid, *self.ancestors(sid)]:
            for pred in self.before.get(node, []):
                if not self.complete(pred, done):
                    return False
        return True

    def available(self, agent: str, done: set[str] | frozenset[str], busy: set[str] | None = None,
                  begun: set[str] | frozenset[str] | None = None) -> list[str]:
        """Sub-tasks the agent could take up now: not finished, not dead, ready, not taken by another.
        ``begun``: the actions started so far (done or running; default ``done``). Asked several times
        a tick with the same sets: the answers are remembered by the sets' contents."""
        key = (agent, frozenset(done), frozenset(busy or ()), None if begun is None else frozenset(begun))
        hit = self._available.get(key)
        if hit is None:
            busy = busy or set()
            hit = [
                sid
                for sid, st in self.subtasks.items()
                if agent in st.agents
                and sid not in busy
                and not self.finished(sid, done)
                and not self.dead(sid, begun if begun is not None else done)
                and self.ready(sid, done)
            ]
            if len(self._available) >= AVAILABLE_MEMO:
                self._available.clear()
            self._available[key] = hit
        return list(hit)

    def remaining(self, done: set[str] | frozenset[str]) -> list[str]:
        return [s for s in self.subtasks if not self.finished(s, done) and not self.dead(s, done)]

    @cached_property
    def _under(self) -> dict[str, list[str]]:
        out: dict[str, list[str]] = {}
        for sid in self.subtasks:
            for node in [sid, *self.ancestors(sid)]:
                out.setdefault(node, []).append(sid)
        return out

    def subtasks_under(self, node_id: str) -> list[str]:
        return self._under.get(node_id, [])

    def target_station(self, sid: str, done: set[str] | frozenset[str]) -> str | None:
        """Where the sub-task's next action happens."""
        tid = self.next_terminal(sid, done)
        return None if tid is None else self.terminal(tid).station

    def order_roots(self) -> list[str]:
        """The orders of a multi-order task: the root's And children when it has several, else the root."""
        root = self.aog.node(self.aog.root)
        if isinstance(root, ir.AndNode) and len(root.children) > 1:
            return list(root.children)
        return [self.aog.root]


def _ordered_children(node: ir.AndNode) -> list[str]:
    g = nx.DiGraph()
    g.add_nodes_from(node.children)
    g.add_edges_from(node.order)
    index = {c: i for i, c in enumerate(node.children)}
    return list(nx.lexicographical_topological_sort(g, key=lambda c: index[c]))


def _terminals_below(aog: ir.AoG, node_id: str) -> list[str]:
    node = aog.node(node_id)
    if isinstance(node, ir.Terminal):
        return [node_id]
    if isinstance(node, ir.AndNode):
        return [t for c in _ordered_children(node) for t in _terminals_below(aog, c)]
    return [t for c in node.children for t in _terminals_below(aog, c)]


def build_task_model(aog: ir.AoG) -> TaskModel:
    model = TaskModel(aog=aog)
    for node in aog.nodes:
        if isinstance(node, ir.AndNode | ir.OrNode):
            for c in node.children:
                model.parent.setdefault(c, node.id)
        if isinstance(node, ir.AndNode):
            for a, b in node.order:
                model.before.setdefault(b, []).append(a)
    everyone = frozenset(a.name for a in aog.agents)
    for node in aog.nodes:
        if not (isinstance(node, ir.AndNode) and node.subtask):
            continue
        terms = _terminals_below(aog, node.id)
        agents = set(everyone)
        for t in terms:
            term = aog.node(t)
            assert isinstance(term, ir.Terminal)
            agents &= set(term.agents)
        choices: list[tuple[str, str]] = []
        child = node.id
        for anc in model.ancestors(node.id):
            if isinstance(aog.node(anc), ir.OrNode):
                choices.append((anc, child))
            child = anc
        model.subtasks[node.id] = SubTask(
            id=node.id, label=node.label, terminals=tuple(terms), agents=frozenset(agents),
            choices=tuple(reversed(choices)),
        )
        for t in terms:
            model.subtask_of[t] = node.id
    return model
