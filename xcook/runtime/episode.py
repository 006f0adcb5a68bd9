"""One simulated episode: the world, the robot mind, a simulated human, inference, explanations.

Per tick (Algorithm 1 around the world): infer the human's sub-task from what it did; the robot
replans if needed and acts; the timing policy decides on an explanation, which the simulated human
may take in; the human acts; the world advances one tick. The episode ends when the goal holds or
at ``params.max_time``. The result is a :class:`Summary`; ``log`` streams an xcook-log file.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from xcook.compiler import ir
from xcook.logs import schema as logs
from xcook.runtime.explain import Content, content, human_parse_graph, make_policy
from xcook.runtime.explain import Signals as ExplainSignals
from xcook.runtime.humans import HumanTraits, SimulatedHuman, make_belief
from xcook.runtime.inference import Inference, Posterior, candidates, observe_agent
from xcook.runtime.mind import Planner, RobotMind, default_planner
from xcook.runtime.params import DEFAULT, Params
from xcook.runtime.sampling import make_sampler
from xcook.runtime.world import World


class ExplanationRecord(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    time: float
    level: int
    text: str
    trigger: str
    retained: bool
    human_erring: bool = Field(description="the simulated human's belief was misleading it at that moment")
    p_match: float
    data: dict[str, object] = {}


class ReplanRecord(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    time: float
    reason: str
    ok: bool
    makespan: float | None
    commitments: list[tuple[str, str]]


class Summary(BaseModel):
    """What ``xcook run --json`` prints."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    spec: str
    condition: str
    seed: int
    success: bool
    order_times: list[float] = Field(description="seconds at which each order was delivered")
    total_time: float
    explanations: list[ExplanationRecord]
    replans: int
    replan_events: list[ReplanRecord]
    idle_time: float = Field(description="seconds the human neither moved nor acted")
    robot_idle_time: float
    erring_time: float = Field(description="seconds the simulated human's belief misled it")
    planned_makespan: float
    human: dict[str, object]
    inference_ms: float = Field(description="median wall time of one inference update")


@dataclass(frozen=True)
class Snapshot:
    """What the robot believed when it explained (for the report's pictures)."""

    pg_robot: set[str]
    pg_human: set[str]
    inferred: str | None
    fluents: set[str]
    content: Content


@dataclass
class EpisodeConfig:
    condition: str = "mind"
    seed: int = 0
    params: Params = DEFAULT
    traits: HumanTraits = field(default_factory=HumanTraits)
    choices: dict[str, str] = field(default_factory=dict)  # Or choices the first plan must use
    tick: float = 0.1
    robot: str = "robot"
    human: str = "human"


