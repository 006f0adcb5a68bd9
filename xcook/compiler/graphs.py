"""Cycles in small directed graphs (orderings, task uses), without networkx's import cost at start-up.

A graph is a list of edges ``(a, b)``; nodes are visited in the order they first appear, neighbours in edge
order, so results are deterministic (and match ``networkx.find_cycle`` on the same edges).
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from typing import TypeVar

N = TypeVar("N", bound=Hashable)


def _adjacency(edges: Iterable[tuple[N, N]]) -> dict[N, list[N]]:
    succ: dict[N, list[N]] = {}
    for a, b in edges:
        succ.setdefault(a, [])
        succ.setdefault(b, [])
        if b not in succ[a]:
            succ[a].append(b)
    return succ


def find_cycle(edges: Iterable[tuple[N, N]]) -> list[tuple[N, N]] | None:
    """The edges of the first cycle a depth-first search meets, starting where the cycle closes; None if acyclic."""
    succ = _adjacency(edges)
    done: set[N] = set()
    for root in succ:
        if root in done:
            continue
        path = [root]
        on_path = {root}
        stack = [iter(succ[root])]
        while stack:
            nxt = next(stack[-1], None)
            if nxt is None:
                stack.pop()
                done.add(path[-1])
                on_path.discard(path.pop())
            elif nxt in on_path:
                start = path.index(nxt)
                loop = path[start:]
                return list(zip(loop, loop[1:] + [nxt], strict=True))
            elif nxt not in done:
                path.append(nxt)
                on_path.add(nxt)
                stack.append(iter(succ[nxt]))
    return None


def on_cycles(edges: Iterable[tuple[N, N]]) -> set[N]:
    """The nodes that lie on some cycle: strongly connected components of two or more nodes, and self-loops."""
    succ = _adjacency(edges)
    index: dict[N, int] = {}
    low: dict[N, int] = {}
    comp_stack: list[N] = []
    on_stack: set[N] = set()
    found: set[N] = set()
    for root in succ:
        if root in index:
            continue
        work: list[tuple[N, int]] = [(root, 0)]
        while work:
            node, i = work.pop()
            if i == 0:
                index[node] = low[node] = len(index)
                comp_stack.append(node)
                on_stack.add(node)
            children = succ[node]
            if i > 0:
                low[node] = min(low[node], low[children[i - 1]])
            while i < len(children) and children[i] in index:
                if children[i] in on_stack:
                    low[node] = min(low[node], index[children[i]])
                i += 1
            if i < len(children):
                work.append((node, i + 1))
                work.append((children[i], 0))
                continue
            if low[node] == index[node]:
                comp = []
                while True:
                    member = comp_stack.pop()
                    on_stack.discard(member)
                    comp.append(member)
                    if member == node:
                        break
                if len(comp) > 1 or node in succ[node]:
                    found.update(comp)
    return found
