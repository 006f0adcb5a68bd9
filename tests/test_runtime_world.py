"""The kitchen world, the sub-task model, explanation content and the parse-graph diff pictures."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import pytest

from xcook.compiler.ir import AoG
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import XcookError
from xcook.render.diff import fluent_change_dot, parse_graph_diff_dot
from xcook.runtime.explain import Cause, content, diagnose, human_parse_graph
from xcook.runtime.humans import sample_population
from xcook.runtime.inference import Posterior
from xcook.runtime.params import DEFAULT, Params, load_params
from xcook.runtime.world import World

SPECS = Path(__file__).resolve().parent.parent / "specs"


@cache
def aog_of(name: str) -> AoG:
    return compile_file(SPECS / name).aog


def test_agents_move_at_their_speed_around_counters() -> None:
    w = World(aog_of("salad.xcook"))
    path = w.kitchen.shortest_path(w.cell("robot"), "plate-rack")
    assert path == [(2, 7), (2, 8)]
    w.command_go("robot", "plate-rack")
    for _ in range(10):  # 1 s at 0.8 cells/s
        w.step()
    assert w.bodies["robot"].pos.tolist() == pytest.approx([2.0, 7.8])
    for _ in range(3):
        w.step()
    assert w.at_station("robot", "plate-rack")
    assert all(w.kitchen.is_floor(c) for c in w.kitchen.shortest_path((1, 1), "serve") or [])


def test_actions_take_their_duration_and_change_fluents() -> None:
    w = World(aog_of("salad.xcook"))
    assert not w.can_start("human", "n3")  # not at the basket yet
    w.place_agent("human", (1.0, 3.0))
    assert not w.can_start("human", "n4")  # out of order: place before pick
    assert w.can_start("human", "n3")
    w.start("human", "n3")  # pick lettuce1: 1.0 s
    assert "(at lettuce1 basket)" not in w.fluents  # deleted at the start
    assert not w.can_start("robot", "n3")
    for _ in range(9):
        w.step()
    assert "(holding human lettuce1)" not in w.fluents and w.bodies["human"].busy
    events = w.step()
    assert [(e.kind, e.terminal) for e in events] == [("finish", "n3")]
    assert "(holding human lettuce1)" in w.fluents and w.held("human") == "lettuce1"
    assert w.t == pytest.approx(1.0)
    # the robot cannot continue the human's sub-task, and the plate sub-tasks exclude each other
    w.place_agent("robot", (1.0, 8.0))
    assert not w.can_start("robot", "n4")
    w.place_agent("robot", (2.0, 8.0))
    w.start("robot", "n25")
    assert w.tasks.dead("n21", w.begun)
    assert "n21" not in w.tasks.available("human", w.done, None, w.begun)


def test_task_model_readiness_follows_the_temporal_order() -> None:
    w = World(aog_of("apple_juice.xcook"))
    tasks = w.tasks
    assert tasks.subtasks["n2"].agents == frozenset({"human"})  # slice-and-pass: only the human slices
    assert tasks.subtasks["n20"].agents == frozenset({"robot"})
    assert tasks.ready("n2", w.done) and not tasks.ready("n20", w.done) and not tasks.ready("n34", w.done)
    done = set(tasks.subtasks["n2"].terminals)
    assert tasks.ready("n20", done)
    assert tasks.order_roots() == ["n1", "n33"]


def sub(w: World, label: str) -> str:
    return next(s.id for s in w.tasks.subtasks.values() if s.label == label)


def test_explanation_content_levels() -> None:
    w = World(aog_of("salad.xcook"))
    lettuce1, lettuce2 = sub(w, "prepare-lettuce lettuce1"), sub(w, "prepare-lettuce lettuce2")
    plate, serve = sub(w, "human-fetches-plate plate1"), sub(w, "serve-plate plate1")

    def first(sid: str) -> str:
        return w.tasks.subtasks[sid].terminals[0]

    c = content(w, "robot", lettuce1, first(lettuce1), "human", plate, first(plate), owner={plate: "human"})
    one = ("My current goal is preparing the first lettuce. Meanwhile, your expected goal is bringing the plate "
           "to the serving counter; your next step is to pick up the plate from the plate rack.")
    two = "Right now I am picking up the first lettuce from the basket."
    assert c.text(1) == one
    assert c.text(2) == f"{one} {two}"  # each level includes the ones below it, and adds to them
    three = c.text(3)
    assert three == (f"{one} {two} You can pick up the plate from the plate rack when the plate is at the "
                     "plate rack and your hand is empty; then you are holding the plate, the plate is not at the "
                     "plate rack and your hand is not empty.")
    assert c.after_add == ["(holding human plate1)"] and "(at plate1 plate-rack)" in c.before
    # a robot with nothing of its own says so; it never says a bare "I am waiting."
    assert content(w, "robot", None, None, "human", plate, first(plate)).text(1).startswith(
        "I have nothing left to do in the plan.")
    # a sub-task that is not ready is not named: the agent waits for what must come first, and for whom
    owner = {lettuce1: "human", serve: "robot"}
    waiting = content(w, "robot", serve, first(serve), "human", serve, first(serve), owner=owner)
    assert waiting.robot_subtask is None and waiting.human_subtask is None
    assert waiting.text(1) == ("I am waiting for you to finish preparing the first lettuce. "
                               "Meanwhile, you are expected to prepare the first lettuce first.")
    assert "serving" not in waiting.text(2)
    alike = content(w, "robot", lettuce1, first(lettuce1), "human", lettuce2, first(lettuce2))
    assert alike.text(1) == ("My current goal is preparing the first lettuce. Meanwhile, your expected goal is "
                             "preparing the second lettuce; your next step is to pick up the second lettuce from "
                             "the basket.")
    for level in (1, 2, 3):  # no sentence twice
        for said in (c, waiting, alike):
            assert len(said.sentences(level)) == len(set(said.sentences(level)))


def _seen(path: list[tuple[int, int]], still: float = 0.0) -> Posterior:
    """What the inference passes on of a walk: its cells since the last action, and time standing."""
    return Posterior(0.0, {"idle": 1.0}, {"idle": 1.0}, path=tuple(path), still=still)


def test_the_robot_infers_the_cause_from_where_the_human_goes() -> None:
    """The cause is the belief that makes the observed walk most likely: on the salad with the plate
    the human's (pg^r), walking to the basket is another sub-task first (order), standing still is
    believing the plate the robot's (assignment), walking to the board to cut a lettuce never put
    there is a wrong fluent (when a lettuce is what pg^r expects), as is standing at the serving
    counter with a cut lettuce where no plate is; walking to the plate rack when pg^r has the robot
    fetch the plate is taking the robot's part (assignment). Standing still with another sub-task
    of its own to do is not believing the expected one another's (it would do that one)."""
    w = World(aog_of("salad.xcook"))
    lettuce1, plate = sub(w, "prepare-lettuce lettuce1"), sub(w, "human-fetches-plate plate1")
    robot_plate = sub(w, "robot-fetches-plate plate1")
    owners: dict[str, str | None] = {lettuce1: "human", plate: "human", robot_plate: None}
    start = w.cell("human")
    to_basket = [start, (start[0], start[1] + 1), (start[0] - 1, start[1] + 1)]
    order = diagnose(w, "human", _seen(to_basket), {plate}, plate, owners)
    assert order.kind == "order" and w.tasks.subtasks[order.inferred or ""].label.startswith("prepare-lettuce")
    said = content(w, "robot", None, None, "human", plate, w.tasks.subtasks[plate].terminals[0], order)
    # level 3 of a skipped sub-task: it is not done (a human who believes the plate is there learns it)
    assert ("Bringing the plate to the serving counter is still to be done: the plate is not at the serving "
            "counter yet.") in said.text(3)
    assert said.shown_fluents(3)["(at plate1 serve)"] is False
    # standing still with nothing else of its own to do (the lettuces are the robot's in pg^r)
    idle = diagnose(w, "human", _seen([start], still=3.0), {plate}, plate, {**owners, lettuce1: "robot"})
    assert idle.kind == "assignment" and idle.inferred is None
    assert diagnose(w, "human", _seen([start], still=3.0), {plate}, plate, owners).kind == "order"
    # lettuce1 first on the board: the human believes it there (the robot fetches the plate)
    owners = {lettuce1: "human", plate: None, robot_plate: "robot"}
    to_board = [start, (2, 3), (2, 4), (1, 4), (1, 5), (1, 6)]
    assert w.kitchen.station_distances("board")[to_board[-1]] < w.kitchen.station_distances("board")[start]
    cause = diagnose(w, "human", _seen(to_board), {lettuce1}, lettuce1, owners)
    assert (cause.kind, cause.inferred, cause.fluent, cause.truth) == ("fluent", lettuce1, "(at lettuce1 board)", False)
    said = content(w, "robot", None, None, "human", lettuce1, w.tasks.subtasks[lettuce1].terminals[0], cause)
    assert cause.p >= DEFAULT.fluent_claim  # the walk to the board favours the belief over the other causes
    assert ("You may think the first lettuce is at the cutting board, but the first lettuce is at the basket."
            in said.text(3))
    assert "think" not in said.text(2)
    assert said.shown_fluents(3)["(at lettuce1 board)"] is False and said.shown_fluents(1) == {}
    assert said.shown_fluents(3)["(at lettuce1 basket)"] is True  # and where it is instead
    # the robot is to fetch the plate: the human walking to the plate rack believes that its job
    rack = w.kitchen.access("plate-rack")[0]
    to_rack = [(start[0], c) for c in range(start[1], rack[1])]
    taken = diagnose(w, "human", _seen(to_rack), {lettuce1}, lettuce1, owners)
    assert (taken.kind, taken.inferred) == ("assignment", plate)
    # the human has cut lettuce1 and stands with it at the serving counter, where the plate is not
    owners = {lettuce1: "human", plate: "human", robot_plate: None}
    for tid in w.tasks.subtasks[lettuce1].terminals[:4]:
        w.force("human", tid)
    serve = w.kitchen.access("serve")[0]
    w.place_agent("human", (float(serve[0]), float(serve[1])))
    cause = diagnose(w, "human", _seen([serve], still=1.5), {plate}, plate, owners)
    assert (cause.kind, cause.inferred, cause.fluent, cause.truth) == ("fluent", lettuce1, "(at plate1 serve)", False)
    # the robot's lettuce, started by the human: it believes the robot's sub-task its own
    w2 = World(aog_of("salad.xcook"))
    basket = w2.kitchen.access("basket")[0]
    w2.place_agent("human", (float(basket[0]), float(basket[1])))
    w2.start("human", w2.tasks.subtasks[lettuce1].terminals[0])
    owners = {lettuce1: "robot", plate: "human", robot_plate: None}
    taken = diagnose(w2, "human", _seen([basket]), {plate}, plate, owners)
    assert (taken.kind, taken.inferred) == ("assignment", lettuce1)