@dataclass
class Episode:
    """A running episode; :func:`run_episode` drives it, tests may step it by hand."""

    aog: ir.AoG
    config: EpisodeConfig
    planner: Planner
    spec: str = ""
    world: World = field(init=False)
    mind: RobotMind = field(init=False)
    human: SimulatedHuman = field(init=False)
    inference: Inference = field(init=False)
    posterior: Posterior | None = None
    explanations: list[ExplanationRecord] = field(default_factory=list)
    snapshots: list[Snapshot] = field(default_factory=list)
    order_times: dict[str, float] = field(default_factory=dict)
    idle: float = 0.0
    robot_idle: float = 0.0
    erring: float = 0.0
    update_seconds: list[float] = field(default_factory=list)
    posteriors: list[Posterior] = field(default_factory=list)

    def __post_init__(self) -> None:
        cfg = self.config
        p = cfg.params
        self.world = World(self.aog, cfg.tick)
        names = set(self.world.bodies)
        if cfg.human not in names or cfg.robot not in names:
            from xcook.diagnostics import Kind, XcookError

            raise XcookError(
                f"{self.spec or self.aog.name}: the runtime needs agents '{cfg.human}' and '{cfg.robot}' "
                f"(the spec has {', '.join(sorted(names))})", Kind.UNKNOWN_AGENT)
        self.mind = RobotMind(self.world, self.planner, p, robot=cfg.robot, human=cfg.human, choices=cfg.choices)
        rng = np.random.default_rng(cfg.seed)
        own = [s.subtask for s in self.mind.schedule.agents.get(cfg.human, [])]
        robot_own = [s.subtask for s in self.mind.schedule.agents.get(cfg.robot, [])]
        belief = make_belief(self.world, own, robot_own, cfg.traits, rng)
        self.human = SimulatedHuman(self.world, cfg.traits, belief, rng, name=cfg.human)
        sampler = make_sampler(p.sampler, self.world.kitchen, p.samples, cfg.seed, beta=p.sample_noise,
                               iterations=p.rrt_iterations, max_range=p.rrt_range)
        spec_speed = next(a.speed for a in self.aog.agents if a.name == cfg.human)  # not the participant's
        self.inference = Inference(self.world.kitchen, sampler, p, speed=spec_speed, tick=cfg.tick)
        self.policy = make_policy(cfg.condition, p)

    # -- one tick -----------------------------------------------------------------------------

    def tick(self) -> list[logs.Message]:
        import time

        w, cfg = self.world, self.config
        events, w.events = w.events, []
        t0 = time.perf_counter()
        cands = candidates(w, cfg.human, idle=cfg.params.idle_candidate, other=cfg.params.other_candidate)
        self.posterior = self.inference.update(observe_agent(w, cfg.human), cands)
        self.update_seconds.append(time.perf_counter() - t0)
        self.posteriors.append(self.posterior)
        self.mind.step(self.posterior, events)
        messages = self._explain()
        self.human.act()
        self._account()
        w.step()
        for root in self.world.tasks.order_roots():
            if root not in self.order_times and w.tasks.complete(root, w.done):
                self.order_times[root] = w.t
        return messages

    def _account(self) -> None:
        w, dt = self.world, self.config.tick
        h, r = w.bodies[self.config.human], w.bodies[self.config.robot]
        if not h.busy and not h.moving:
            self.idle += dt
        if not r.busy and not r.moving:
            self.robot_idle += dt
        if self.human.erring:
            self.erring += dt

    def _explain(self) -> list[logs.Message]:
        w, cfg = self.world, self.config
        assert self.posterior is not None
        body = w.bodies[cfg.human]
        p_match = self.mind.p_match(self.posterior)
        trigger = self.policy.decide(ExplainSignals(w.t, body.last_action_time, body.busy, p_match))
        if trigger is None:
            return []
        self.policy.fired(w.t)
        rsub, rtid = self.mind.robot_goal()
        hsub, htid = self.mind.human_goal()
        c = content(w.tasks, rsub, rtid, hsub, htid, human=cfg.human)
        level = cfg.params.level
        erring = self.human.erring
        retained = self.human.receive(rsub, hsub, level)
        if hsub is not None:
            self.inference.explain(hsub)
        text = c.text(level)
        rec = ExplanationRecord(time=w.t, level=level, text=text, trigger=f"{self.policy.name}: {trigger}",
                                retained=retained, human_erring=erring, p_match=round(p_match, 4), data=c.data())
        self.explanations.append(rec)
        inferred = self.posterior.best()
        inferred_sub = inferred if inferred in w.tasks.subtasks else None
        pg_r = set(self.mind.schedule.parse_graph)
        self.snapshots.append(Snapshot(pg_r, human_parse_graph(w.tasks, pg_r, hsub, inferred_sub), inferred,
                                       set(w.fluents), c))
        return [logs.Message(tick=w.step_index, t=w.t, sender=cfg.robot, receiver=cfg.human, level=level,
                             trigger=rec.trigger, text=text,
                             data={**c.data(), "retained": retained, "levels": {str(k): c.text(k) for k in (1, 2, 3)}})]

    def done(self) -> bool:
        return self.world.finished() or self.world.t >= self.config.params.max_time - 1e-9

    # -- logging ------------------------------------------------------------------------------

    def header(self) -> logs.Header:
        aog, cfg = self.aog, self.config
        return logs.Header(
            spec=self.spec or aog.name,
            layout=logs.LayoutInfo(name=aog.name, rows=list(aog.layout.rows),
                                   stations={s.name: [tuple(c) for c in s.cells] for s in aog.layout.stations}),
            agents=[logs.AgentInfo(name=a.name, role="human" if a.name == cfg.human else
                                   "robot" if a.name == cfg.robot else "agent", speed=a.speed,
                                   start=(float(a.start[0]), float(a.start[1]))) for a in aog.agents],
            tick=cfg.tick,
            source=logs.Source(kind="simulation", tool="xcook run"),
            condition=cfg.condition, seed=cfg.seed,
            meta={"traits": vars(cfg.traits), "params": cfg.params.model_dump(),
                  "plan": self.mind.schedule.model_dump(mode="json")},
        )

    def tick_record(self, before: set[str], events: list[object]) -> logs.Tick:
        w = self.world
        agents = {}
        for name, body in w.bodies.items():
            ev = next((e for e in reversed(events) if getattr(e, "agent", None) == name), None)
            event = None
            if ev is not None:
                term = w.tasks.terminal(ev.terminal)  # type: ignore[attr-defined]
                event = logs.Interaction(kind=ev.kind, station=term.station, terminal=ev.terminal,  # type: ignore[attr-defined]
                                         object=_object_of(w, ev.terminal))  # type: ignore[attr-defined]
            action = body.activity.terminal if body.activity else ("move" if body.moving else "wait")
            agents[name] = logs.AgentState(pos=(float(body.pos[0]), float(body.pos[1])), held=w.held(name),
                                           action=action, event=event)
        extra: dict[str, object] = {}
        if self.posterior is not None:
            extra["posterior"] = {k: round(v, 4) for k, v in self.posterior.probs.items()}
            extra["p_match"] = round(self.mind.p_match(self.posterior), 4)
        return logs.Tick(tick=w.step_index, t=w.t, agents=agents, fluents_added=sorted(w.fluents - before),
                         fluents_deleted=sorted(before - w.fluents), extra=extra)

    def summary(self) -> Summary:
        w, cfg = self.world, self.config
        orders = self.world.tasks.order_roots()
        return Summary(
            spec=self.spec or self.aog.name, condition=cfg.condition, seed=cfg.seed,
            success=w.finished(),
            order_times=[round(self.order_times[o], 3) for o in orders if o in self.order_times],
            total_time=round(w.t, 3), explanations=self.explanations,
            replans=sum(1 for r in self.mind.replans if r.ok),
            replan_events=[ReplanRecord(time=r.t, reason=r.reason, ok=r.ok, makespan=r.makespan,
                                        commitments=list(r.commitments)) for r in self.mind.replans],
            idle_time=round(self.idle, 3), robot_idle_time=round(self.robot_idle, 3),
            erring_time=round(self.erring, 3), planned_makespan=self.mind.history[0].makespan,
            human={k: v for k, v in vars(cfg.traits).items()},
            inference_ms=round(float(np.median(self.update_seconds)) * 1e3, 3) if self.update_seconds else 0.0,
        )


