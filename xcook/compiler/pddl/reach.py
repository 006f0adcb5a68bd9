"""The delete-relaxed reachable ground atoms of an HDDL problem.

An atom is *reachable* when it holds initially or an action the grounding reaches adds it (deletes
ignored). The set is indexed for joins (the values at one argument position given the values at others).
While the grounder grows it, every question that got "no" is remembered with who asked (a task or an
action instance); an atom that would have changed the answer wakes the asker, who asks again.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable

Args = tuple[str, ...]
Atom = tuple[str, Args]
Positions = tuple[int, ...]


class Reachable:
    def __init__(self, atoms: Iterable[Atom]) -> None:
        self.atoms: set[Atom] = set()
        self.by_pred: dict[str, set[Args]] = {}
        # pred -> (bound positions, free position) -> bound values -> values at the free position
        self._indexes: dict[str, dict[tuple[Positions, int], dict[Args, set[str]]]] = {}
        self.asker: Hashable | None = None  # who is asking now; None: nobody waits for an answer to change
        self._asked: dict[str, dict[Positions, dict[Args, set[Hashable]]]] = {}
        self.woken: set[Hashable] = set()
        for pred, args in atoms:
            self.add(pred, args)

    def _ask(self, pred: str, positions: Positions, values: Args) -> None:
        if self.asker is not None:
            self._asked.setdefault(pred, {}).setdefault(positions, {}).setdefault(values, set()).add(self.asker)

    def has(self, pred: str, args: Args) -> bool:
        if (pred, args) in self.atoms:
            return True
        if self.asker is not None:
            self._ask(pred, tuple(range(len(args))), args)
        return False

    def _index(self, pred: str, positions: Positions, free: int) -> dict[Args, set[str]]:
        by_key = self._indexes.setdefault(pred, {})
        index = by_key.get((positions, free))
        if index is None:
            index = {}
            for args in self.by_pred.get(pred, ()):
                index.setdefault(tuple([args[i] for i in positions]), set()).add(args[free])
            by_key[(positions, free)] = index
        return index

    def values(self, pred: str, positions: Positions, bound: Args, free: int) -> set[str]:
        """The values at position ``free`` of the reachable ``pred`` atoms with ``bound`` at ``positions``."""
        self._ask(pred, positions, bound)
        return self._index(pred, positions, free).get(bound, _EMPTY)

    def fanout(self, pred: str, positions: Positions, free: int) -> float:
        """How many values :meth:`values` gives on average (over the bindings that have any)."""
        index = self._index(pred, positions, free)
        return sum(len(v) for v in index.values()) / len(index) if index else 0.0

    def add(self, pred: str, args: Args) -> None:
        if (pred, args) in self.atoms:
            return
        self.atoms.add((pred, args))
        self.by_pred.setdefault(pred, set()).add(args)
        for (positions, free), index in self._indexes.get(pred, {}).items():
            index.setdefault(tuple([args[i] for i in positions]), set()).add(args[free])
        for positions, asked in self._asked.get(pred, {}).items():
            askers = asked.pop(tuple([args[i] for i in positions]), None)
            if askers:
                self.woken |= askers

    def take_woken(self) -> set[Hashable]:
        got, self.woken = self.woken, set()
        return got


def closure(init: Iterable[Atom], actions: Iterable[tuple[list[Atom], list[Atom]]]) -> set[Atom]:
    """The atoms reachable from ``init`` with these (preconditions, adds) actions, deletes ignored."""
    have = set(init)
    waiting: dict[Atom, list[int]] = {}
    missing: list[int] = []
    adds: list[list[Atom]] = []
    ready: list[int] = []
    for i, (pre, add) in enumerate(actions):
        adds.append(add)
        need = {p for p in pre if p not in have}
        missing.append(len(need))
        for p in need:
            waiting.setdefault(p, []).append(i)
        if not need:
            ready.append(i)
    while ready:
        for a in adds[ready.pop()]:
            if a not in have:
                have.add(a)
                for j in waiting.pop(a, ()):
                    missing[j] -= 1
                    if missing[j] == 0:
                        ready.append(j)
    return have


_EMPTY: set[str] = set()
