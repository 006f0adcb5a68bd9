"""The runtime's shortcuts give the answers of the long way: the DTW's direct C call, the trajectory
likelihoods remembered by their exact inputs, TaskModel.available and RobotMind.expected remembered
by what they read."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from xcook.compiler.pipeline import compile_file
from xcook.runtime import inference as inference_module
from xcook.runtime.dtw import dtw_distance
from xcook.runtime.episode import Episode, EpisodeConfig
from xcook.runtime.humans import HumanTraits
from xcook.runtime.inference import IDLE, Candidate, Inference
from xcook.runtime.mind import default_planner
from xcook.runtime.params import Params
from xcook.runtime.sampling import GridSampler, draw
from xcook.runtime.tasks import build_task_model
from xcook.runtime.world import World

SPECS = Path(__file__).resolve().parent.parent / "specs"


def test_dtw_gives_what_dtaidistances_own_entry_point_gives() -> None:
    from dtaidistance import dtw_ndim

    rng = np.random.default_rng(3)
    for _ in range(200):
        a = rng.normal(size=(int(rng.integers(1, 22)), 2))
        b = rng.normal(size=(int(rng.integers(1, 22)), 2))
        assert dtw_distance(a, b) == dtw_ndim.distance_fast(a, b)  # bit for bit
    strided = rng.normal(size=(10, 4))[:, ::2]  # not contiguous
    assert dtw_distance(strided, strided[::-1]) == dtw_ndim.distance_fast(np.ascontiguousarray(strided),
                                                                           np.ascontiguousarray(strided[::-1]))


def test_draw_is_numpys_choice_from_the_same_state() -> None:
    for seed in range(300):
        mine, numpys = np.random.default_rng(seed), np.random.default_rng(seed)
        for _ in range(10):
            w = np.exp(-2.0 * mine.integers(0, 4, size=int(mine.integers(1, 5))))
            numpys.integers(0, 4, size=int(numpys.integers(1, 5)))  # the same draws, to stay in step
            assert draw(mine, w / w.sum()) == int(numpys.choice(len(w), p=w / w.sum()))
        assert mine.random() == numpys.random()  # and the generators end in the same state


def _walk_and_stand(forget: bool, monkeypatch: pytest.MonkeyPatch) -> tuple[list[dict[str, float]], int]:
    """Posteriors along a walk to the board and 4 s standing there; and how many trajectories were timed."""
    aog = compile_file(SPECS / "salad.xcook").aog
    world = World(aog)
    k = world.kitchen
    cands = [Candidate(s.name, s.name, s.name) for s in aog.layout.stations] + [Candidate(IDLE, IDLE, None)]
    params = Params(evidence="dtw", window=2.0, temperature=0.2)
    inf = Inference(k, GridSampler(k, 8, 2.0, 0), params, speed=4.0, tick=0.1)
    timed = inference_module.timed
    calls = []

    def counted(*args: object) -> np.ndarray:
        calls.append(1)
        return timed(*args)  # type: ignore[arg-type]

    monkeypatch.setattr(inference_module, "timed", counted)
    start = world.cell("human")
    world.command_path("human", [start, *((start[0], c) for c in range(start[1] + 1, start[1] + 4))])
    out = []
    for _ in range(60):
        world.step()
        if forget:
            inf._same.clear()
        out.append(inf.observe(world.t, tuple(world.bodies["human"].pos), cands).probs)
    return out, len(calls)


def test_remembered_trajectory_likelihoods_give_the_same_posteriors(monkeypatch: pytest.MonkeyPatch) -> None:
    remembered, few = _walk_and_stand(False, monkeypatch)
    recomputed, many = _walk_and_stand(True, monkeypatch)
    assert remembered == recomputed  # exactly: the same energies
    assert few < many  # standing still, the window repeats: its likelihoods were not computed again


def test_available_follows_sets_changed_in_place() -> None:
    aog = compile_file(SPECS / "salad.xcook").aog
    tasks = build_task_model(aog)
    human = next(a.name for a in aog.agents if a.kind == "human")
    done: set[str] = set()
    first = tasks.available(human, done)
    sid = first[0]
    done.update(tasks.subtasks[sid].terminals)  # the same set object, now with a finished sub-task
    after = tasks.available(human, done)
    assert sid in first and sid not in after
    assert after == build_task_model(aog).available(human, set(done))  # a fresh model agrees
    after.clear()  # a caller changing its answer does not change the next one
    assert tasks.available(human, done) == build_task_model(aog).available(human, set(done))


@pytest.mark.parametrize("spec,error", [("salad.xcook", "precondition"), ("apple_juice.xcook", "assignment")])
def test_expected_is_what_the_plan_expects_on_every_tick(spec: str, error: str) -> None:
    aog = compile_file(SPECS / spec).aog
    cfg = EpisodeConfig(condition="mind", seed=2, traits=HumanTraits(error=error))  # type: ignore[arg-type]
    ep = Episode(aog, cfg, default_planner(seed=2), spec=spec)
    seen = set()
    while not ep.done():
        ep.tick()
        for h in ep.mind.humans:
            expected = ep.mind.expected(h)
            assert expected == ep.mind._expect(h)
            seen.add(frozenset(expected))
            expected.add("changed by a caller")
            assert "changed by a caller" not in ep.mind.expected(h)
    assert len(seen) > 2  # the expectation changed along the episode (and was recomputed)
