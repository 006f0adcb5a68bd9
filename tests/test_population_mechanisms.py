"""Mechanisms of the simulated population (issue 25, point 2): what an explanation can correct and
what it costs, errors of recipe knowledge that recur in the later orders and what is learned of
them, pauses; each a population field that ``study sweep`` varies. The
paper's premise is that telling a novice the expected sub-goal corrects the missing precondition it
did not know: a ``precondition`` participant told another goal than the sub-task it pursues learns
that this one must wait (``hint``, the probability; a population field, so ``study sweep`` varies it)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from xcook.compiler.pipeline import compile_file
from xcook.runtime.episode import Episode, EpisodeConfig
from xcook.runtime.humans import Heard, HumanTraits
from xcook.runtime.mind import default_planner
from xcook.runtime.params import DEFAULT
from xcook.study.population import Population
from xcook.study.study import Design
from xcook.study.sweep import parse_vary

JUICE = Path(__file__).resolve().parent.parent / "specs" / "apple_juice.xcook"


def _confused_at_its_victim(hint: float) -> tuple[Episode, str]:
    traits = HumanTraits(error="precondition", patience=1e6, retention=1.0, reaction=0.0, hint=hint)
    ep = Episode(compile_file(JUICE).aog, EpisodeConfig(condition="control", seed=0, traits=traits),
                 default_planner())
    human = ep.humans["human"]
    (victim,) = human.belief.unaware
    while not human.confused and ep.world.t < 20:
        ep.tick()
    assert human.confused and human.current == victim
    return ep, victim


@pytest.mark.parametrize("hint", [1.0, 0.0])
def test_told_its_expected_goal_a_precondition_human_learns_that_its_sub_task_waits(hint: float) -> None:
    ep, victim = _confused_at_its_victim(hint)
    human = ep.humans["human"]
    expected = ep.mind.schedule.agents["human"][0].subtask
    assert expected != victim
    assert human.receive(Heard(goal=expected))
    assert human.belief.queue[0] == expected  # it goes to its expected goal either way
    assert (victim in human.belief.unaware) == (hint == 0.0)  # and, with the hint, knows the other waits
    w = ep.world
    back = False  # later, it pursues the victim again before the victim can start, and stands confused there
    for _ in range(400):
        ep.tick()
        back |= human.current == victim and human.confused and not w.tasks.ready(victim, w.done)
    assert back == (hint == 0.0)


def test_the_hint_is_a_population_field() -> None:
    assert Population(hint=0.25).sample(np.random.default_rng(0)).hint == 0.25
    assert Population().sample(np.random.default_rng(0)).hint == 1.0


# -- errors of recipe knowledge, and learning between the orders --------------------------------------


def _label(ep: Episode, sid: str) -> str:
    return ep.aog.node(sid).label


def _juice(traits: HumanTraits, condition: str = "control", seed: int = 0) -> Episode:
    return Episode(compile_file(JUICE).aog, EpisodeConfig(condition=condition, seed=seed, traits=traits),
                   default_planner())


def _first_order_victim(traits: HumanTraits) -> Episode:
    """An episode whose error concerns a first-order sub-task (the draw may take any of the plan's)."""
    for seed in range(20):
        ep = _juice(traits, seed=seed)
        roots = ep.world.tasks.order_roots()
        if set(ep.humans["human"].belief.lessons) <= set(ep.world.tasks.subtasks_under(roots[0])):
            return ep
    raise AssertionError("no seed of 20 gave a first-order victim")


@pytest.mark.parametrize("recur", [1.0, 0.0])
def test_an_assignment_error_recurs_at_its_counterpart_in_the_second_order(recur: float) -> None:
    """Apple juice: the first juice's third apple believed the robot's means, as recipe knowledge, the
    second juice's third apple believed the robot's too (``recur``); without it, only the first."""
    ep = _first_order_victim(HumanTraits(error="assignment", recur=recur))
    human = ep.humans["human"]
    believed = sorted(_label(ep, s) for s in human.belief.robot if s in human.belief.plan)
    (victim,) = human.belief.lessons
    first = _label(ep, victim)
    assert first.startswith("slice-and-pass apple")
    n = int(first.removeprefix("slice-and-pass apple"))
    assert n <= 3  # a first-order apple (the juice takes three)
    assert believed == ([first, f"slice-and-pass apple{n + 3}"] if recur else [first])


@pytest.mark.parametrize("transfer", [1.0, 0.0])
def test_told_its_own_sub_task_it_learns_it_for_the_second_order_too(transfer: float) -> None:
    ep = _first_order_victim(HumanTraits(error="assignment", recur=1.0, transfer=transfer, retention=1.0,
                                         reaction=0.0))
    human = ep.humans["human"]
    (victim,) = human.belief.lessons
    (later,) = [s for s in human.belief.robot if s in human.belief.plan and s != victim]
    human.receive(Heard(goal=victim))
    assert victim not in human.belief.robot and human.belief.queue[0] == victim
    assert (later in human.belief.queue) == (transfer == 1.0)
    if transfer:  # back at its place in the plan
        plan = [s for s in human.belief.plan if s in human.belief.queue and s != victim]
        assert [s for s in human.belief.queue if s != victim] == plan


def test_a_precondition_error_learned_alone_carries_into_the_second_order() -> None:
    """Found out alone (the confusion hazard) that its sub-task must wait, it knows it of the
    counterpart too; an impatient participant (hazard 1 per tick) after its ``search`` look."""
    ep = _juice(HumanTraits(error="precondition", recur=1.0, transfer=1.0, patience=0.01, search=1.0))
    human, w = ep.humans["human"], ep.world
    unaware = set(human.belief.unaware)
    assert len(unaware) >= 1 and set(human.belief.lessons) <= unaware
    while human.belief.lessons and w.t < 30:
        ep.tick()
    assert not human.belief.lessons and not (unaware & human.belief.unaware)


@pytest.mark.parametrize("step_hint", [1.0, 0.0])
def test_told_its_next_step_a_fluent_participant_knows_the_step_is_not_done(step_hint: float) -> None:
    """It believes the first apple on the board (and, recurring, the fourth); told that its next step is
    to pick the apple up at the box, it knows the apple is not on the board - and, with ``transfer``,
    that the fourth will not be either."""
    ep = _juice(HumanTraits(error="fluent", recur=1.0, transfer=1.0, step_hint=step_hint, retention=1.0))
    human, w = ep.humans["human"], ep.world
    assert sorted(human.belief.fluents) == ["(at apple1 board)", "(at apple4 board)"]
    apple = next(s for s in human.belief.queue if _label(ep, s) == "slice-and-pass apple1")
    pick = w.tasks.subtasks[apple].terminals[0]
    assert w.tasks.terminal(pick).label == "pick apple1 box"
    human.receive(Heard(goal=apple, step=pick, text="go"))
    ep.tick()  # it has read it (one word) and reacted (0.5 s) by now?
    while human.reading:
        ep.tick()
    ep.tick()
    assert (human.belief.fluents == {}) == (step_hint == 1.0)
    if step_hint == 1.0:
        assert w.tasks.terminal(human.next_action(apple, human.belief) or "").label == "pick apple1 box"


# -- what an explanation costs --------------------------------------------------------------------------


def _walking(traits: HumanTraits) -> tuple[Episode, str]:
    ep = _juice(traits)
    human = ep.humans["human"]
    while not ep.world.bodies["human"].moving:
        ep.tick()
    mine = human.intention()
    assert mine is not None
    return ep, mine


@pytest.mark.parametrize("resumption", [2.0, 0.0])
def test_an_explanation_that_changes_nothing_costs_the_resumption_of_the_goal(resumption: float) -> None:
    ep, mine = _walking(HumanTraits(resumption=resumption, reaction=0.5, reading_wpm=240.0))
    human, w = ep.humans["human"], ep.world
    step = human.next_action(mine, human.belief)
    t = w.t
    human.receive(Heard(goal=mine, step=step, text="four words of text"))  # 1 s to read at 240 wpm
    assert human._reading is not None and human._reading[0] == pytest.approx(t + 1.0 + 0.5 + resumption)
    other = next(s for s in human.belief.queue if s != mine)
    human.receive(Heard(goal=other, text="another four words here"))  # a new goal: nothing to resume
    assert human._reading[0] == pytest.approx(t + 1.0 + 0.5)


@pytest.mark.parametrize("skim", [1.0, 0.0])
def test_reading_to_do_it_stops_at_the_sentence_that_names_its_goal(skim: float) -> None:
    ep, mine = _walking(HumanTraits(skim=skim, reaction=0.5, reading_wpm=240.0))
    human, w = ep.humans["human"], ep.world
    other = next(s for s in human.belief.queue if s != mine)
    t = w.t
    human.receive(Heard(goal=other, text="one two three four five six seven eight", lead=4))
    assert human._reading is not None and human._reading[0] == pytest.approx(t + (1.0 if skim else 2.0) + 0.5)


def test_after_each_action_it_pauses_before_it_moves_on() -> None:
    """With ``pause`` = 0.8 s (no spread) it stands 0.8 s after every action it finishes."""
    ep = _juice(HumanTraits(pause=0.8, pause_spread=0.0))
    w, body = ep.world, ep.world.bodies["human"]
    finished, moved = None, None
    while moved is None and w.t < 30:
        busy = body.busy
        ep.tick()
        if busy and not body.busy:
            finished = w.t
        elif finished is not None and (body.busy or body.moving):
            moved = w.t
    assert finished is not None and moved is not None
    assert moved - finished == pytest.approx(0.8 + w.tick, abs=w.tick + 1e-9)


def test_the_mechanisms_are_population_fields_that_reach_the_traits() -> None:
    values = {"step_hint": 0.5, "recur": 0.25, "transfer": 0.75, "resumption": 3.0, "skim": 0.0, "pause": 0.6,
              "pause_spread": 0.2}
    traits = Population(**values).sample(np.random.default_rng(0))
    assert {k: getattr(traits, k) for k in values} == values


@pytest.mark.parametrize("name", ["step_hint", "recur", "transfer", "resumption", "skim", "pause", "pause_spread"])
def test_study_sweep_varies_each_mechanism(name: str) -> None:
    base = Design(spec="x", conditions={"control": 1}, seed=0, population=Population(), params=DEFAULT)
    points = parse_vary(f"population.{name}=0,0.5", base)
    assert [getattr(p.population, name) for p in points] == [0.0, 0.5]
    assert all(getattr(p.population.sample(np.random.default_rng(0)), name) == p.value for p in points)
