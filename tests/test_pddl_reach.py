"""Relaxed-reachability pruning keeps every executable decomposition.

The reference is an independent brute-force total-order HTN search (below): it binds every method
parameter to every object of its type, checks method and action preconditions in the real state, and
applies real effects. The union of the method and action instances of every solution it finds (within a
bound on plan length) must be in the compiled AoG; and the AoG with pruning is contained in the AoG
without it (``ground.REACHABILITY = False``).
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.test_pddl_compile import DEAD, DEAD_PROBLEM, ROUTE, check_aog
from xcook.compiler import ir
from xcook.compiler.pddl import compile_hddl, load
from xcook.compiler.pddl import ground as G
from xcook.compiler.pddl import model as M
from xcook.compiler.pddl.check import Symbols
from xcook.compiler.pddl.pipeline import initial_state
from xcook.compiler.pddl.semantics import effects, holds

State = frozenset[str]
Task = tuple[str, tuple[str, ...]]


class Search:
    """All solutions of a total-order HTN problem with at most ``steps`` actions, by brute force."""

    def __init__(self, sym: Symbols, steps: int) -> None:
        self.sym, self.steps = sym, steps
        self.memo: dict[tuple[State, tuple[Task, ...], int], frozenset[str] | None] = {}

    def bindings(self, m: M.Method, args: tuple[str, ...]) -> Iterator[dict[str, str]]:
        assert m.task is not None
        env: dict[str, str] = {}
        for term, value in zip(m.task.args, args, strict=True):
            if not term.is_variable:
                if term.key != value:
                    return
            elif env.setdefault(term.key, value) != value:
                return
        free = [p for p in m.params if p.name.key not in env]
        for values in itertools.product(*(sorted(self.sym.objects_of(p.type_keys)) for p in free)):
            yield {**env, **{p.name.key: v for p, v in zip(free, values, strict=True)}}

    def solve(self, state: State, tasks: tuple[Task, ...], budget: int) -> frozenset[str] | None:
        """The labels of every method and action instance of some solution from here, or None."""
        if not tasks:
            return frozenset()
        if sum(t[0] in self.sym.actions for t in tasks) > budget or len(tasks) > 4 * self.steps:
            return None  # more actions pending than may still run (bounds recursion such as get-to)
        key = (state, tasks, budget)
        if key in self.memo:
            return self.memo[key]
        self.memo[key] = None  # a decomposition that reaches itself without acting: no solution that way
        (name, args), rest = tasks[0], tasks[1:]
        found: set[str] = set()
        ok = False
        if name in self.sym.actions:
            a = self.sym.actions[name]
            env = {p.name.key: v for p, v in zip(a.params, args, strict=True)}
            if budget > 0 and holds(a.precondition, state, env, self.sym):
                adds: set[str] = set()
                dels: set[str] = set()
                effects(a.effect, state, env, self.sym, adds, dels)
                got = self.solve(frozenset((state - dels) | adds), rest, budget - 1)
                if got is not None:
                    ok = True
                    found |= got | {" ".join([name, *args])}
        else:
            for m in self.sym.methods.get(name, []):
                for env in self.bindings(m, args):
                    if not holds(m.precondition, state, env, self.sym) or \
                            not holds(m.network.constraints, state, env, self.sym):
                        continue
                    subtasks = tuple((st.call.name.key, tuple(env.get(t.key, t.key) for t in st.call.args))
                                     for st in linear(m.network))
                    got = self.solve(state, subtasks + rest, budget)
                    if got is not None:
                        ok = True
                        found |= got | {" ".join([m.name.key, *(env[p.name.key] for p in m.params)])}
        result = frozenset(found) if ok else None
        self.memo[key] = result
        return result


def linear(net: M.Network) -> list[M.Subtask]:
    """The subtasks in their total order (the search handles totally ordered networks only)."""
    if net.ordered or len(net.subtasks) <= 1:
        return list(net.subtasks)
    before = {(o.before.key, o.after.key) for o in net.ordering}
    left, out = list(net.subtasks), []
    while left:
        ready = [st for st in left if not any((o.id.key, st.id.key) in before for o in left if o is not st)]
        assert len(ready) == 1, "total-order networks only"
        out.append(ready[0])
        left.remove(ready[0])
    return out


def solution_labels(domain: str, problem: str, steps: int) -> frozenset[str]:
    checked = load(domain, problem)
    assert checked.problem is not None and checked.problem.htn is not None
    root = tuple((st.call.name.key, tuple(a.key for a in st.call.args)) for st in checked.problem.htn.subtasks)
    sys.setrecursionlimit(max(sys.getrecursionlimit(), 20_000))
    got = Search(checked.symbols, steps).solve(frozenset(initial_state(checked.problem)), root, steps)
    assert got is not None, "the brute-force search found no solution; raise the step bound"
    return got


def aog_labels(aog: ir.AoG) -> set[str]:
    return {n.label for n in aog.nodes if isinstance(n, ir.AndNode | ir.Terminal)}


def unpruned(domain: str, problem: str) -> ir.AoG:
    old = G.REACHABILITY
    try:
        G.REACHABILITY = False
        return compile_hddl(domain, problem).aog
    finally:
        G.REACHABILITY = old


def assert_sound(domain: str, problem: str, steps: int) -> ir.AoG:
    aog = compile_hddl(domain, problem).aog
    check_aog(aog)
    needed = solution_labels(domain, problem, steps)
    assert needed and needed <= aog_labels(aog), sorted(needed - aog_labels(aog))[:10]
    assert aog_labels(aog) <= aog_labels(unpruned(domain, problem))
    return aog


def test_route_keeps_what_a_sibling_makes_reachable() -> None:
    """(get-to c) needs (at b), which only (get-to b), the sibling before it, makes reachable."""
    aog = assert_sound(*ROUTE, steps=4)
    assert {"drive a b", "drive b c"} <= aog_labels(aog)


def test_dead_box_never_reaches_p3(tmp_path: Path) -> None:
    """b starts at p1 and is only ever dropped at p2: (at b p3) is unreachable, so 'via b p2 p3'
    (pick b at p3) is pruned although `at` is a fluent; the unpruned AoG keeps it."""
    (tmp_path / "d.hddl").write_text(DEAD)
    (tmp_path / "p.hddl").write_text(DEAD_PROBLEM.replace("(deliver b p3)", ""))
    d, p = str(tmp_path / "d.hddl"), str(tmp_path / "p.hddl")
    aog = assert_sound(d, p, steps=4)
    deliver = next(n for n in aog.nodes if n.label == "deliver b p2")
    assert isinstance(deliver, ir.OrNode)
    assert sorted(aog.node(c).label for c in deliver.children) == ["via b p2 p1", "via b p2 p2"]
    assert "via b p2 p3" in aog_labels(unpruned(d, p))


def test_reachable_atoms_wake_who_asked() -> None:
    from xcook.compiler.pddl.reach import Reachable, closure

    r = Reachable([("road", ("a", "b"))])
    r.asker = "t1"
    assert not r.has("at", ("b",)) and r.values("road", (0,), ("b",), 1) == set()
    r.asker = None
    r.add("at", ("c",))
    assert r.take_woken() == set()
    r.add("road", ("b", "c"))
    assert r.take_woken() == {"t1"} and r.values("road", (0,), ("b",), 1) == {"c"}
    r.add("road", ("b", "d"))
    assert r.take_woken() == set(), "woken once per question; t1 asks again when it re-runs"
    r.add("at", ("b",))
    assert r.take_woken() == {"t1"}
    assert closure([("at", ("a",))], [([("at", ("a",))], [("at", ("b",))]), ([("at", ("c",))], [("x", ())])]) == \
        {("at", ("a",)), ("at", ("b",))}


IPC = Path(__file__).parent / "corpus" / "hddl" / "ipc2020" / "total-order"
# (domain, problem, action bound): every solution up to the bound, 0.03-2.5 s each
SMALL_IPC = [("Depots", "p01.hddl", 30), ("Depots", "p02.hddl", 30), ("Depots", "p03.hddl", 50),
             ("Transport", "pfile01.hddl", 8)]


@pytest.mark.corpus
@pytest.mark.parametrize("domain,problem,steps", SMALL_IPC, ids=[f"{d}/{p}" for d, p, _ in SMALL_IPC])
def test_ipc_solutions_stay_in_the_aog(domain: str, problem: str, steps: int) -> None:
    assert_sound(str(IPC / domain / "domain.hddl"), str(IPC / domain / problem), steps)
