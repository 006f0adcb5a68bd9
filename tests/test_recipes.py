"""Recipes unlike the shipped ones, end to end: specs/soup.xcook (three agents with their own names, a
pot of capacity 2), tests/data/tea.xcook (Or branches that can never run or never reach a negative
goal, nested tasks, stations named hob_1 and hatch-9), tests/data/bakery.yaml (YAML, a sub-type,
an agent oven_bot, a 14x6 layout) and tests/data/deli.xcook (a :subtask method over nested tasks,
an explicit :agent, equality, agents alice and r2-d2)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from xcook.compiler.emit import aog_json
from xcook.compiler.fmt import fmt_spec
from xcook.compiler.ir import AoG
from xcook.compiler.parse import parse_spec
from xcook.compiler.pipeline import compile_file, compile_spec, load_spec
from xcook.diagnostics import Kind
from xcook.phrasing import Speech
from xcook.runtime.explain import content
from xcook.runtime.world import World
from xcook.solvers import plan, problem_from_aog, validate_schedule
from xcook.solvers.problem import TICKS_PER_SECOND, walk_ticks

ROOT = Path(__file__).resolve().parent.parent
SOUP = ROOT / "specs" / "soup.xcook"
TEA = ROOT / "tests" / "data" / "tea.xcook"
BAKERY = ROOT / "tests" / "data" / "bakery.yaml"
DELI = ROOT / "tests" / "data" / "deli.xcook"


def _subtask(w: World, label: str) -> str:
    return next(s.id for s in w.tasks.subtasks.values() if s.label == label)


def _terminal(aog: AoG, label: str) -> str:
    return next(t.id for t in aog.terminals() if t.label == label)


def test_explanations_phrase_task_and_action_names_of_any_shape() -> None:
    """Specs without phrases (bakery, tea) read from their names; soup says it in its own words."""
    soup = World(compile_file(SOUP).aog)
    say = Speech(soup.aog)
    assert say.subtask(soup.aog, _subtask(soup, "ladle-and-serve onion-1 bowl-a1")) == \
        "dishing up the soup of the first onion"
    assert say.subtask(soup.aog, _subtask(soup, "chop-onion onion-1")) == "chopping the first onion"
    drop = soup.tasks.terminal(_terminal(soup.aog, "drop-in-pot onion-1"))
    assert say.action(drop) == "dropping the first onion into the pot"
    assert say.action(drop, form="base") == "drop the first onion into the pot"
    pick = soup.tasks.terminal(_terminal(soup.aog, "pick onion-1 chop-2"))
    assert say.action(pick) == "picking up the first onion from the chopping board"
    bakery = World(compile_file(BAKERY).aog)  # dough-a is a loaf-dough, a sub-type of dough
    said = Speech(bakery.aog)
    assert said.subtask(bakery.aog, _subtask(bakery, "baker-kneads dough-a")) == "working the first dough"
    assert said.subtask(bakery.aog, _subtask(bakery, "tin-it dough-a tin1")) == "shaping the first dough"
    tea = World(compile_file(TEA).aog)
    place = tea.tasks.terminal(_terminal(tea.aog, "place kettle2 hob_1"))
    assert Speech(tea.aog).action(place) == "placing the kettle at the hob 1"


def test_or_branches_that_cannot_run_or_cannot_reach_the_goal_are_never_planned() -> None:
    result = compile_file(TEA)
    assert [(w.kind, w.severity) for w in result.warnings] == [(Kind.UNREACHABLE_FLUENT, "warning")]
    assert "'heat-on-stove kettle2'" in result.warnings[0].message
    aog = result.aog
    problem = problem_from_aog(aog)
    makespans = set()
    for solver in ("dp", "cpsat"):
        schedule = plan(aog, solver=solver)
        assert validate_schedule(problem, schedule, aog) is None
        # wiping leaves the mug dirty, and the goal says (not (dirty mug-1)); the stove is unpowered
        assert {aog.node(c).label for c in schedule.choices.values()} == {"wash-mug mug-1", "heat-on-hob kettle2"}
        assert schedule.optimal
        makespans.add(schedule.makespan)
    assert len(makespans) == 1


@pytest.mark.parametrize("path", [TEA, BAKERY, DELI], ids=lambda p: p.name)
def test_fmt_of_a_fixture_recipe_compiles_to_the_same_aog(path: Path) -> None:
    spec = compile_file(path)
    text = fmt_spec(load_spec(path), path.read_text() if path.suffix == ".xcook" else None)
    again = compile_spec(parse_spec(text, "formatted.xcook"))
    assert aog_json(again.aog) == aog_json(spec.aog)


def _simmering(aog: AoG, solver: str) -> tuple[float, list[tuple[float, float]]]:
    """The makespan and the (start, end) of every onion's simmering in the solver's schedule."""
    problem = problem_from_aog(aog)
    simmer = {t.id for t in aog.terminals() if t.action == "simmer"}
    pot = {task.id for task in problem.tasks if simmer & set(task.nodes)}
    schedule = plan(aog, solver=solver)
    assert validate_schedule(problem, schedule, aog) is None
    windows = [(step.end, step.ready) for rows in schedule.agents.values() for row in rows
               for step in row.steps if step.id in pot]
    return schedule.makespan, sorted(windows)


def _most_at_once(windows: list[tuple[float, float]]) -> int:
    return max(sum(s <= t < e for s, e in windows) for t, _ in windows)


@pytest.mark.parametrize("solver", ["dp", "cpsat"])
def test_the_soup_pot_holds_two_simmering_onions_and_one_when_its_capacity_is_one(solver: str) -> None:
    aog = compile_file(SOUP).aog
    assert [(a.name, a.kind) for a in aog.agents] == [("chef", "human"), ("arm1", "robot"), ("arm2", "robot")]
    assert all(t.agents == ["arm1", "arm2"] for t in aog.terminals() if t.action == "ladle")
    makespan, windows = _simmering(aog, solver)
    assert len(windows) == 3 and _most_at_once(windows) <= 2
    text = SOUP.read_text().replace("(P pot :capacity 2)", "(P pot :capacity 1)")
    assert text != SOUP.read_text()
    single = compile_spec(parse_spec(text, "soup1.xcook")).aog
    makespan1, windows1 = _simmering(single, solver)
    assert len(windows1) == 3 and _most_at_once(windows1) == 1
    assert makespan1 >= makespan


@pytest.mark.parametrize("cells", [1, 2, 3, 7])
def test_the_planner_walks_as_long_as_the_world_at_a_speed_of_1_2(cells: int) -> None:
    aog = compile_file(SOUP).aog  # the chef walks 1.2 cells/s: 83.3 ticks of 0.01 s per cell
    chef = next(a for a in aog.agents if a.name == "chef")
    world = World(aog, tick=1 / TICKS_PER_SECOND)
    row, col = chef.start
    world.command_path("chef", [(row, col + k) for k in range(1, cells + 1)])
    steps = 0
    while world.bodies["chef"].moving:
        world.step()
        steps += 1
    assert steps == walk_ticks(cells, chef.speed) == math.ceil(cells / chef.speed * TICKS_PER_SECOND)


def test_validate_names_the_sub_task_of_a_violation_by_its_label(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from xcook.cli import main

    good = tmp_path / "plan.json"
    assert main(["plan", str(SOUP), "--solver", "dp", "-o", str(good)]) == 0
    assert main(["validate", str(SOUP), str(good)]) == 0
    data = json.loads(good.read_text())
    schedule = data["dp"]["schedule"] if "dp" in data else data
    slot = next(s for s in schedule["agents"]["arm1"] if s["label"].startswith("ladle-and-serve"))
    schedule["agents"]["chef"].append(slot)  # the same sub-task twice
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(schedule))
    capsys.readouterr()
    assert main(["validate", str(SOUP), str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"'{slot['subtask']}' is scheduled twice ('{slot['subtask']}' is {slot['label']})" in err


def test_with_two_robots_the_one_whose_sub_task_the_human_pursues_explains() -> None:
    from xcook.runtime.inference import Posterior
    from xcook.runtime.mind import RobotMind, default_planner
    from xcook.runtime.params import Params

    world = World(compile_file(SOUP).aog)
    mind = RobotMind(world, default_planner(), Params(), robots=["arm1", "arm2"], humans=["chef"])
    for robot in ("arm1", "arm2"):
        slots = mind.schedule.agents[robot]
        taken = slots[0].subtask  # the human is seen doing this robot's first sub-task
        post = Posterior(0.0, {taken: 0.9, "idle": 0.1}, {})
        assert mind.speaker(post) == robot
        said = mind.explanation("chef", post, disparity=True)
        own = content(world, robot, *mind.goal(robot), "chef", *mind.planned("chef"))
        assert (said.robot_subtask, said.robot_goal) == (own.robot_subtask, own.robot_goal)
    idle = Posterior(0.0, {"idle": 1.0}, {})
    assert mind.speaker(idle) == "arm1"  # nothing of a robot's: the first robot


def _check_errors(text: str) -> list[tuple[Kind, int, int, str]]:
    from xcook.diagnostics import XcookError

    with pytest.raises(XcookError) as info:
        compile_spec(parse_spec(text, "deli.xcook"))
    return [(d.kind, d.span.line, d.span.col, d.message) for d in info.value.diagnostics
            if d.severity == "error" and d.span]


def _line_col(text: str, snippet: str, at: str) -> tuple[int, int]:
    index = text.index(snippet) + snippet.index(at)
    return text.count("\n", 0, index) + 1, index - (text.rfind("\n", 0, index) + 1) + 1


def test_deli_plans_with_a_sub_task_over_nested_tasks_and_an_explicit_actor() -> None:
    aog = compile_file(DELI).aog
    stuff = [n for n in aog.nodes if n.label.startswith("stuff-both")]
    assert len(stuff) == 2 and all(n.kind == "and" and n.subtask for n in stuff)
    problem = problem_from_aog(aog)
    spans = set()
    for solver in ("dp", "cpsat"):
        schedule = plan(aog, solver=solver)
        assert validate_schedule(problem, schedule, aog) is None and schedule.optimal
        spans.add(schedule.makespan)
        # the htn orders the first sandwich before the second
        rows = [sl for row in schedule.agents.values() for sl in row]
        end1 = max(sl.end for sl in rows if "rye1" in sl.label)
        assert all(sl.start >= end1 - 1e-9 for sl in rows if "rye2" in sl.label)
    assert len(spans) == 1


def test_check_reports_an_or_node_inside_a_sub_task_at_its_call() -> None:
    text = DELI.read_text()
    second = ("  (:method add-first-by-hand\n    :parameters (?b - bread ?f - filling ?a - agent)\n"
              "    :task (add ?b ?f)\n    :ordered-subtasks (and (pick ?f fridge ?a) (first-fill ?a ?b ?f)))\n")
    text = text.replace("  (:method add-second", second + "  (:method add-second")
    errors = _check_errors(text)
    call = ":subtask\n    :ordered-subtasks (and (add ?b ?f)"
    assert [e[:3] for e in errors] == [(Kind.UNSUPPORTED, *_line_col(text, call, "(add ?b ?f)"))]
    assert "contains the Or node 'add rye1 ham1'" in errors[0][3]


def test_check_reports_a_sub_task_no_single_agent_can_do() -> None:
    text = DELI.read_text().replace("    :location block\n    :duration ((alice 2.0) (r2-d2 3.0))",
                                    "    :location block\n    :agents (alice)\n    :duration ((alice 2.0))")
    text = text.replace("    :agent ?a\n    :location ?s\n    :duration ((alice 1.0) (r2-d2 1.5))",
                        "    :agent ?a\n    :location ?s\n    :agents (r2-d2)\n    :duration ((r2-d2 1.5))")
    errors = _check_errors(text)
    assert [e[0] for e in errors] == [Kind.STATION_UNREACHABLE] * len(errors) and errors
    assert errors[0][1:3] == _line_col(text, "(:method cut-bread", "cut-bread")
    assert "no single agent can perform every action of sub-task 'cut-bread rye1'" in errors[0][3]


def test_an_episode_log_of_soup_scores_its_cook_not_its_robot_arms(tmp_path: Path) -> None:
    from xcook.evaluation.baselines import tracks_of
    from xcook.logs.schema import read_log
    from xcook.runtime.episode import EpisodeConfig, run_episode

    path = tmp_path / "soup.jsonl"
    summary = run_episode(compile_file(SOUP).aog, EpisodeConfig(condition="mind", seed=1), spec=str(SOUP),
                          log=str(path))
    assert summary.success and summary.agents == {"chef": "human", "arm1": "robot", "arm2": "robot"}
    log = read_log(path)
    assert [tr.player for tr in tracks_of(log)] == ["chef"]
    assert [tr.player for tr in tracks_of(log, ["arm2"])] == ["arm2"]  # named, a robot is scored too


def test_the_layout_view_names_each_station_and_a_limited_capacity() -> None:
    from xcook.render.layout import layout_dot

    aog = compile_file(SOUP).aog
    dot = layout_dot(aog)
    for st in aog.layout.stations:
        assert f">{st.name}" in dot
        assert (f"{st.name}<br/>(capacity {st.capacity})" in dot) == (st.capacity is not None)
    assert any(st.capacity == 2 for st in aog.layout.stations)
    assert all(f">{a.name}<" in dot for a in aog.agents)


def test_run_of_a_kitchen_of_robots_only_reports_no_human(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from xcook.cli import main

    spec = tmp_path / "robots.xcook"
    spec.write_text(SOUP.read_text().replace("(chef :start c :speed 1.2 :kind human)",
                                             "(chef :start c :speed 1.2 :kind robot)"))
    assert main(["run", str(spec), "--seed", "2"]) == 0
    out = capsys.readouterr().out
    assert "no human: done" in out and "human idle" not in out and "human belief" not in out


def _without_washing() -> str:
    """tea.xcook with only the wiping method for the mug: nothing ever makes the mug clean."""
    text = TEA.read_text()
    start, end = text.index("  (:method wash-mug"), text.index("  (:method wipe-mug")
    return (text[:start] + text[end:]).replace("    :probability 0.7\n", "")


def test_a_negative_need_that_init_contradicts_and_nothing_deletes_is_one_error_at_its_action() -> None:
    from xcook.diagnostics import XcookError

    text = _without_washing()
    with pytest.raises(XcookError) as info:
        compile_spec(parse_spec(text, "tea.xcook"))
    errors = [d for d in info.value.diagnostics if d.severity == "error"]
    assert len(errors) == 1 and errors[0].kind == Kind.UNREACHABLE_FLUENT
    assert errors[0].span is not None
    assert (errors[0].span.line, errors[0].span.col) == _line_col(text, "(pour ?a ?k ?m)", "(pour")
    assert "'pour kettle2 mug-1'" in errors[0].message and "(not (dirty mug-1))" in errors[0].message
    assert "no action deletes it" in errors[0].message and "more actions cannot be performed" in errors[0].message
    # the goal (not (dirty mug-1)) is out of reach too, a consequence the error names: not reported again
    assert not any("goal" in d.message for d in info.value.diagnostics)


def test_a_replan_from_a_state_missing_a_need_names_the_sub_task_at_its_spec_position() -> None:
    from xcook.diagnostics import XcookError
    from xcook.solvers.state import WorldState

    aog = compile_file(SOUP).aog
    fluents = [f for f in aog.init if f != "(at onion-1 larder)"]  # the onion vanished; nothing was done
    with pytest.raises(XcookError) as info:
        problem_from_aog(aog, WorldState(fluents=fluents))
    [d] = info.value.diagnostics
    chop = next(n for n in aog.nodes if n.label == "chop-onion onion-1")
    assert d.node == chop.id and aog.span(d.node) is not None
    assert "(at onion-1 larder)" in d.message