def test_the_cause_is_inferred_from_observations_only() -> None:
    """diagnose sees the world as the robot knows it, the plan and what the inference passed on of
    the human (a Posterior from Observations) and the robot's parameters: nothing of a simulated
    participant's mind."""
    import typing

    hints = typing.get_type_hints(diagnose)
    assert hints == {"world": World, "human": str, "post": Posterior, "expected": set[str],
                     "planned": str | None, "owner": dict[str, str | None], "then": str | None, "params": Params,
                     "return": Cause}


def test_parse_graph_diff_highlights_the_disparity() -> None:
    aog = aog_of("salad.xcook")
    w = World(aog)
    pg_r = {"n0", "n1", "n2", "n8", "n14", "n20", "n21", "n27", *[f"n{i}" for i in (3, 4, 5, 6, 7, 22, 23, 28)]}
    pg_h = human_parse_graph(w.tasks, pg_r, expected="n21", inferred="n2")
    assert "n21" not in pg_h and "n22" not in pg_h and "n2" in pg_h
    dot = parse_graph_diff_dot(aog, pg_r, pg_h)
    assert dot.startswith("digraph")
    robot_only = [line for line in dot.splitlines() if "#1f6fd1" in line and not line.lstrip().startswith("legend")]
    # the highlighted sub-task is drawn, its two actions are collapsed into its box
    assert {line.split()[0] for line in robot_only} == {"n21"} and "(+2 nodes below)" in robot_only[0]
    assert not any(line.lstrip().startswith(("n22 ", "n23 ")) for line in dot.splitlines())
    switched = human_parse_graph(w.tasks, pg_r, expected="n2", inferred="n24")  # the robot's plate branch
    assert "n24" in switched and "n21" not in switched
    pic = fluent_change_dot({"(a)", "(b)"}, {"(b)", "(c)"}, "act")
    assert "#c0392b" in pic and "#1e8449" in pic  # deleted and added


