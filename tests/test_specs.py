"""Corpus test over specs/: every spec compiles, IR invariants hold, fmt -> parse is the identity."""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.compiler import compile_file, compile_spec, ir, load_spec
from xcook.compiler.emit import aog_json, load_aog
from xcook.compiler.fmt import fmt_spec
from xcook.compiler.parse import parse_spec

SPECS = Path(__file__).resolve().parent.parent / "specs"
ALL = sorted(p for p in SPECS.iterdir() if p.suffix in (".xcook", ".yaml"))


def test_specs_are_shipped() -> None:
    names = {p.name for p in ALL}
    assert {"salad.xcook", "salad.yaml", "apple_juice.xcook"} <= names


@pytest.mark.parametrize("path", ALL, ids=[p.name for p in ALL])
def test_spec_compiles_with_invariants(path: Path) -> None:
    result = compile_file(path)
    aog = result.aog
    assert result.warnings == []
    assert isinstance(aog.node(aog.root), ir.AndNode)
    declared = set(aog.fluents)
    ids = {n.id for n in aog.nodes}
    assert len(ids) == len(aog.nodes)
    for n in aog.nodes:
        if isinstance(n, ir.OrNode):
            assert len(n.children) >= 2
            assert abs(sum(n.probabilities) - 1.0) < 1e-9
            assert all(0.0 <= p <= 1.0 for p in n.probabilities)
        if isinstance(n, ir.Terminal):
            assert n.agents, n.label
            assert set(n.duration) == set(n.agents)
            assert all(d > 0 for d in n.duration.values())
            for a in [*n.pre, *n.pre_not, *n.add, *n.delete]:
                for agent in n.agents:
                    assert ir.bind_agent(a, agent) in declared
        if isinstance(n, ir.AndNode | ir.OrNode):
            assert set(n.children) <= ids
    assert set(aog.init) <= declared and set(aog.goal) <= declared
    # every node is reachable from the root through child edges
    g = aog.graph()
    child_edges = [(a, b) for a, b, d in g.edges(data=True) if d["kind"] == "child"]
    import networkx as nx

    tree = nx.DiGraph(child_edges)
    tree.add_node(aog.root)
    assert nx.descendants(tree, aog.root) | {aog.root} == ids


@pytest.mark.parametrize("path", ALL, ids=[p.name for p in ALL])
def test_fmt_then_parse_is_the_identity(path: Path) -> None:
    spec = load_spec(path)
    text = fmt_spec(spec)
    again = parse_spec(text, "formatted.xcook")
    assert aog_json(compile_spec(again).aog) == aog_json(compile_spec(spec).aog)
    assert fmt_spec(again) == text  # the canonical form is a fixpoint
    if path.suffix == ".xcook":  # with the comments kept: the same IR, and a fixpoint too
        source = path.read_text()
        kept = fmt_spec(spec, source)
        assert aog_json(compile_spec(parse_spec(kept, "kept.xcook")).aog) == aog_json(compile_spec(spec).aog)
        assert fmt_spec(parse_spec(kept, "kept.xcook"), kept) == kept


def test_salad_yaml_and_xcook_give_byte_identical_json() -> None:
    a = aog_json(compile_file(SPECS / "salad.xcook").aog)
    b = aog_json(compile_file(SPECS / "salad.yaml").aog)
    assert a == b


def test_json_round_trips_and_spans_are_optional() -> None:
    aog = compile_file(SPECS / "apple_juice.xcook").aog
    text = aog_json(aog)
    assert '"source"' not in text
    assert load_aog(text) == aog.model_copy(update={"nodes": [n.model_copy(update={"source": None})
                                                               for n in aog.nodes]})
    with_spans = aog_json(aog, with_spans=True)
    assert '"line"' in with_spans and load_aog(with_spans) == aog


def test_salad_has_the_papers_or_node() -> None:
    aog = compile_file(SPECS / "salad.xcook").aog
    ors = [n for n in aog.nodes if isinstance(n, ir.OrNode)]
    assert [o.task for o in ors] == ["fetch-plate"]
    (fetch,) = ors
    assert fetch.probabilities == [0.6, 0.4]
    performers = [{a for c in aog.node(m).children for a in aog.node(c).agents} for m in fetch.children]  # type: ignore[union-attr]
    assert performers == [{"human"}, {"robot"}]


def test_apple_juice_separate_workspaces() -> None:
    aog = compile_file(SPECS / "apple_juice.xcook").aog
    human, robot = aog.layout.distances["human"], aog.layout.distances["robot"]
    assert "board" in human["@start"] and "board" not in robot["@start"]
    assert "juicer" in robot["@start"] and "juicer" not in human["@start"]
    assert "table" in human["@start"] and "table" in robot["@start"]
    by_action = {t.action: set(t.agents) for t in aog.terminals()}
    assert by_action["slice"] == {"human"} and by_action["run-juicer"] == {"robot"}
    assert sum(1 for n in aog.nodes if isinstance(n, ir.AndNode) and n.subtask) == 14  # 2 x (3+3+1)
