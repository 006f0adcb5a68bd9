"""The planner on the shipped specs: both solvers agree, schedules validate, replanning, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import XcookError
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


# --- a commitment whose sub-task still needs something (the human holds a lettuce, no plate yet) ----

def _lettuce_picked(aog: object, **update: object) -> tuple[WorldState, list[Commitment]]:
    """The human picked lettuce1 at 1 s (committed to prepare-lettuce n2); the plate is still on its rack."""
    fluents = set(aog.init) - {"(at lettuce1 basket)", "(hand-empty human)"} | {"(holding human lettuce1)"}
    state = WorldState(time=2.0, positions={"human": "basket"}, fluents=sorted(fluents)).model_copy(update=update)
    return state, [Commitment(agent="human", subtask="n2", start=1.0)]


def test_commitment_waits_for_plate_forced_human_branch_is_infeasible(aogs: dict) -> None:
    aog = aogs["salad"]
    state, commits = _lettuce_picked(aog, choices={"n20": "n21"})  # the human must fetch the plate
    problem = problem_from_aog(aog, state, commits)
    assert [(w.task, w.fluent, w.producers) for w in problem.waits] == [("n2", "(at plate1 serve)", ("n21",))]
    for name in SOLVERS:
        with pytest.raises(XcookError) as err:
            plan(aog, name, state, commits)
        msg = str(err.value)
        assert "no feasible schedule" in msg and "(n2)" in msg and "(at plate1 serve)" in msg and "busy" in msg


def test_commitment_waits_for_plate_robot_fetches_it(aogs: dict) -> None:
    aog = aogs["salad"]
    # now = 15 s: the robot cannot bring the plate before the human's put-on-plate (due at 1 + 16 s)
    state, commits = _lettuce_picked(aog, time=15.0)
    problem = problem_from_aog(aog, state, commits)
    (wait,) = problem.waits
    assert wait.lag == 100  # put-on-plate, 1 s, is the part of prepare-lettuce that needs the plate
    spans = set()
    for name in SOLVERS:
        s = plan(aog, name, state, commits)
        assert s.choices == {"n20": "n24"}
        assert validate_schedule(problem, s, aog) is None and validate_schedule(problem, s) is None
        who, prep = s.slot("n2")  # type: ignore[misc]
        _, fetch = s.slot("n24")  # type: ignore[misc]
        assert who == "human" and prep.start == 1.0
        assert prep.end == pytest.approx(fetch.end + 1.0) and prep.end > 1.0 + 17.0  # it waited for the plate
        assert all(sl.start >= prep.end for sl in s.agents["human"][1:])  # holding the lettuce until then
        spans.add(s.makespan)
        # hand-broken: the human's prepare ends as if the plate were there
        rows = {a: [sl.model_copy(update={"end": 18.0}) if sl.subtask == "n2" else sl for sl in r]
                for a, r in s.agents.items()}
        broken = s.model_copy(update={"agents": rows})
        for v in (validate_schedule(problem, broken), validate_schedule(problem, broken, aog)):
            assert v is not None and v.kind == "commitment" and "(at plate1 serve)" in v.message
    assert len(spans) == 1
    # un-forced with the plate arriving in time: nothing waits longer than its duration
    early, commits = _lettuce_picked(aog)
    s = plan(aog, "dp", early, commits)
    assert s.slot("n2")[1].end == 18.0  # type: ignore[index]
    assert validate_schedule(problem_from_aog(aog, early, commits), s, aog) is None


def test_commitment_need_nothing_can_make_names_it(aogs: dict) -> None:
    aog = aogs["salad"]
    # the robot's plate branch is done, yet the plate is not at the serving counter (someone took it)
    state, commits = _lettuce_picked(aog, done=["n24"])
    state = state.model_copy(update={"fluents": [f for f in state.fluents or [] if "plate1" not in f]})
    with pytest.raises(XcookError) as err:
        problem_from_aog(aog, state, commits)
    assert "(n2)" in str(err.value) and "(at plate1 serve)" in str(err.value)
    assert err.value.diagnostics[0].kind.name == "PLAN"