def test_params_file_and_population(tmp_path: Path) -> None:
    good = tmp_path / "p.json"
    good.write_text('{"tau": 0.5, "window": 3.0}')
    p = load_params(good)
    assert p.tau == 0.5 and p.window == 3.0 and p.temperature == Params().temperature  # the rest: defaults
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    with pytest.raises(XcookError):
        load_params(bad)
    pop = sample_population(200, 1)
    kinds = {t.error for t in pop}
    assert kinds == {"none", "order", "assignment", "precondition", "fluent"}
    assert 0.3 < sum(t.error == "none" for t in pop) / 200 < 0.5
    assert sample_population(5, 9) == sample_population(5, 9)


def _at_the_serving_counter() -> tuple[World, str, str, str, dict[str, str | None], tuple[int, int]]:
    """Salad, the human at the serving counter while its plate is due (the lettuce the robot's)."""
    w = World(aog_of("salad.xcook"))
    lettuce1, plate = sub(w, "prepare-lettuce lettuce1"), sub(w, "human-fetches-plate plate1")
    serve = sub(w, "serve-plate plate1")
    owners: dict[str, str | None] = {lettuce1: "robot", plate: "human", serve: "human"}
    at = w.kitchen.access("serve")[0]
    w.place_agent("human", (float(at[0]), float(at[1])))
    return w, lettuce1, plate, serve, owners, at


