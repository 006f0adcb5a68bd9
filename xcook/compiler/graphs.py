"""Cycles and orders in small directed graphs (orderings, task uses, the AoG's steps), without networkx's
import cost (~0.1 s) at start-up: ``xcook check`` imports none of it.

A graph is a list of edges ``(a, b)``; nodes are visited in the order they first appear, neighbours in edge
order, so results are deterministic (and match ``networkx.find_cycle`` on the same edges).
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from typing import TypeVar

N = TypeVar("N", bound=Hashable)


def successors(edges: Iterable[tuple[N, N]]) -> dict[N, list[N]]:
    """Each node's successors (every node a key, in first-appearance order; parallel edges once)."""
    succ: dict[N, dict[N, None]] = {}
    for a, b in edges:
        succ.setdefault(a, {})[b] = None
        succ.setdefault(b, {})
    return {n: list(targets) for n, targets in succ.items()}


def find_cycle(edges: Iterable[tuple[N, N]]) -> list[tuple[N, N]] | None:
    """The edges of the first cycle a depth-first search meets, starting where the cycle closes; None if acyclic."""
    succ = successors(edges)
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
    succ = successors(edges)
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


def topological_order(edges: Iterable[tuple[N, N]]) -> list[N] | None:
    """Every node, each before its successors (Kahn's algorithm, ties in first-appearance order); None when
    the graph has a cycle."""
    succ = successors(edges)
    indegree = dict.fromkeys(succ, 0)
    for targets in succ.values():
        for b in targets:
            indegree[b] += 1
    ready = [n for n, d in indegree.items() if d == 0]
    order: list[N] = []
    while ready:
        n = ready.pop()
        order.append(n)
        for b in succ[n]:
            indegree[b] -= 1
            if indegree[b] == 0:
                ready.append(b)
    return order if len(order) == len(succ) else None
