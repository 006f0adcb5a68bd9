"""Human mind inference: identification of a goal, following a change of mind, determinism, DTW,
samplers."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from xcook.compiler.ir import AoG
from xcook.compiler.pipeline import compile_file
from xcook.runtime.dtw import dtw_distance, dtw_numpy
from xcook.runtime.inference import IDLE, OTHER, Candidate, Inference, candidates, observe_agent
from xcook.runtime.params import Params
from xcook.runtime.sampling import GridSampler, RRTStarSampler, noisy_path, timed
from xcook.runtime.world import World

SPECS = Path(__file__).resolve().parent.parent / "specs"


@cache
def aog_of(name: str) -> AoG:
    return compile_file(SPECS / name).aog


def station_candidates(world: World, start: tuple[int, int]) -> list[Candidate]:
    k = world.kitchen
    out = []
    for s in world.aog.layout.stations:
        d = k.station_distances(s.name)
        if start in d and d[start] > 0:
            out.append(Candidate(s.name, s.name, s.name, frozenset({f"act@{s.name}"})))
    return [*out, Candidate(IDLE, IDLE, None)]


def walk(world: World, inf: Inference, cands: list[Candidate], path: list[tuple[int, int]]) -> list[dict[str, float]]:
    world.command_path("human", path)
    out = []
    while world.bodies["human"].moving:
        world.step()
        out.append(inf.observe(world.t, tuple(world.bodies["human"].pos), cands).probs)
    return out


DTW_ONCE = Params(evidence="dtw", window=2.0, temperature=0.2)  # the defaults (params/dtw.json)
WINDOW = Params(evidence="window", window=1.5, temperature=0.3)  # the paper's update (params/window.json)


@pytest.mark.parametrize("params", [WINDOW, DTW_ONCE], ids=["window", "dtw"])
@pytest.mark.parametrize("spec", ["salad.xcook", "apple_juice.xcook"])
def test_identifies_true_goal_before_arrival(spec: str, params: Params) -> None:
    """A simulated human walking a Boltzmann-noisy path to one station, never changing its goal:
    the posterior puts >= 0.6 on the true goal, and keeps it there, before it arrives in >= 90% of
    seeded walks of at least 3 cells (the bound: the walk's duration), typically within the first
    85% of the walk (the apple-juice workspace is 4 x 3 cells: paths share most of their length;
    stations side by side, like salad's board and plate rack, are told apart late)."""
    aog = aog_of(spec)
    identified = walks = 0
    latencies = []
    for seed in range(60):
        rng = np.random.default_rng(seed)
        world = World(aog)
        k = world.kitchen
        home = k.cell_of(world.bodies["human"].pos)
        area = sorted(c for c in k.floor if c in k.distances_to([home]))  # the human's workspace
        start = area[int(rng.integers(len(area)))]
        world.place_agent("human", (float(start[0]), float(start[1])))
        cands = station_candidates(world, start)
        goals = [c for c in cands if c.station is not None]
        goal = goals[int(rng.integers(len(goals)))]
        path = noisy_path(world.kitchen, start, world.kitchen.station_distances(goal.id), 3.0, rng)
        if len(path) < 4:
            continue
        walks += 1
        inf = Inference(world.kitchen, GridSampler(world.kitchen, 16, 2.0, seed), Params(), speed=1.0, tick=0.1)
        trace = walk(world, inf, cands, path)
        hits = [i for i, p in enumerate(trace) if max(p, key=lambda c: p[c]) == goal.id and p[goal.id] >= 0.6]
        # identified: from some tick on it stays identified until arrival
        stable = next((i for i in range(len(trace)) if all(j in hits for j in range(i, len(trace)))), None)
        if stable is not None:
            identified += 1
            latencies.append((stable + 1) / len(trace))
    assert walks >= 15
    assert identified / walks >= 0.9, (identified, walks)
    assert float(np.median(latencies)) <= 0.85, latencies  # before arrival, typically


@pytest.mark.parametrize(("params", "within"), [(WINDOW, 15), (DTW_ONCE, 20)], ids=["window", "dtw"])
def test_posterior_follows_a_change_of_mind(params: Params, within: int) -> None:
    """The human heads for the plate rack, then turns to the basket: within 15 ticks (1.5 s) of
    the turn, the basket has the most posterior mass (the switching probability allows it); with
    the window's evidence counted once, within the 2 s window."""
    world = World(aog_of("salad.xcook"))
    start = world.kitchen.cell_of(world.bodies["human"].pos)
    cands = station_candidates(world, start)
    inf = Inference(world.kitchen, GridSampler(world.kitchen, 16, 2.0, 0), params, speed=1.0, tick=0.1)
    k = world.kitchen
    first = k.shortest_path(start, "plate-rack")
    assert first is not None
    trace1 = walk(world, inf, cands, first[:5])  # four cells toward the plate rack
    assert max(trace1[-1], key=lambda c: trace1[-1][c]) == "plate-rack"
    back = k.shortest_path(world.cell("human"), "basket")
    assert back is not None
    trace2 = walk(world, inf, cands, back)
    turned = next(i for i, p in enumerate(trace2) if max(p, key=lambda c: p[c]) == "basket")
    assert turned <= within, turned
    assert trace2[-1]["basket"] > 0.9


def test_without_switching_the_posterior_is_slower_to_follow() -> None:
    """The switching probability is what lets the posterior follow a change of mind (with the
    window update, which accumulates the trajectory evidence in the belief)."""

    def turn_latency(switch: float) -> int:
        world = World(aog_of("salad.xcook"))
        start = world.kitchen.cell_of(world.bodies["human"].pos)
        cands = station_candidates(world, start)
        params = WINDOW.model_copy(update={"switch_probability": switch})
        inf = Inference(world.kitchen, GridSampler(world.kitchen, 16, 2.0, 0), params, speed=1.0, tick=0.1)
        first = world.kitchen.shortest_path(start, "plate-rack")
        assert first is not None
        walk(world, inf, cands, first)  # all the way: a very confident posterior
        back = world.kitchen.shortest_path(world.cell("human"), "basket")
        assert back is not None
        trace = walk(world, inf, cands, back)
        return next((i for i, p in enumerate(trace) if max(p, key=lambda c: p[c]) == "basket"), len(trace))

    assert turn_latency(0.05) < turn_latency(0.0)


def test_running_action_and_explanations_shift_the_posterior() -> None:
    world = World(aog_of("salad.xcook"))
    cands = candidates(world, "human")
    ids = {c.id for c in cands}
    assert {"n2", "n8", "n14", "n21", IDLE} <= ids  # prepare each lettuce, fetch the plate, idle
    inf = Inference(world.kitchen, GridSampler(world.kitchen, 8, 2.0, 0), Params(), speed=1.0, tick=0.1)
    pos = tuple(world.bodies["human"].pos)
    post = inf.observe(0.1, pos, cands)
    assert abs(sum(post.probs.values()) - 1) < 1e-9
    before = post.probs["n21"]
    inf.explain("n21")
    after = inf.observe(0.2, pos, cands).probs["n21"]
    assert after > before  # lambda > 1
    post = inf.observe(0.3, pos, cands, action="n3")  # picking lettuce1 belongs to n2 only
    assert post.best() == "n2"
    assert post.stations["basket"] >= post.probs["n2"]


def test_inference_is_deterministic_for_a_seed() -> None:
    def run(seed: int) -> list[float]:
        world = World(aog_of("salad.xcook"))
        rng = np.random.default_rng(3)
        start = world.kitchen.cell_of(world.bodies["human"].pos)
        cands = station_candidates(world, start)
        inf = Inference(world.kitchen, GridSampler(world.kitchen, 8, 1.0, seed), Params(), speed=1.0, tick=0.1)
        path = noisy_path(world.kitchen, start, world.kitchen.station_distances("serve"), 2.0, rng)
        return [p["serve"] for p in walk(world, inf, cands, path)]

    assert run(5) == run(5)


def test_dtw_c_matches_numpy() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.normal(size=(int(rng.integers(2, 20)), 2))
        b = rng.normal(size=(int(rng.integers(2, 20)), 2))
        assert dtw_distance(a, b) == pytest.approx(dtw_numpy(a, b), rel=1e-9)
    line = np.column_stack([np.arange(5.0), np.zeros(5)])
    assert dtw_distance(line, np.repeat(line, 2, axis=0)) == pytest.approx(0.0)  # warping absorbs a slower pace


def test_a_missing_c_dtw_is_an_error_that_says_how_to_repair_it(monkeypatch: pytest.MonkeyPatch,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    from xcook.cli import main
    from xcook.diagnostics import XcookError
    from xcook.runtime import dtw

    monkeypatch.setattr(dtw, "_C", "ImportError: libdtw.so: cannot open shared object file")
    a = np.zeros((3, 2))
    with pytest.raises(XcookError, match=r"compiled C library is missing .*libdtw.so.*`make setup`"):
        dtw_distance(a, a)
    spec = Path(__file__).parents[1] / "specs" / "salad.xcook"
    assert main(["run", str(spec)]) == 1  # the default evidence is dtw
    err = capsys.readouterr().err
    assert "Traceback" not in err and "compiled C library is missing" in err


def test_grid_sampler_paths_reach_the_station_and_are_cached() -> None:
    world = World(aog_of("salad.xcook"))
    k = world.kitchen
    sampler = GridSampler(k, 16, 2.0, 1)
    paths = sampler.paths((2, 2), "board")
    assert abs(sum(w for _, w in paths) - 1) < 1e-9
    for p, _ in paths:
        assert tuple(p[-1].astype(int)) in k.access("board")
        assert all(k.is_floor((int(r), int(c))) for r, c in p)
        steps = np.abs(np.diff(p, axis=0)).sum(axis=1)
        assert np.all(steps == 1)  # 4-neighbour moves
    assert sampler.paths((2, 2), "board") is paths
    traj = timed(paths[0][0], np.array([2.0, 2.0]), 0.1, 200)
    assert np.allclose(traj[-1], paths[0][0][-1])  # holds at the end


def test_rrtstar_sampler_with_ompl_is_collision_free_and_deterministic() -> None:
    world = World(aog_of("salad.xcook"))
    k = world.kitchen
    a = RRTStarSampler(k, 3, iterations=200, seed=4)
    b = RRTStarSampler(k, 3, iterations=200, seed=4)
    pa, pb = a.paths((2, 2), "board"), b.paths((2, 2), "board")
    assert len(pa) == len(pb)
    for (p, _), (q, _) in zip(pa, pb, strict=True):
        assert np.allclose(p, q)
        assert np.allclose(p[-1], k.access("board")[0])
        for u, v in zip(p[:-1], p[1:], strict=True):
            assert a.segment_free(u, v)


def test_the_engine_sees_only_what_a_robot_observes(monkeypatch: pytest.MonkeyPatch) -> None:
    """The engine's whole input is Observations (and the candidate set, from observed events): a
    fresh engine built from the kitchen, the parameters and the spec's speed alone, fed the inputs
    recorded in an episode, gives the same posteriors - so nothing hidden (the participant's belief,
    its traits, its true speed, 1.25 x the spec's here) reached the engine."""
    import dataclasses
    import typing

    from xcook.runtime.episode import Episode, EpisodeConfig
    from xcook.runtime.humans import HumanTraits
    from xcook.runtime.inference import Observation, Posterior
    from xcook.runtime.mind import default_planner

    assert {f.name for f in dataclasses.fields(Observation)} == {
        "t", "pos", "held", "facing", "action", "interacted", "messages"}
    hints = typing.get_type_hints(Inference.update)
    assert hints["obs"] is Observation and hints["return"] is Posterior
    aog = aog_of("salad.xcook")
    params = Params(evidence="dtw", window=2.0, temperature=0.2)  # DTW: the speed matters
    seen: list[tuple[Inference, Observation, list[Candidate], dict[str, float]]] = []
    update = Inference.update

    def record(self: Inference, obs: Observation, cands: list[Candidate]) -> Posterior:
        assert type(obs) is Observation
        post = update(self, obs, cands)
        seen.append((self, obs, list(cands), dict(post.probs)))
        return post

    monkeypatch.setattr(Inference, "update", record)
    ep = Episode(aog, EpisodeConfig(condition="control", seed=4, params=params,
                                    traits=HumanTraits(error="order", speed=1.25)), default_planner())
    for _ in range(120):
        ep.tick()
    monkeypatch.setattr(Inference, "update", update)
    engine = seen[0][0]
    assert {id(e) for e, *_ in seen} == {id(engine)}
    spec_speed = next(a.speed for a in aog.agents if a.name == "human")
    assert engine.speed > spec_speed * 1.1  # estimated from the observed movement
    # the same sampler object: its paths are cached, so the fresh engine draws the same samples
    fresh = Inference(World(aog).kitchen, engine.sampler, params, speed=spec_speed, tick=0.1)
    for _, obs, cands, probs in seen:
        again = fresh.update(obs, cands).probs
        assert again.keys() == probs.keys()
        assert all(again[k] == pytest.approx(probs[k], abs=1e-9) for k in probs)


def test_the_aogs_or_probabilities_are_the_prior_and_the_posterior_has_or_choices() -> None:
    """A sub-task below an Or branch gets the branch's P as prior weight; walking to the plate rack
    makes the human's branch of 'fetch-plate' the likely choice."""
    aog = aog_of("salad.xcook")
    world = World(aog)
    cands = candidates(world, "human")
    by_label = {c.label.split(" ")[0]: c for c in cands}
    fetch = next(n for n in aog.nodes if n.label.startswith("fetch-plate"))
    human_branch = by_label["human-fetches-plate"]
    probs = dict(zip(fetch.children, fetch.probabilities, strict=True))  # type: ignore[attr-defined]
    assert human_branch.prior == pytest.approx(probs[human_branch.choices[0][1]])
    assert human_branch.choices[0][0] == fetch.id
    assert by_label["prepare-lettuce"].prior == 1.0  # on no Or branch
    inf = Inference(world.kitchen, GridSampler(world.kitchen, 16, 2.0, 0), Params(), speed=1.0, tick=0.1)
    first = inf.update(observe_agent(world, "human"), cands)
    # before any movement the posterior is the prior: the branch's share, P normalised over the candidates
    assert first.probs[human_branch.id] == pytest.approx(human_branch.prior / sum(c.prior for c in cands), rel=0.05)
    path = world.kitchen.shortest_path(world.cell("human"), "plate-rack")
    assert path is not None
    walk(world, inf, cands, path)
    post = inf.posterior()
    assert post.probs[human_branch.id] > 0.6
    # only candidates below an Or node speak about it: here the human's branch is the only one
    assert post.or_choices() == {fetch.id: {human_branch.choices[0][1]: pytest.approx(1.0)}}


def test_a_sub_task_that_must_wait_is_a_down_weighted_candidate() -> None:
    """A person may walk to a sub-task before its predecessors are done (the precondition error):
    with ``unready`` it stays a candidate, weighted down and never startable; standing at its
    station then moves the posterior to it, not to the ready ones."""
    world = World(aog_of("salad.xcook"))
    serve = next(s for s, st in world.tasks.subtasks.items() if st.label.startswith("serve-plate"))
    assert not world.tasks.ready(serve, world.done)
    assert serve not in {c.id for c in candidates(world, "human")}
    cands = candidates(world, "human", unready=0.3)
    by_id = {c.id: c for c in cands}
    lettuce = next(c for c in cands if c.label.startswith("prepare-lettuce"))
    assert by_id[serve].prior == pytest.approx(0.3 * lettuce.prior) and not by_id[serve].startable
    ready = [c.prior for c in candidates(world, "human") if c.id not in (IDLE, "other")]
    assert by_id[IDLE].prior == pytest.approx(np.mean(ready))  # idle and other: the ready ones' mean
    path = world.kitchen.shortest_path(world.cell("human"), "serve")
    assert path is not None
    inf = Inference(world.kitchen, GridSampler(world.kitchen, 16, 2.0, 0), Params(), speed=1.0, tick=0.1)
    post = walk(world, inf, cands, path)[-1]
    assert max(post, key=lambda k: post[k]) == serve


def test_standing_still_away_from_a_station_is_evidence_against_it() -> None:
    """A human who walked to the serving counter and stands there (confused: serving must wait)
    makes the plate rack, whose station is elsewhere, less likely with every tick it stands: with the
    stand term (the default) far more than with the DTW window alone, and the standing human's own
    station's candidate gains."""
    def stand_at_serve(stand: float) -> tuple[dict[str, float], dict[str, float]]:
        world = World(aog_of("salad.xcook"))
        cands = candidates(world, "human", unready=0.3)
        inf = Inference(world.kitchen, GridSampler(world.kitchen, 16, 2.0, 0), Params(stand_likelihood=stand),
                        speed=1.0, tick=0.1)
        path = world.kitchen.shortest_path(world.cell("human"), "serve")
        assert path is not None
        arrived = walk(world, inf, cands, path)[-1]
        stood = arrived
        for _ in range(10):  # one second standing at the counter
            world.step()
            stood = inf.observe(world.t, tuple(world.bodies["human"].pos), cands).probs
        return arrived, stood

    world = World(aog_of("salad.xcook"))
    serve = next(s for s, st in world.tasks.subtasks.items() if st.label.startswith("serve-plate"))
    plate = next(s for s, st in world.tasks.subtasks.items() if st.label.startswith("human-fetches-plate"))
    arrived, stood = stand_at_serve(Params().stand_likelihood)
    _, window_only = stand_at_serve(1.0)
    assert Params().stand_likelihood < 1.0
    assert stood[plate] < 0.2 * window_only[plate]
    assert stood[serve] > arrived[serve] and stood[serve] > window_only[serve]


def test_no_other_candidate_in_the_middle_of_a_sub_task() -> None:
    """An agent that has begun a sub-task can only go on with it or wait (no action outside the
    AoG), so 'other' is no candidate then: a detour with the patty in hand, away from the grill,
    does not send the posterior to 'none of the candidates'."""
    world = World(aog_of("burger.xcook"))
    grill = next(s for s, st in world.tasks.subtasks.items() if st.label == "put-on-grill patty1")
    assert OTHER in {c.id for c in candidates(world, "human")}
    pick = world.tasks.subtasks[grill].terminals[0]
    world.command_go("human", world.tasks.terminal(pick).station)
    while not world.at_station("human", world.tasks.terminal(pick).station) or world.bodies["human"].moving:
        world.step()
    world.start("human", pick)
    while pick not in world.done:
        world.step()
    cands = candidates(world, "human")
    assert {c.id for c in cands} == {grill, IDLE}
    # a detour: two cells away from the grill before turning to it
    here = world.cell("human")
    dist = world.kitchen.station_distances("grill")
    away = [here]
    for _ in range(2):
        away.append(max((n for n in world.kitchen.neighbours(away[-1]) if n in dist and n not in away),
                        key=lambda n: (dist[n], n)))
    assert dist[away[-1]] > dist[here]

    def detour(cands: list[Candidate]) -> list[dict[str, float]]:
        w = World(aog_of("burger.xcook"))
        w.bodies["human"].pos = world.bodies["human"].pos.copy()
        inf = Inference(w.kitchen, GridSampler(w.kitchen, 16, 2.0, 0), Params(), speed=1.0, tick=0.1)
        return walk(w, inf, cands, away)

    post = detour(cands)
    assert post[-1][grill] > 0.9 and min(p[grill] for p in post) >= 0.5  # never below tau
    with_other = detour([*cands, Candidate(OTHER, OTHER, None)])  # as before: it took the mass
    assert with_other[-1][grill] < 0.35
