"""Time to read and react (issue 25, point 5): a simulated participant reads an explanation at its own
reading rate, reacts, and only then acts on it, standing meanwhile; the robot takes the human to
insist only once a slow reader could have read the explanation and turned round."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from xcook.compiler.pipeline import compile_file
from xcook.runtime.episode import Episode, EpisodeConfig
from xcook.runtime.humans import Heard, HumanTraits, reading_time, sample_population
from xcook.runtime.mind import default_planner
from xcook.runtime.params import DEFAULT
from xcook.study.population import Population

SPECS = Path(__file__).resolve().parent.parent / "specs"
TEXT = " ".join(["word"] * 20)  # 20 words: 5 s at 240 wpm


def _order_human(reading_wpm: float = 240.0, reaction: float = 0.5) -> tuple[Episode, str]:
    """Salad with the plate on the human's side: an order-error human walking to a lettuce while the
    plan expects the plate."""
    aog = compile_file(SPECS / "salad_plated.xcook").aog
    traits = HumanTraits(error="order", retention=1.0, reading_wpm=reading_wpm, reaction=reaction)
    ep = Episode(aog, EpisodeConfig(condition="control", seed=0, traits=traits), default_planner())
    plate = ep.mind.schedule.agents["human"][0].subtask
    for _ in range(5):
        ep.tick()
    return ep, plate


def test_the_human_reads_stands_and_then_acts_on_what_it_read() -> None:
    ep, plate = _order_human()
    human, w = ep.humans["human"], ep.world
    assert w.bodies["human"].moving and human.intention() != plate
    t0 = w.t
    assert human.receive(Heard(goal=plate, text=TEXT))
    done = t0 + reading_time(20, 240.0) + 0.5
    assert done == pytest.approx(t0 + 5.5)
    while w.t < done - 1e-9:
        assert human.reading and not w.bodies["human"].moving  # it stands and reads
        assert human.belief.queue[0] != plate  # nothing taken in yet
        ep.tick()
    ep.tick()
    assert not human.reading and human.belief.queue[0] == plate and human.intention() == plate
    assert w.bodies["human"].moving  # off to the plate


def test_a_faster_reader_acts_sooner_and_a_text_read_before_costs_only_the_reaction() -> None:
    ep, plate = _order_human(reading_wpm=480.0)
    human, w = ep.humans["human"], ep.world
    t0 = w.t
    human.receive(Heard(text=TEXT))
    while human.reading:
        ep.tick()
    assert w.t - t0 == pytest.approx(2.5 + 0.5, abs=w.tick + 1e-9)
    t1 = w.t
    human.receive(Heard(goal=plate, text=TEXT))  # the same text again: recognised at a glance
    while human.reading:
        ep.tick()
    assert w.t - t1 == pytest.approx(0.5, abs=w.tick + 1e-9)


def test_the_robot_waits_for_a_slow_reader_before_it_takes_the_human_to_insist() -> None:
    """The paper's example (the human insists on its lettuce): the robot replans "after the
    explanation" only once a slow reader (175 wpm) could have read its last explanation and reacted
    (0.7 s), and the human then still pursued its lettuce for replan_patience (1 s) - or, once the
    human has begun its lettuce (it cannot turn round: no "put it down"), replan_patience after the
    explanation. Before, it replanned replan_patience after the explanation, whoever was still
    reading it."""
    aog = compile_file(SPECS / "salad_plated.xcook").aog
    plate = next(n.id for n in aog.nodes if getattr(n, "label", "") == "human-fetches-plate plate1")
    fetch = next(n.id for n in aog.nodes if plate in getattr(n, "children", []))
    traits = HumanTraits(error="order", retention=0.0)
    ep = Episode(aog, EpisodeConfig(condition="mind", seed=0, traits=traits, choices={fetch: plate}),
                 default_planner())
    while not ep.mind.replans and ep.world.t < 60:
        ep.tick()
    replan = ep.mind.replans[0]
    assert replan.ok and "after the explanation" in replan.reason
    last = [e for e in ep.explanations if e.time < replan.t][-1]
    allowance = 60 * len(last.text.split()) / DEFAULT.read_wpm + DEFAULT.react_time + DEFAULT.replan_patience
    (_, lettuce), = replan.commitments
    began = ep.world.subtask_start(lettuce)
    # it waited for the reading - unless the human had begun its lettuce (it cannot turn round then)
    assert replan.t >= last.time + allowance - 1e-9 or (began is not None and began < replan.t)
    assert replan.t >= last.time + DEFAULT.replan_patience - 1e-9


def test_reading_traits_are_drawn_from_the_documented_distributions() -> None:
    """Brysbaert (2019): mean 238 wpm, most adults 175-300; a choice reaction of about 0.5 s. The
    other traits of ``sample_population`` are the same draws as without them (their own stream)."""
    people = sample_population(2000, 5)
    wpm = np.array([p.reading_wpm for p in people])
    react = np.array([p.reaction for p in people])
    assert abs(wpm.mean() - 238) < 3 and 0.9 < np.mean((wpm > 175) & (wpm < 300)) < 0.99
    assert abs(react.mean() - 0.5) < 0.01
    plain = [replace(p, reading_wpm=238.0, reaction=0.5) for p in people[:5]]
    assert plain == [replace(p, reading_wpm=238.0, reaction=0.5) for p in sample_population(5, 5)]
    pop = Population(reading_wpm=300.0, reading_sd=0.0, reaction=0.3, reaction_sd=0.0)
    one = pop.sample(np.random.default_rng(1))
    assert (one.reading_wpm, one.reaction) == (300.0, 0.3)
    assert replace(one, reading_wpm=0.0, reaction=0.0) == replace(Population().sample(np.random.default_rng(1)),
                                                                   reading_wpm=0.0, reaction=0.0)


def test_no_new_explanation_before_a_slow_reader_has_read_the_last_one_even_after_a_replan() -> None:
    """A replan opens a new disparity, but the human may still be reading: standing still, it looks idle
    to the inference, and a second explanation would name the goal it was just told. The mind speaks
    again only once a slow reader (175 wpm, 0.7 s) could have read the last one, across replans."""
    aog = compile_file(SPECS / "salad_plated.xcook").aog
    traits = HumanTraits(error="order", retention=0.0)
    ep = Episode(aog, EpisodeConfig(condition="mind", seed=0, traits=traits), default_planner())
    while not ep.explanations and ep.world.t < 60:
        ep.tick()
    first = ep.explanations[0]
    until = first.time + 60 * len(first.text.split()) / DEFAULT.read_wpm + DEFAULT.react_time
    ep.mind.disparities = dict.fromkeys(ep.mind.humans)  # what a replan does
    assert ep.mind.reading("human")
    while ep.world.t < until - 1e-9:
        assert ep.mind.reading("human")
        ep.tick()
    assert not ep.mind.reading("human")
    assert all(e.time >= until - 1e-9 for e in ep.explanations[1:])
