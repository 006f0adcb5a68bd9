"""A plan for an HDDL problem: depth-first progression search over its grounding, in the IPC 2020 format.

The joint planners (dp, cpsat) need a finite tree of sub-tasks; IPC problems share task instances and
recurse (Transport's ``get-to``), so for those ``xcook plan`` searches the ground task decomposition
graph instead (``xcook.compiler.pddl.ground``): the first task of the agenda is an action (applied when
its precondition holds in the state) or a compound task (replaced by the subtasks of one of its method
instances whose precondition holds, in the method's order - for a partial order, the order in which the
subtasks are written, when it is consistent with the ordering). Methods are tried in the domain's order.
Two prunings: a compound task met again in the same state below its own expansion (a loop that makes no
progress, e.g. left recursion), and an agenda already shown to fail in that state.

The search is complete for totally ordered problems up to those prunings' interplay (a failure found
below a loop-pruned branch is not remembered) and incomplete for partial-order ones (one linearisation
per method). The plan is returned in the IPC format and checked by the independent plan validator
(``xcook.compiler.pddl.plan``) before it is reported valid.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import networkx as nx

from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols
from xcook.compiler.pddl.ground import Grounding, Key, MethodInstance
from xcook.compiler.pddl.semantics import effect_literals, effects, holds, literals


@dataclass
class HtnPlan:
    steps: list[Key]  # the actions, in order
    text: str  # the IPC 2020 plan
    nodes: int  # search nodes expanded
    seconds: float


class _Budget(Exception):
    pass


# an agenda is a linked list: (key, node id, rest, signature), the signature being (key, rest signature)
_Agenda = tuple[Key, int, "_Agenda | None", tuple[object, ...]] | None


def _sig(a: _Agenda) -> tuple[object, ...]:
    return () if a is None else a[3]


def _cons(key: Key, nid: int, rest: _Agenda) -> _Agenda:
    return (key, nid, rest, (key, _sig(rest)))


def _linear(net: M.Network) -> list[int]:
    """The subtasks' positions in the order they are tried: as written, moved only as the ordering needs."""
    n = len(net.subtasks)
    if net.ordered or n <= 1:
        return list(range(n))
    index = {st.id.key: i for i, st in enumerate(net.subtasks) if st.id is not None}
    before: dict[int, set[int]] = {i: set() for i in range(n)}
    for o in net.ordering:
        if o.before.key in index and o.after.key in index:
            before[index[o.after.key]].add(index[o.before.key])
    out: list[int] = []
    left = list(range(n))
    while left:
        i = next((j for j in left if before[j] <= set(out)), left[0])  # a cycle is reported by `check`
        out.append(i)
        left.remove(i)
    return out


