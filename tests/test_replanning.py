"""Replanning within a budget (xcook.runtime.replanning): the answer within the budget, a better one
from the background, adopted only when it fits what the agents did; the recorded plans on replay.
No test measures time: a background solve is held on an event, so a call that waited for it would
never return (it fails on the event's timeout instead)."""

from __future__ import annotations

import threading
from collections.abc import Sequence

from xcook.compiler import ir
from xcook.compiler.pipeline import compile_file
from xcook.runtime.episode import Episode, EpisodeConfig
from xcook.runtime.humans import HumanTraits
from xcook.runtime.mind import default_planner
from xcook.runtime.params import DEFAULT
from xcook.runtime.replanning import IMPROVED, Budgeted, Recorded, background, recorded_plans, solver_call
from xcook.server.game import Game
from xcook.server.workers import advance, replay
from xcook.solvers import Schedule, plan, validate_schedule
from xcook.solvers.extract import problem_from_aog
from xcook.solvers.state import Commitment, WorldState

SALAD, BURGER, SOUP = "specs/salad.xcook", "specs/burger.xcook", "specs/soup.xcook"


class Held:
    """A solve that answers a worse, unproven schedule within the budget and the exact one with the
    full time limit, but only once the test releases it."""

    def __init__(self, budget: float) -> None:
        self.budget = budget
        self.limits: list[float] = []
        self.release = threading.Event()
        self.finished = threading.Event()

    def __call__(self, aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment],
                 limit: float) -> Schedule:
        self.limits.append(limit)
        exact = plan(aog, state=state, commitments=commitments)
        if limit == self.budget:
            return exact.model_copy(update={"makespan": exact.makespan + 5, "optimal": False})
        assert self.release.wait(30), "the background solve was never released"
        self.finished.set()
        return exact


def _drain() -> None:
    """Wait until the background thread has done (or dropped) what it was given: it takes one job at
    a time, in order."""
    background().submit(lambda: None).result(60)


def _state() -> WorldState:
    return WorldState(time=1.0)


def test_a_replan_answers_within_its_budget_and_improves_in_the_background() -> None:
    aog = compile_file(SALAD).aog
    solve = Held(budget=0.05)
    budgeted = Budgeted(budget=0.05, time_limit=7.0, solve=solve)
    first = budgeted(aog, _state(), [])
    assert not first.optimal and solve.limits[0] == 0.05  # answered with the budget's schedule...
    assert not solve.finished.is_set() and budgeted.improved() is None  # ...while the better one is held
    solve.release.set()
    _drain()
    better = budgeted.improved()
    assert better is not None and solve.finished.is_set()
    assert solve.limits[1] == 7.0 and better.optimal and better.makespan == first.makespan - 5
    assert budgeted.improved() is None  # handed over once


def test_the_first_plan_is_exact_and_a_proven_replan_needs_no_background() -> None:
    aog = compile_file(SALAD).aog
    limits: list[float] = []

    def solve(a: ir.AoG, s: WorldState | None, c: Sequence[Commitment], limit: float) -> Schedule:
        limits.append(limit)
        return plan(a, state=s, commitments=c)

    budgeted = Budgeted(budget=0.05, time_limit=7.0, solve=solve)
    assert budgeted(aog, None, []).optimal and limits == [7.0]
    assert budgeted(aog, _state(), []).optimal and limits == [7.0, 0.05]
    assert budgeted.improved() is None


def test_a_newer_replan_makes_the_older_improvement_obsolete() -> None:
    aog = compile_file(SALAD).aog
    solve = Held(budget=0.05)
    budgeted = Budgeted(budget=0.05, solve=solve)
    budgeted(aog, _state(), [])
    budgeted.cancel()  # what a newer replan does first (the solve may not even have begun)
    solve.release.set()
    _drain()
    assert budgeted.improved() is None


def test_the_dp_answers_its_anytime_incumbent_when_the_budget_runs_out() -> None:
    """A budget far too short for the search: the DP stops at its first deadline check with its
    incumbent, a valid schedule, not claimed optimal, its bound below it; the full solve proves a
    schedule at most as long."""
    aog = compile_file(SOUP).aog
    problem = problem_from_aog(aog)
    quick = solver_call()(aog, None, [], 1e-6)
    exact = solver_call()(aog, None, [], 20.0)
    assert not quick.optimal and quick.bound <= exact.makespan <= quick.makespan
    assert exact.optimal
    assert validate_schedule(problem, quick, aog) is None and validate_schedule(problem, exact, aog) is None


