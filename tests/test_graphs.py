"""The graph helpers of the spec checker agree with networkx on random graphs."""

from __future__ import annotations

import random

import networkx as nx

from xcook.compiler.graphs import find_cycle, on_cycles, topological_order


def test_find_cycle_and_on_cycles_match_networkx() -> None:
    rng = random.Random(7)
    cyclic = 0
    for _ in range(2000):
        n = rng.randint(1, 8)
        edges = [(f"t{rng.randrange(n)}", f"t{rng.randrange(n)}") for _ in range(rng.randint(0, 14))]
        g = nx.DiGraph(edges)
        try:
            expected: list[tuple[str, str]] | None = [(a, b) for a, b in nx.find_cycle(g)]
        except nx.NetworkXNoCycle:
            expected = None
        assert find_cycle(edges) == expected, edges
        assert on_cycles(edges) == {t for comp in nx.strongly_connected_components(g) for t in comp
                                    if len(comp) > 1 or g.has_edge(t, t)}, edges
        cyclic += expected is not None
        order = topological_order(edges)
        if expected is None:
            assert order is not None and sorted(order) == sorted(g.nodes)
            position = {n: i for i, n in enumerate(order)}
            assert all(position[a] < position[b] for a, b in edges)
        else:
            assert order is None
    assert 200 < cyclic < 1900  # both kinds of graph were tried


def test_a_long_chain_does_not_hit_the_recursion_limit() -> None:
    chain = [(i, i + 1) for i in range(20000)]
    assert find_cycle(chain) is None and on_cycles(chain) == set() and topological_order(chain) == list(range(20001))
    assert on_cycles([*chain, (20000, 0)]) == set(range(20001))