def test_a_cause_the_evidence_does_not_single_out_is_not_named() -> None:
    """A human standing at the serving counter while its plate is due is as likely unaware that serving
    must wait (order) as believing the plate the robot's and waiting for its next sub-task there
    (assignment): the robot names neither, says what corrects each, and the human is shown both."""
    w, lettuce1, plate, serve, owners, at = _at_the_serving_counter()
    cause = diagnose(w, "human", _seen([at], still=2.0), {plate}, plate, owners, then=serve)
    assert {cause.kind, *(r.kind for r in cause.rivals)} == {"order", "assignment"}
    assert cause.p == pytest.approx(0.5) and not cause.named
    said = content(w, "robot", None, None, "human", plate, w.tasks.subtasks[plate].terminals[0], cause, owners)
    text = said.text(3)
    assert "Serving the salad has to wait" in text
    assert "Bringing the plate to the serving counter is your part of the plan." in text
    assert said.data()["cause"]["named"] is False  # type: ignore[index]
    # with a lettuce of its own to do instead and nothing to follow the plate in pg^r, only the order
    # reading is left (believing the plate the robot's, it would prepare the lettuce): it is named
    alone = diagnose(w, "human", _seen([at], still=2.0), {plate}, plate, {**owners, lettuce1: "human"})
    assert (alone.kind, alone.inferred, alone.named) == ("order", serve, True)
    assert all(r.p < 1 - DEFAULT.cause_name for r in alone.rivals)


def test_the_diagnosis_reads_its_numbers_from_the_parameters() -> None:
    """The cause model's numbers are parameters (fitted and logged like the others): the same tie is
    named under a lower naming threshold, goes to the other cause under another prior, and a cause the
    prior leaves out is never diagnosed."""
    w, _, plate, serve, owners, at = _at_the_serving_counter()
    seen = _seen([at], still=2.0)

    def cause(**p: object) -> Cause:
        return diagnose(w, "human", seen, {plate}, plate, owners, then=serve, params=DEFAULT.model_copy(update=p))

    assert cause(cause_name=0.5).named and not cause().named
    leaning = cause(cause_prior={"order": 0.2, "assignment": 0.8, "fluent": 0.1})
    assert (leaning.kind, leaning.named) == ("assignment", True) and leaning.p == pytest.approx(0.8)
    assert cause(cause_prior={"assignment": 1.0}).kind == "assignment"
    assert cause(cause_prior={"order": 1.0}).rivals == ()
    with pytest.raises(ValueError, match="'habit' is not a cause"):
        Params.model_validate({"cause_prior": {"habit": 1.0}})
