"""One game a participant plays: the runtime's :class:`~xcook.runtime.episode.Episode` with the
spec's (first) human played from the keyboard (:class:`~xcook.runtime.player.Player`); any other
human of the spec is a simulated human (default traits), as in ``xcook run``, and the participant
sees only the explanations given to its own agent (the log has them all).

``main``: the orders with the robot under the participant's condition, until the episode ends (goal
reached, ``params.max_time``, stuck). ``training``: alone (the robots and other humans stand still,
no explanations) for ``training_time`` seconds; passed when the participant finished a sub-task of
the spec.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.logs import schema as logs
from xcook.phrasing import Form, Speech, capitalize
from xcook.runtime.episode import Episode, EpisodeConfig, roles
from xcook.runtime.mind import default_planner
from xcook.runtime.params import Params
from xcook.runtime.player import Command, Player
from xcook.runtime.replanning import BUDGET, Budgeted, Recorded, solver_call
from xcook.runtime.tasks import build_task_model
from xcook.runtime.world import Activity
from xcook.server.protocol import Input
from xcook.solvers import Schedule


@dataclass
class Game:
    aog: ir.AoG
    spec: str
    kind: str  # "training" | "main"
    condition: str
    seed: int
    params: Params
    participant: str
    training_time: float = 60.0
    replan_budget: float | None = BUDGET  # seconds a replan may take (None: exact, as in a simulation)
    episode: Episode = field(init=False)
    human: str = field(init=False)
    say: Speech = field(init=False)  # how the page words things for the participant
    inputs: list[Input] = field(default_factory=list)  # arrived since the last tick
    received: int = 0  # the highest input seq accepted (seqs start at 1 and increase)
    applied: int = 0  # the highest seq applied to the world
    ack: int = 0  # the highest seq applied on a committed tick
    _said: dict[tuple[str, str | None, Form], str] = field(default_factory=dict, repr=False)  # see :meth:`words`

    def __post_init__(self) -> None:
        where = self.spec or self.aog.name
        if not self.aog.layout.rows:
            raise XcookError(f"{where}: no kitchen to play in: the game needs a spec with a (:layout ...), its "
                             f"(:stations ...) and (:agents ...) of :kind human and robot (an HDDL domain and "
                             f"problem have none)", Kind.UNKNOWN_AGENT)
        humans, _ = roles(self.aog, self.spec)
        if not humans:
            raise XcookError(f"{where}: no human agent for the participant to play "
                             f"(give one ':kind human' in (:agents ...))", Kind.UNKNOWN_AGENT)
        self.human = humans[0]
        self.say = Speech(self.aog, listener=self.human)
        if not any(self.human in t.agents for t in self.aog.terminals()):
            raise XcookError(f"{where}: the participant's agent {self.human!r} can do none of the spec's actions "
                             f"(each names other agents in its :agents): there is nothing to play", Kind.UNKNOWN_AGENT)
        if self.kind == "training" and not any(self.human in s.agents for s in
                                               build_task_model(self.aog).subtasks.values()):
            raise XcookError(f"{where}: no sub-task can be done by {self.human!r} alone, so the training (the others "
                             f"stand still; passed by finishing a sub-task) cannot be passed: give --tries 0",
                             Kind.UNKNOWN_AGENT)
        params = self.params
        if self.kind == "training":
            params = params.model_copy(update={"max_time": self.training_time})
        cfg = EpisodeConfig(condition="control" if self.kind == "training" else self.condition, seed=self.seed,
                            params=params, players=(self.human,), solo=self.kind == "training")
        planner = (default_planner(seed=self.seed) if self.replan_budget is None
                   else Budgeted(budget=self.replan_budget, solve=solver_call(seed=self.seed)))
        self.episode = Episode(self.aog, cfg, planner, spec=self.spec)

    @property
    def player(self) -> Player:
        p = self.episode.humans[self.human]
        assert isinstance(p, Player)
        return p

    def header(self) -> logs.Header:
        h = self.episode.header()
        source = logs.Source(kind="study", tool="xcook serve",
                             details={"participant": self.participant, "session": self.kind, "agent": self.human})
        condition = "training" if self.kind == "training" else self.condition
        return h.model_copy(update={"source": source, "condition": condition})

    def step(self) -> tuple[logs.Tick, list[logs.Message], list[dict[str, object]]]:
        """Apply the inputs that arrived, advance one tick: its record, its explanations, the inputs
        applied (``applied`` becomes the highest seq among them)."""
        ep = self.episode
        # as recorded (no "action" key when none was chosen: the records of earlier versions are unchanged)
        applied = [i.model_dump(exclude={"type", *(() if i.action else ("action",))}) for i in self.inputs]
        self.applied = max((i.seq for i in self.inputs), default=self.applied)
        for i in self.inputs:
            self.player.push(Command(move=i.move, interact=i.interact, action=i.action))
        self.inputs = []
        before, replans = set(ep.world.fluents), len(ep.mind.replans)
        messages = ep.tick()
        record = ep.tick_record(before, list(ep.world.events), replans)
        if applied:
            record = record.model_copy(update={"extra": {**record.extra, "input": applied}})
        return record, messages, applied

    @contextmanager
    def replaying(self, plans: Mapping[int, tuple[str, Schedule | None]]) -> Iterator[Recorded]:
        """While replaying recorded ticks: the robots adopt the recorded plans on the recorded ticks
        instead of planning (:class:`~xcook.runtime.replanning.Recorded`; the caller sets its tick)."""
        mind = self.episode.mind
        live, recorded = mind.planner, Recorded(plans)
        mind.planner = recorded
        try:
            yield recorded
        finally:
            mind.planner = live

    def done(self) -> bool:
        if self.kind == "training":
            return self.passed() or self.episode.world.t >= self.training_time - 1e-9
        return self.episode.done()

    def passed(self) -> bool:
        w = self.episode.world
        return any(w.tasks.finished(s, w.done) and w.subtask_owner(s) == self.human for s in w.tasks.subtasks)

    def outcome(self) -> logs.Outcome:
        ep = self.episode
        w = ep.world
        if self.kind == "training":
            ok = self.passed()
            return logs.Outcome(tick=w.step_index, t=w.t, success=ok, order_times=[],
                                reason="finished a sub-task" if ok else f"no sub-task in {self.training_time:g} s",
                                data={"outcome": "passed" if ok else "failed"})
        s = ep.summary()
        return logs.Outcome(tick=w.step_index, t=w.t, success=s.success, order_times=s.order_times,
                            reason=s.reason, data={"outcome": s.outcome, "replans": s.replans,
                                                   "idle_time": s.idle_time})

    def kitchen(self) -> dict[str, object]:
        """What the page draws that does not change: the layout, stations, agents, orders (in words)."""
        aog, w, say = self.aog, self.episode.world, self.say
        return {
            "rows": list(aog.layout.rows),
            "stations": [{"name": s.name, "label": say.obj(s.name).removeprefix("the "), "symbol": s.symbol,
                          "cells": [list(c) for c in s.cells], "access": [list(c) for c in s.access]}
                         for s in aog.layout.stations],
            "agents": [{"name": a.name, "kind": a.kind} for a in aog.agents],
            "you": self.human, "tick": w.tick, "kind": self.kind,
            "time_limit": self.training_time if self.kind == "training" else self.episode.config.params.max_time,
            "orders": [{"id": o, "label": capitalize(say.subtask(aog, o, form="base"))} for o in w.tasks.order_roots()],
            "words": {f: say.fluent(f) for f in aog.fluents},  # each fluent as a sentence, for the page
            "objects": {o: t for o, t in aog.objects.items() if t not in ("agent", "station")},  # name -> type
        }

    def state(self, record: logs.Tick) -> dict[str, object]:
        """The ``state`` message of a committed tick."""
        w = self.episode.world
        return {"type": "state", "tick": record.tick, "t": record.t, "ack": self.ack,
                "agents": {n: {"pos": list(s.pos), "held": s.held, "action": s.action}
                           for n, s in record.agents.items()},
                "fluents": sorted(w.fluents),
                "orders_done": [o for o in w.tasks.order_roots() if o in self.episode.order_times],
                "options": [{"id": t, "label": capitalize(self.words(t, self.human, "base"))}
                            for t in self.player.options()],
                "waiting": self.waiting()}

    def words(self, tid: str, who: str | None, form: Form) -> str:
        """An action of the spec in words for the participant (``say.action``), worded once: the page's
        options and waits name the same actions tick after tick."""
        key = (tid, who, form)
        if key not in self._said:
            self._said[key] = self.say.action(self.episode.world.tasks.terminal(tid), who, form)
        return self._said[key]

    def waiting(self) -> list[dict[str, object]]:
        """What the participant waits for: each action running now (another agent's, or a process on its
        own) whose effects an action the participant can still do needs; its words and seconds left."""
        w = self.episode.world
        running: list[tuple[str, Activity, str | None]] = [(tid, a, None) for tid, a in w.processes.items()]
        running += [(b.activity.terminal, b.activity, n) for n, b in w.bodies.items() if n != self.human and b.activity]
        if not running:
            return []
        needs = {p for t in w.aog.terminals() if self.human in t.agents and t.id not in w.done
                 for p in w.bound(t.id, self.human).pre}
        robots = [a.name for a in self.aog.agents if a.kind == "robot"]
        return [{"who": None if who is None else ("the robot" if who in robots and len(robots) == 1 else who),
                 "label": self.words(tid, who, "ing"), "left": round(a.end - w.t, 1)}
                for tid, a, who in running if w.bound(tid, who or self.human).add & needs]
