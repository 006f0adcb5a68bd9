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


def test_unvalidated_nodes_equal_validated_ones() -> None:
    """lower.py builds IR nodes without pydantic validation; re-validating every node changes nothing."""
    aog = compile_hddl(*ROUTE).aog
    again = ir.AoG.model_validate_json(aog.model_dump_json())
    assert again == aog and again.model_dump() == aog.model_dump()
    for n in aog.nodes:
        assert type(n).model_validate(n.model_dump()) == n


DEAD = """(define (domain dead) (:requirements :typing :hierarchy)
 (:types place box)
 (:predicates (at ?b - box ?p - place) (road ?a ?b - place) (held ?b - box))
 (:task deliver :parameters (?b - box ?p - place))
 (:task put :parameters (?b - box ?p - place))
 (:method via :parameters (?b - box ?p ?q - place) :task (deliver ?b ?p)
   :ordered-subtasks (and (pick ?b ?q) (put ?b ?p)))
 (:method put-down :parameters (?b - box ?p ?r - place) :task (put ?b ?p)
   :ordered-subtasks (drop ?b ?p ?r))
 (:action pick :parameters (?b - box ?q - place) :precondition (at ?b ?q) :effect (held ?b))
 (:action drop :parameters (?b - box ?p ?r - place) :precondition (and (held ?b) (road ?r ?p))
   :effect (and (at ?b ?p) (not (held ?b)))))"""

DEAD_PROBLEM = """(define (problem d1) (:domain dead)
 (:objects p1 p2 p3 - place b - box)
 (:htn :ordered-subtasks (and (deliver b p2) (deliver b p3)))
 (:init (road p1 p2) (at b p1)))"""


def test_dead_decompositions_are_pruned_without_changing_the_aog(tmp_path: Path) -> None:
    """(put b p3) cannot decompose: no road leads to p3 (static), so the lookahead drops every binding of
    'via' for (deliver b p3) and the root reports it; (deliver b p2) keeps one Or over the reachable ?q."""
    from xcook.compiler.pddl import ground as G

    (tmp_path / "d.hddl").write_text(DEAD)
    (tmp_path / "p.hddl").write_text(DEAD_PROBLEM.replace("(deliver b p3)", ""))
    aog = compile_hddl(str(tmp_path / "d.hddl"), str(tmp_path / "p.hddl")).aog
    check_aog(aog)
    deliver = next(n for n in aog.nodes if n.label == "deliver b p2")
    assert isinstance(deliver, ir.OrNode)  # ?q in {p1, p2}: b is at p1, and only ever dropped at p2
    assert sorted(aog.node(c).label for c in deliver.children) == ["via b p2 p1", "via b p2 p2"]
    old = G.LOOKAHEAD
    try:
        G.LOOKAHEAD = 0
        without = compile_hddl(str(tmp_path / "d.hddl"), str(tmp_path / "p.hddl")).aog
    finally:
        G.LOOKAHEAD = old
    assert without.model_dump() == aog.model_dump()
    (tmp_path / "p.hddl").write_text(DEAD_PROBLEM)
    with pytest.raises(XcookError) as err:
        compile_hddl(str(tmp_path / "d.hddl"), str(tmp_path / "p.hddl"))
    assert [d.kind.value for d in err.value.diagnostics if d.severity == "error"] == ["no-method"]


WEIGHTED = str(DATA / "route-weighted-domain.hddl")


def test_probability_annotations_weight_the_methods() -> None:
    """`:probability 0.8` on already-there: drive-last gets the remaining 0.2; renormalised over the
    methods that apply to an instance (get-to a can only be already-there: a is where we start)."""
    aog = compile_hddl(WEIGHTED, ROUTE[1]).aog
    check_aog(aog)
    get_b = next(n for n in aog.nodes if n.label == "get-to b")
    assert isinstance(get_b, ir.OrNode)
    shares = {aog.node(c).label: p for c, p in zip(get_b.children, get_b.probabilities, strict=True)}
    assert shares == pytest.approx({"already-there b": 0.8, "drive-last b a": 0.2})
    plain = compile_hddl(*ROUTE).aog
    assert next(n for n in plain.nodes if n.label == "get-to b").probabilities == [0.5, 0.5]


@pytest.mark.parametrize("given,kind,message", [
    ("1.5", Kind.PROBABILITY_RANGE, "probability 1.5 of method 'already-there' is outside [0, 1]"),
    ("high", Kind.SYNTAX, None),
])
def test_probability_annotation_errors(tmp_path: Path, given: str, kind: Kind, message: str | None) -> None:
    dom = tmp_path / "d.hddl"
    dom.write_text(Path(WEIGHTED).read_text().replace(":probability 0.8", f":probability {given}"))
    with pytest.raises(XcookError) as err:
        compile_hddl(str(dom), ROUTE[1])
    found = [d for d in err.value.diagnostics if d.severity == "error"]
    assert found[0].kind == kind and found[0].span is not None and found[0].span.line == 9
    if message is not None:
        assert found[0].message == message and found[0].span.col == 18


def test_probabilities_of_a_task_must_not_exceed_one(tmp_path: Path) -> None:
    dom = tmp_path / "d.hddl"
    dom.write_text(Path(WEIGHTED).read_text().replace(":ordered-subtasks (and (get-to ?q)",
                                                      ":probability 0.3 :ordered-subtasks (and (get-to ?q)"))
    with pytest.raises(XcookError) as err:
        compile_hddl(str(dom), ROUTE[1])
    (d,) = [d for d in err.value.diagnostics if d.severity == "error"]
    assert d.kind == Kind.PROBABILITY_SUM and "'get-to' sum to 1.1, not 1" in d.message
    assert d.span is not None and (d.span.line, d.span.col) == (9, 18)
