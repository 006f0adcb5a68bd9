"""Replanning while a game goes on: an answer within a budget, a better one later.

A simulated episode (``xcook run``, ``xcook study``) stops the world while the robot replans, so it
plans exactly (:func:`xcook.runtime.mind.default_planner`: deterministic, the same episode on every
run). A game with a person in it (``xcook serve``) cannot stop the world: a replan that takes 300 ms
is three ticks the participant waits for. There the robot plans with a :class:`Budgeted` planner:

- the first plan (before the game starts) is exact;
- a replan asks the solver for its best schedule within ``budget`` seconds (the DP's and CP-SAT's
  anytime incumbent: the greedy list schedule at worst) and acts on it at once;
- when that schedule is not proven optimal, the same problem is solved again in a background thread
  with the full ``time_limit``; :meth:`Budgeted.improved` hands over the result, once, when it is
  shorter, and the mind adopts it if it still fits what the agents did meanwhile
  (:meth:`xcook.runtime.mind.RobotMind.step`). A newer replan makes an older improvement obsolete.

The plans a game adopted are in its log (each tick record's ``replan``), so a restart does not plan
again: :class:`Recorded` hands the game the recorded plans on the recorded ticks, and the replayed
game is the game that was played, whatever the machine's speed was then and is now.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import threading
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

from xcook.compiler import ir
from xcook.solvers import Schedule, plan
from xcook.solvers.state import Commitment, WorldState

BUDGET = 0.1  # seconds: a serving replan's default budget (one tick at 10 Hz)
IMPROVED = "a better plan"  # the reason of an adopted improvement starts with it
_POOL_LOCK = threading.Lock()
_pool: cf.ThreadPoolExecutor | None = None


def background() -> cf.ThreadPoolExecutor:
    """The process's one improving thread (all games share it: at most one solve in the background)."""
    global _pool
    with _POOL_LOCK:
        if _pool is None:
            _pool = cf.ThreadPoolExecutor(1, thread_name_prefix="xcook-improve")
        return _pool


Solve = Callable[[ir.AoG, WorldState | None, Sequence[Commitment], float], Schedule]  # ..., time limit


def solver_call(solver: str = "dp", seed: int = 0) -> Solve:
    """:func:`xcook.solvers.plan` with this solver and seed, the time limit given per call."""

    def call(aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment], limit: float) -> Schedule:
        return plan(aog, solver=solver, state=state, commitments=commitments, time_limit=limit, seed=seed)

    return call


@runtime_checkable
class Anytime(Protocol):
    """A planner that may later improve on the schedule its last call returned."""

    def improved(self) -> Schedule | None:
        """A shorter schedule for the problem of the last call, once, when there is one; else None."""


@dataclass
class Budgeted:
    """Plans within ``budget`` seconds and improves in the background (see the module docstring)."""

    budget: float = BUDGET
    time_limit: float = 5.0
    solve: Solve = field(default_factory=lambda: solver_call())
    _pending: tuple[cf.Future[Schedule], float] | None = field(default=None, init=False, repr=False)

    def __call__(self, aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment]) -> Schedule:
        self.cancel()
        if state is None or (state.time == 0 and not commitments):  # the first plan, before the game starts: exact
            return self.solve(aog, state, commitments, self.time_limit)
        first = self.solve(aog, state, commitments, self.budget)
        if not first.optimal:
            work = background().submit(self.solve, aog, state, list(commitments), self.time_limit)
            self._pending = (work, first.makespan)
        return first

    def improved(self) -> Schedule | None:
        if self._pending is None or not self._pending[0].done():
            return None
        work, makespan = self._pending
        self._pending = None
        if work.cancelled() or work.exception() is not None:
            return None  # the incumbent stays (a failed improvement changes nothing)
        better = work.result()
        return better if better.makespan < makespan - 1e-9 else None

    def cancel(self) -> None:
        """Forget the improvement under way (not yet begun: never begun)."""
        if self._pending is not None:
            self._pending[0].cancel()
            self._pending = None


class RecordedPlanFailed(RuntimeError):
    """A replan that failed when the game was played (its message is the planner's, as logged)."""


@dataclass
class Recorded:
    """The plans a played game adopted, handed over on the same ticks when it is replayed.

    ``plans`` maps a tick record's ``tick`` to its ``replan`` (reason and plan) or its
    ``replan_failed`` reason (:func:`recorded_plans`); the caller sets :attr:`tick` to the record the
    next tick will write before computing it."""

    plans: Mapping[int, tuple[str, Schedule | None]]
    tick: int = 0

    def __call__(self, aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment]) -> Schedule:
        reason, schedule = self.plans.get(self.tick, ("", None))
        if schedule is None or reason.startswith(IMPROVED):
            failed = reason.rpartition(" (planner failed: ")[2].removesuffix(")")
            raise RecordedPlanFailed(failed if reason else f"no plan was recorded on tick {self.tick}")
        return schedule

    def improved(self) -> Schedule | None:
        reason, schedule = self.plans.get(self.tick, ("", None))
        return schedule if reason.startswith(IMPROVED) else None


def recorded_plans(records: Mapping[int, str]) -> dict[int, tuple[str, Schedule | None]]:
    """The plans (and failed replans) of a game's tick records (tick -> the record's JSON)."""
    out: dict[int, tuple[str, Schedule | None]] = {}
    for tick, text in records.items():
        extra = json.loads(text).get("extra", {})
        replan = extra.get("replan")
        if isinstance(replan, dict) and isinstance(replan.get("plan"), dict):
            out[tick] = (str(replan.get("reason", "")), Schedule.model_validate(replan["plan"]))
        elif isinstance(extra.get("replan_failed"), str):
            out[tick] = (extra["replan_failed"], None)
    return out