def _object_of(world: World, tid: str) -> str | None:
    term = world.tasks.terminal(tid)
    objs = [a for a in term.label.split()[1:] if world.aog.objects.get(a) not in (None, "station", "agent")]
    return objs[0] if objs else None


def run_episode(aog: ir.AoG, config: EpisodeConfig, *, planner: Planner | None = None, spec: str = "",
                log: str | Path | None = None, report: str | Path | None = None,
                progress: bool = False) -> Summary:
    """Run one episode to the end; optionally stream its log and write an explanation report."""
    ep = Episode(aog, config, planner or default_planner(seed=config.seed), spec=spec)
    writer = logs.LogWriter(log, ep.header()) if log is not None else None
    try:
        last_report = 0.0
        while not ep.done():
            before = set(ep.world.fluents)
            messages = ep.tick()
            if writer is not None:
                writer.write(ep.tick_record(before, list(ep.world.events)))
                for m in messages:
                    writer.write(m)
            if progress and ep.world.t - last_report >= 30:
                last_report = ep.world.t
                print(f"  t = {ep.world.t:.0f} s, {len(ep.order_times)} order(s) done", file=sys.stderr)
        summary = ep.summary()
        if writer is not None:
            writer.write(logs.Outcome(tick=ep.world.step_index, t=ep.world.t, success=summary.success,
                                      order_times=summary.order_times,
                                      reason="goal reached" if summary.success else "time limit",
                                      data={"replans": summary.replans, "idle_time": summary.idle_time}))
            writer.close()
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    if report is not None:
        from xcook.render.diff import write_report

        write_report(ep, report)
    return summary
