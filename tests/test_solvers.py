"""The planner on the shipped specs: both solvers agree, schedules validate, replanning, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import XcookError
from xcook.render.gantt import gantt_svg
from xcook.solvers import (
    SOLVERS,
    Commitment,
    SolveOptions,
    WorldState,
    plan,
    problem_from_aog,
    solve,
    validate_schedule,
)
from xcook.solvers.symmetry import symmetry_chains

SPECS = sorted(Path(__file__).parent.parent.joinpath("specs").glob("*.xcook"))
ROOT = Path(__file__).parent.parent


@pytest.fixture(scope="module")
def aogs() -> dict[str, object]:
    return {p.stem: compile_file(p).aog for p in SPECS}


@pytest.mark.parametrize("spec", SPECS, ids=lambda p: p.stem)
def test_solvers_agree_on_shipped_specs(spec: Path) -> None:
    aog = compile_file(spec).aog
    problem = problem_from_aog(aog)
    results = {name: solve(problem, name, SolveOptions(time_limit=20)) for name in SOLVERS}
    for s in results.values():
        assert s.optimal
        assert validate_schedule(problem, s, aog) is None
        assert s.bound == s.makespan
    assert len({s.makespan for s in results.values()}) == 1


def test_apple_juice_fast_and_symmetric(aogs: dict) -> None:
    aog = aogs["apple_juice"]
    problem = problem_from_aog(aog)
    chains = symmetry_chains(problem)
    assert sorted(len(c) for c in chains) == [3, 3]  # the identical apples of each order
    for name in SOLVERS:
        s = solve(problem, name)
        assert s.optimal and s.seconds < 2.0
    # every apple is sliced by the human (the only one who reaches the board)
    dp = solve(problem, "dp")
    assert {sl.subtask for sl in dp.agents["human"]} == {t.id for t in problem.tasks if "slice" in t.label}


def test_salad_or_choice_and_parse_graph(aogs: dict) -> None:
    aog = aogs["salad"]
    s = plan(aog, "dp")
    assert set(s.choices) == {"n20"}
    chosen = s.choices["n20"]
    other = next(c for c in aog.node("n20").children if c != chosen)
    assert chosen in s.parse_graph and other not in s.parse_graph
    assert aog.root in s.parse_graph and "n20" in s.parse_graph


def test_extraction_salad(aogs: dict) -> None:
    p = problem_from_aog(aogs["salad"])
    lettuce = p.task("n2")
    assert lettuce.resources == frozenset({"knife1"})
    # human: 1+1+3+1+1 s of actions, basket->board 5 steps, board->serve 5 steps at 1 cell/s
    assert lettuce.duration["human"] == 1700
    assert lettuce.duration["robot"] == 850 + 625 + 625  # 8.5 s of actions, 2 x 5 steps at 0.8 cells/s
    assert ("n21", "n2") in p.precedences  # the plate must be on the serving counter first
    assert p.task("n21").duration.keys() == {"human"} and p.task("n24").duration.keys() == {"robot"}


def test_replanning_with_commitment(aogs: dict) -> None:
    aog = aogs["apple_juice"]
    first = plan(aog, "dp")
    done_slot = first.agents["human"][0]
    running = first.agents["human"][1]
    state = WorldState(time=running.start + 2.0, done=[done_slot.subtask], positions={"robot": (2, 8)})
    commit = Commitment(agent="human", subtask=running.subtask, start=running.start)
    problem = problem_from_aog(aog, state, [commit])
    for name in SOLVERS:
        s = plan(aog, name, state, [commit])
        assert validate_schedule(problem, s, aog) is None
        assert s.agents["human"][0].subtask == running.subtask
        assert s.agents["human"][0].start == running.start
        assert done_slot.subtask not in {sl.subtask for row in s.agents.values() for sl in row}
        assert all(sl.start >= state.time for row in s.agents.values() for sl in row[1 if row is
                                                                                   s.agents["human"] else 0:])
    assert plan(aog, "dp", state, [commit]).makespan == plan(aog, "cpsat", state, [commit]).makespan


def test_replanning_forces_or_branch(aogs: dict) -> None:
    aog = aogs["salad"]
    state = WorldState(time=3.0, done=[], positions={"human": "plate-rack"})
    commit = Commitment(agent="human", subtask="n21", start=1.0)  # the human went for the plate
    spans = set()
    for name in SOLVERS:
        s = plan(aog, name, state, [commit])
        assert s.choices == {"n20": "n21"}
        assert validate_schedule(problem_from_aog(aog, state, [commit]), s, aog) is None
        spans.add(s.makespan)
    assert len(spans) == 1


def test_replanning_bad_state(aogs: dict) -> None:
    aog = aogs["salad"]
    with pytest.raises(XcookError):
        problem_from_aog(aog, WorldState(done=["n999"]))
    with pytest.raises(XcookError):
        problem_from_aog(aog, commitments=[Commitment(agent="human", subtask="n24", start=0)])
    with pytest.raises(XcookError):
        problem_from_aog(aog, WorldState(positions={"human": (0, 0)}))  # a counter cell


def test_cli_plan_both_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "plan.json"
    code = main(["plan", str(ROOT / "specs/salad.xcook"), "--solver", "both", "--json", "-o", str(out)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["agree"] is True
    assert doc["dp"]["makespan"] == doc["cpsat"]["makespan"]
    for name in ("dp", "cpsat"):
        assert {"makespan", "optimal", "bound", "seconds", "schedule"} <= doc[name].keys()
    assert json.loads(out.read_text()) == doc
    from xcook.solvers.validate import validate_schedule_cli

    assert validate_schedule_cli(str(ROOT / "specs/salad.xcook"), str(out)) == 0


def test_validate_cli_rejects_broken(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from xcook.solvers.validate import validate_schedule_cli

    spec = str(ROOT / "specs/apple_juice.xcook")
    s = plan(compile_file(spec).aog, "dp").model_dump(mode="json")
    s["agents"]["robot"] = s["agents"]["robot"][1:]  # drop a sub-task
    path = tmp_path / "s.json"
    path.write_text(json.dumps(s))
    assert validate_schedule_cli(spec, str(path)) == 1
    assert "missing" in capsys.readouterr().err
    path.write_text("{not json")
    with pytest.raises(XcookError):
        validate_schedule_cli(spec, str(path))


def test_gantt_svg(aogs: dict) -> None:
    aog = aogs["salad"]
    s = plan(aog, "dp")
    svg = gantt_svg(s, aog)
    assert svg.startswith("<svg") and svg.rstrip().endswith("</svg>")
    n_slots = sum(len(r) for r in s.agents.values())
    assert svg.count("<rect") == n_slots + 1  # the background plus one bar per sub-task
    for agent in s.agents:
        assert f">{agent}</text>" in svg
    assert "time (s)" in svg


HDDL_DOMAIN = """(define (domain lights) (:requirements :typing :hierarchy)
  (:types lamp) (:predicates (on ?l - lamp))
  (:task light :parameters (?l - lamp))
  (:method switch :parameters (?l - lamp) :task (light ?l) :subtasks (and (press ?l)))
  (:action press :parameters (?l - lamp) :precondition (not (on ?l)) :effect (on ?l)))"""
HDDL_PROBLEM = """(define (problem two) (:domain lights) (:objects a b - lamp)
  (:htn :ordered-subtasks (and (light a) (light b))) (:init))"""


def test_hddl_input_plans_without_a_layout_and_refuses_shared_or_recursive_aogs(tmp_path: Path) -> None:
    from xcook.compiler.pddl import compile_hddl
    from xcook.diagnostics import Kind

    data = Path(__file__).parent / "data" / "pddl"
    recursive = compile_hddl(str(data / "route-domain.hddl"), str(data / "route-problem.hddl")).aog
    with pytest.raises(XcookError) as info:
        problem_from_aog(recursive)
    assert info.value.kinds == [Kind.UNSUPPORTED]
    (tmp_path / "d.hddl").write_text(HDDL_DOMAIN)
    (tmp_path / "p.hddl").write_text(HDDL_PROBLEM.replace("(:init)", "(:init)"))
    aog = compile_hddl(str(tmp_path / "d.hddl"), str(tmp_path / "p.hddl")).aog
    assert not aog.layout.rows
    problem = problem_from_aog(aog)
    for name in ("dp", "cpsat"):
        schedule = solve(problem, name, SolveOptions(time_limit=5))
        assert validate_schedule(problem, schedule, aog) is None
        assert schedule.makespan == 2.0  # one agent, two 1-second presses in order