class Offered:
    """An exact planner that offers ``better`` once as an improvement."""

    def __init__(self) -> None:
        self.exact = default_planner()
        self.better: Schedule | None = None

    def __call__(self, aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment]) -> Schedule:
        return self.exact(aog, state, commitments)

    def improved(self) -> Schedule | None:
        better, self.better = self.better, None
        return better


def _episode(planner: Offered, condition: str = "control") -> Episode:
    aog = compile_file(BURGER).aog
    return Episode(aog, EpisodeConfig(condition=condition, seed=2, params=DEFAULT,
                                      traits=HumanTraits(error="none")), planner, spec=BURGER)


def _run_until_begun(ep: Episode) -> None:
    while not ep.world.begun:
        ep.tick()


def test_the_mind_adopts_an_improvement_that_fits_what_was_begun() -> None:
    planner = Offered()
    ep = _episode(planner)
    _run_until_begun(ep)
    assert ep.mind.replan("test", {})
    planner.better = ep.mind.schedule.model_copy(update={"makespan": ep.mind.schedule.makespan - 1})
    ep.tick()
    last = ep.mind.replans[-1]
    assert last.reason.startswith(IMPROVED) and last.ok and ep.mind.schedule.makespan == last.makespan
    assert len(ep.mind.history) == 3


def test_the_mind_refuses_an_improvement_that_gives_a_begun_sub_task_to_another_agent() -> None:
    planner = Offered()
    ep = _episode(planner)
    _run_until_begun(ep)
    assert ep.mind.replan("test", {})
    w, schedule = ep.world, ep.mind.schedule
    sid = next(s for s in w.tasks.subtasks if w.subtask_start(s) is not None)
    owner = w.subtask_owner(sid)
    other = next(a for a in schedule.agents if a != owner)
    moved = {a: [s for s in slots if s.subtask != sid] for a, slots in schedule.agents.items()}
    moved[other] += [s for s in schedule.agents[owner] if s.subtask == sid]
    planner.better = schedule.model_copy(update={"agents": moved})
    replans = len(ep.mind.replans)
    ep.tick()
    assert len(ep.mind.replans) == replans and ep.mind.schedule is schedule


def test_a_game_replayed_with_its_recorded_plans_is_the_game_played() -> None:
    """The improvement came when the machine was slow; the replay adopts it on the same tick (it does
    not plan), so every record is the same, and a replan the record lacks fails as recorded."""
    aog = compile_file(SALAD).aog
    params = DEFAULT.model_copy(update={"max_time": 40.0})
    played = Game(aog, SALAD, "main", "control", 3, params, "p")
    offered = Offered()
    played.episode.mind.planner = offered
    records: dict[int, str] = {}
    while not played.done():
        step = advance(played, [])
        records[step.tick] = step.record
        replans = played.episode.mind.replans
        if replans and not replans[-1].reason.startswith(IMPROVED) and offered.better is None and len(replans) == 1:
            s = played.episode.mind.schedule
            offered.better = s.model_copy(update={"makespan": s.makespan - 0.5})
    reasons = [r.reason for r in played.episode.mind.replans]
    assert any(r.startswith(IMPROVED) for r in reasons) and any(r.startswith("idle") for r in reasons)
    plans = recorded_plans(records)
    assert sorted(plans) == sorted(t for t, r in records.items() if '"replan"' in r)

    again = Game(aog, SALAD, "main", "control", 3, params, "p")
    steps = replay(again, [[] for _ in records], plans)
    assert [s.record for s in steps] == list(records.values())
    assert [r.reason for r in again.episode.mind.replans] == reasons
    assert not isinstance(again.episode.mind.planner, Recorded)  # the live planner is back afterwards

    fresh = Game(aog, SALAD, "main", "control", 3, params, "p")
    lacking = replay(fresh, [[] for _ in records], {})
    assert any("replan_failed" in s.record and "no plan was recorded" in s.record for s in lacking)
