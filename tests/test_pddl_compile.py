"""HDDL -> STC-AoG: Or over methods, And per method with its ordering, terminals, recursion as back-edges."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.compiler import ir
from xcook.compiler.pddl import compile_hddl
from xcook.compiler.pipeline import compile_paths
from xcook.diagnostics import Kind, XcookError

DATA = Path(__file__).parent / "data" / "pddl"
ROUTE = (str(DATA / "route-domain.hddl"), str(DATA / "route-problem.hddl"))


def check_aog(aog: ir.AoG) -> None:
    """Structural invariants every compiled HDDL problem must satisfy."""
    ids = [n.id for n in aog.nodes]
    assert ids == [f"n{i}" for i in range(len(ids))] and aog.root == "n0"
    index = aog.index
    for n in aog.nodes:
        if isinstance(n, ir.OrNode):
            assert len(n.children) >= 2 and abs(sum(n.probabilities) - 1.0) < 1e-9
        if isinstance(n, ir.AndNode | ir.OrNode):
            assert all(c in index for c in n.children)
        if isinstance(n, ir.AndNode):
            assert all(a in n.children and b in n.children for a, b in n.order)
        if isinstance(n, ir.Terminal):
            assert n.agents == ["agent"] and n.duration == {"agent": 1.0} and n.station is None
    for node, ancestor in aog.back_edges:
        assert isinstance(index[node], ir.AndNode) and ancestor in index
    g = aog.graph()
    child_edges = [(a, b) for a, b, k in g.edges(data="kind") if k == "child"]
    import networkx as nx

    assert nx.is_directed_acyclic_graph(nx.DiGraph(child_edges))  # recursion only through back_edges


def test_recursive_route_compiles_with_back_edges() -> None:
    aog = compile_hddl(*ROUTE).aog
    check_aog(aog)
    labels = {n.label: n for n in aog.nodes}
    root = aog.node(aog.root)
    assert isinstance(root, ir.AndNode) and root.label == "route-1"
    visit = aog.node(root.children[0])
    assert isinstance(visit, ir.AndNode) and visit.method == "both" and visit.task == "visit"
    assert visit.order == [(visit.children[0], visit.children[1])]
    get_b = labels["get-to b"]
    assert isinstance(get_b, ir.OrNode) and get_b.probabilities == [0.5, 0.5]
    assert {aog.node(c).label for c in get_b.children} == {"already-there b", "drive-last b a"}
    assert aog.back_edges, "get-to a -> drive-last a b -> get-to b is a cycle"
    drive = labels["drive a b"]
    assert isinstance(drive, ir.Terminal)
    assert drive.pre == ["(at a)", "(road a b)"] and drive.add == ["(at b)"] and drive.delete == ["(at a)"]
    assert aog.agents[0].name == "agent" and aog.layout.rows == [] and aog.layout.stations == []


def test_compile_paths_dispatches_hddl_pairs() -> None:
    compiled = compile_paths(list(ROUTE))
    assert compiled.spec is None and compiled.aog.domain == "route"


def test_compile_command_writes_json(tmp_path: Path) -> None:
    out = tmp_path / "aog.json"
    assert main(["compile", *ROUTE, "-o", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["format"] == "xcook-aog/1" and data["back_edges"]
    check_aog(ir.AoG.model_validate(data))


def test_a_task_no_method_can_decompose_is_reported(tmp_path: Path) -> None:
    dom, prob = tmp_path / "d.hddl", tmp_path / "p.hddl"
    dom.write_text(Path(ROUTE[0]).read_text().replace(":subtasks (and (t1 (stay ?p))))",
                                                      ":precondition (road ?p ?p) :subtasks (and (t1 (stay ?p))))"))
    prob.write_text(Path(ROUTE[1]).read_text().replace("(road a b) (road b a) (road b c)", ""))
    with pytest.raises(XcookError) as err:
        compile_hddl(str(dom), str(prob))
    found = [d for d in err.value.diagnostics if d.severity == "error"]
    assert [d.kind for d in found] == [Kind.NO_METHOD]
    assert found[0].span is not None and found[0].span.line == 3 and "(visit b c)" in found[0].message


def test_classical_pddl_is_not_compiled() -> None:
    with pytest.raises(XcookError) as err:
        compile_hddl(str(DATA / "move-domain.pddl"), str(DATA / "move-problem.pddl"))
    assert err.value.kinds == [Kind.MISSING_SECTION]