class _Search:
    def __init__(self, sym: Symbols, g: Grounding, deadline: float) -> None:
        self.sym, self.g, self.deadline = sym, g, deadline
        self.nodes = 0
        self.next_id = 0
        self.steps: list[tuple[int, Key]] = []
        self.decompositions: list[tuple[int, Key, str, list[int]]] = []
        self.active: set[tuple[Key, frozenset[str]]] = set()
        self.dead: set[tuple[frozenset[str], tuple[object, ...]]] = set()
        self.effects_cache: dict[Key, tuple[frozenset[str], frozenset[str], frozenset[str], frozenset[str]] | None] = {}
        self.changed: dict[Key, frozenset[str] | None] = {}
        self.graph: nx.DiGraph | None = None

    def fresh(self) -> int:
        self.next_id += 1
        return self.next_id - 1

    def env(self, key: Key) -> dict[str, str]:
        a = self.sym.actions[key[0]]
        return {p.name.key: v for p, v in zip(a.params, key[1], strict=True)}

    def apply(self, key: Key, state: frozenset[str]) -> frozenset[str] | None:
        lits = self.literals(key)
        if lits is not None:  # a conjunctive precondition and unconditional effects: set operations
            pos, neg, adds, dels = lits
            if pos <= state and state.isdisjoint(neg):
                return (state - dels) | adds
            return None
        a = self.sym.actions[key[0]]
        env = self.env(key)
        if not holds(a.precondition, state, env, self.sym):
            return None
        added: set[str] = set()
        deleted: set[str] = set()
        effects(a.effect, state, env, self.sym, added, deleted)
        return frozenset((state - deleted) | added)

    def applicable(self, mi: MethodInstance, state: frozenset[str]) -> bool:
        m = mi.method
        if not (holds(m.precondition, state, mi.env, self.sym) and holds(m.network.constraints, state, mi.env,
                                                                          self.sym)):
            return False
        return self.early(mi, state)

    def literals(self, key: Key) -> tuple[frozenset[str], frozenset[str], frozenset[str], frozenset[str]] | None:
        """An action's conjunctive precondition (positive, negative) and its unconditional (adds, deletes);
        None when it has other formulas."""
        if key not in self.effects_cache:
            a = self.sym.actions[key[0]]
            env = self.env(key)
            pre = literals(a.precondition, env, self.sym)
            eff = effect_literals(a.effect, env, self.sym)
            self.effects_cache[key] = None if pre is None or eff is None or not pre[2] else \
                (frozenset(pre[0]), frozenset(pre[1]), frozenset(eff[0]), frozenset(eff[1]))
        return self.effects_cache[key]

    def changes(self, key: Key) -> frozenset[str] | None:
        """Every atom the actions below a task instance may change (None: unknown); computed for the task
        and what lies below it only, over the strongly connected components (recursion), children first."""
        if key[0] in self.sym.actions:
            lits = self.literals(key)
            return None if lits is None else lits[2] | lits[3]
        if key not in self.changed:
            if self.graph is None:
                self.graph = nx.DiGraph()
                for k, insts in self.g.methods.items():
                    self.graph.add_node(k)
                    self.graph.add_edges_from((k, c) for mi in insts for c in mi.children
                                              if c[0] not in self.sym.actions)
            below = self.graph.subgraph((nx.descendants(self.graph, key) | {key}) - self.changed.keys())
            dag = nx.condensation(below)
            for scc in reversed(list(nx.topological_sort(dag))):
                members = dag.nodes[scc]["members"]
                atoms: set[str] = set()
                known = True
                for c in {c for k in members for mi in self.g.methods.get(k, []) for c in mi.children} - members:
                    ch = self.changes(c) if c[0] in self.sym.actions else self.changed[c]
                    if ch is None:
                        known = False
                        break
                    atoms |= ch
                for k in members:
                    self.changed[k] = frozenset(atoms) if known else None
        return self.changed[key]

    def early(self, mi: MethodInstance, state: frozenset[str]) -> bool:
        """A primitive subtask's precondition literals that nothing before it can change must hold now
        (in Transport: the package must already be where the truck will load it)."""
        changed: set[str] = set()
        for i in _linear(mi.method.network):
            c = mi.children[i]
            if c[0] in self.sym.actions:
                lits = self.literals(c)
                if lits is None:
                    return True
                pos, neg, _, _ = lits
                if any(x not in state and x not in changed for x in pos) or \
                        any(x in state and x not in changed for x in neg):
                    return False
            ch = self.changes(c)
            if ch is None:
                return True
            changed |= ch
        return True

    def run(self, state: frozenset[str], agenda: _Agenda) -> tuple[bool, bool]:
        """(found, clean): clean when no loop pruning decided the failure (so it may be remembered)."""
        self.nodes += 1
        if self.nodes % 4096 == 0 and time.perf_counter() > self.deadline:
            raise _Budget
        if agenda is None:
            return True, True
        sig = (state, agenda[3])
        if sig in self.dead:
            return False, True
        key, nid, rest, _ = agenda
        clean = True
        if key[0] in self.sym.actions:
            after = self.apply(key, state)
            if after is not None:
                self.steps.append((nid, key))
                found, clean = self.run(after, rest)
                if found:
                    return True, True
                self.steps.pop()
        else:
            here = (key, state)
            if here in self.active:
                return False, False
            self.active.add(here)
            for mi in self.g.methods.get(key, []):
                if not self.applicable(mi, state):
                    continue
                ids = [self.fresh() for _ in mi.children]
                order = _linear(mi.method.network)
                new = rest
                for i in reversed(order):
                    new = _cons(mi.children[i], ids[i], new)
                self.decompositions.append((nid, key, mi.method.name.text, [ids[i] for i in order]))
                found, ok = self.run(state, new)
                if found:
                    self.active.discard(here)
                    return True, True
                clean = clean and ok
                self.decompositions.pop()
            self.active.discard(here)
        if clean:
            self.dead.add(sig)
        return False, clean


def search(sym: Symbols, g: Grounding, init: set[str], time_limit: float = 60.0) -> HtnPlan | None:
    """A plan for the grounded problem, or None when the search space is exhausted without one; raises
    :class:`TimeoutError` after ``time_limit`` seconds."""
    t0 = time.perf_counter()
    s = _Search(sym, g, t0 + time_limit)
    root_ids = [s.fresh() for _ in g.root]
    order = _linear(g.root_network)
    agenda: _Agenda = None
    for i in reversed(order):
        agenda = _cons(g.root[i], root_ids[i], agenda)
    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 1_000_000))
    try:
        found, _ = s.run(frozenset(init), agenda)
    except _Budget:
        raise TimeoutError(f"no plan found within {time_limit:g} s ({s.nodes} search nodes)") from None
    finally:
        sys.setrecursionlimit(old)
    if not found:
        return None
    return HtnPlan([k for _, k in s.steps], _ipc_text(s, [root_ids[i] for i in order]), s.nodes,
                   time.perf_counter() - t0)


def _spelled(sym: Symbols, name: str, args: tuple[str, ...]) -> str:
    return " ".join([name, *(sym.spelling.get(a, a) for a in args)])


def _ipc_text(s: _Search, root: list[int]) -> str:
    sym = s.sym
    lines = ["==>"]
    lines += [f"{nid} {_spelled(sym, sym.actions[k[0]].name.text, k[1])}" for nid, k in s.steps]
    lines.append("root " + " ".join(map(str, root)))
    for nid, key, method, kids in s.decompositions:
        lines.append(f"{nid} {_spelled(sym, sym.tasks[key[0]].name.text, key[1])} -> {method} "
                     + " ".join(map(str, kids)))
    lines.append("<==")
    return "\n".join(lines) + "\n"
