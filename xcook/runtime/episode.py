"""One simulated episode: the world, the robot mind, simulated humans, inference, explanations.

The spec says which agents are people and which robots (``:kind``, default by name). Per tick
(Algorithm 1 around the world): infer each human's sub-task from what it did; the robots replan if
needed (a human persisting after an explanation, or a plan that became impossible) and act; per
human, the timing policy decides on an explanation - given by the first robot, about the
disparity's inferred cause - which the simulated human may take in; the humans act; the world
advances one tick. The episode ends when the goal holds ("goal reached"), at ``params.max_time``
("time limit"), when nothing has happened for ``params.stuck_time`` seconds ("stuck": no agent
moved or acted), or when nothing is left to do and the goal does not hold ("goal not reached").
The result is a :class:`Summary`; ``log`` streams an xcook-log file.
A human named in ``EpisodeConfig.players`` is played by a person (:class:`~xcook.runtime.player.Player`:
its actions come from commands pushed to it, as in ``xcook serve``) instead of a simulated human.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.logs import schema as logs
from xcook.logs.match import aog_digest
from xcook.phrasing import Speech, capitalize
from xcook.render.diff import ExplanationPicture
from xcook.runtime.explain import Content, human_parse_graph, make_policy, waiting_for
from xcook.runtime.explain import Signals as ExplainSignals
from xcook.runtime.humans import Heard, HumanTraits, SimulatedHuman, make_belief
from xcook.runtime.inference import Inference, Posterior, candidates, interacted, observe_agent
from xcook.runtime.mind import Planner, RobotMind, default_planner
from xcook.runtime.params import DEFAULT, Params
from xcook.runtime.player import Player
from xcook.runtime.sampling import make_sampler
from xcook.runtime.world import World


class ExplanationRecord(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    time: float
    level: int
    text: str
    trigger: str
    receiver: str
    retained: bool | None = Field(description="the simulated human took it in (None: a person, not known)")
    human_erring: bool | None = Field(description="the simulated human's belief was misleading it at that moment "
                                      "(None: a person, not known)")
    human_error: str = Field(description="the simulated human's belief error (ground truth, not seen by the robot)")
    p_match: float
    data: dict[str, object] = {}


class ReplanRecord(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    time: float
    reason: str
    ok: bool
    makespan: float | None
    commitments: list[tuple[str, str]]


Outcome = Literal["goal reached", "time limit", "stuck", "goal not reached"]


class Summary(BaseModel):
    """What ``xcook run --json`` prints."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    spec: str
    condition: str
    seed: int
    success: bool
    outcome: Outcome
    reason: str = Field(description="why the episode ended, in words")
    agents: dict[str, str] = Field(description="agent -> human | robot")
    order_times: list[float] = Field(description="seconds at which each order was delivered")
    total_time: float
    explanations: list[ExplanationRecord]
    replans: int
    replan_events: list[ReplanRecord]
    idle_time: float = Field(description="seconds the humans neither moved nor acted (summed over humans)")
    robot_idle_time: float = Field(description="seconds the robots neither moved nor acted (summed over robots; "
                                   "per robot in idle_by_agent)")
    idle_by_agent: dict[str, float] = Field(default_factory=dict,
                                            description="per agent, seconds it neither moved nor acted")
    erring_time: float = Field(description="seconds a simulated human's belief misled it (summed over humans)")
    misled_time: float = Field(default=0.0, description="of those, seconds it acted otherwise than it would have "
                               "without the error (not walking closer to where that human would go)")
    planned_makespan: float
    human: dict[str, object]
    inference_ms: float = Field(description="median wall time of one inference update")


@dataclass(frozen=True)
class Snapshot:
    """What the robot believed when it explained (for the report's pictures)."""

    receiver: str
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
    traits: HumanTraits = field(default_factory=HumanTraits)  # every simulated human's
    choices: dict[str, str] = field(default_factory=dict)  # Or choices the first plan must use
    tick: float = 0.1
    players: tuple[str, ...] = ()  # humans played by people (Player: commands, not a model)
    solo: bool = False  # only the players act: robots and simulated humans stand still (a participant's training)


def roles(aog: ir.AoG, spec: str = "") -> tuple[list[str], list[str]]:
    """The spec's humans and robots; an agent of no kind is an error naming it."""
    unknown = [a.name for a in aog.agents if a.kind is None]
    if unknown:
        raise XcookError(
            f"{spec or aog.name}: the runtime needs to know which agents are people and which robots: "
            f"give {', '.join(repr(n) for n in unknown)} ':kind human' or ':kind robot' in (:agents ...) "
            f"(agents named 'human' and 'robot' are that kind by default)", Kind.UNKNOWN_AGENT)
    humans = [a.name for a in aog.agents if a.kind == "human"]
    robots = [a.name for a in aog.agents if a.kind == "robot"]
    return humans, robots


@dataclass
class Episode:
    """A running episode; :func:`run_episode` drives it, tests may step it by hand."""

    aog: ir.AoG
    config: EpisodeConfig
    planner: Planner
    spec: str = ""
    world: World = field(init=False)
    mind: RobotMind = field(init=False)
    humans: dict[str, SimulatedHuman | Player] = field(init=False)
    inference: dict[str, Inference] = field(init=False)
    posteriors: dict[str, Posterior | None] = field(init=False)
    explanations: list[ExplanationRecord] = field(default_factory=list)
    snapshots: list[Snapshot] = field(default_factory=list)
    order_times: dict[str, float] = field(default_factory=dict)
    idle: float = 0.0
    robot_idle: float = 0.0
    idle_by_agent: dict[str, float] = field(default_factory=dict)
    erring: float = 0.0
    misled: float = 0.0
    update_seconds: list[float] = field(default_factory=list)
    history: list[dict[str, Posterior | None]] = field(default_factory=list)
    outcome: Outcome | None = None
    last_progress: float = 0.0

    def __post_init__(self) -> None:
        cfg = self.config
        p = cfg.params
        self.world = World(self.aog, cfg.tick)
        human_names, self.robots = roles(self.aog, self.spec)
        self.mind = RobotMind(self.world, self.planner, p, robots=self.robots, humans=human_names,
                              choices=cfg.choices)
        rng = np.random.default_rng(cfg.seed)
        unknown = [n for n in cfg.players if n not in human_names]
        if unknown:
            raise XcookError(f"{self.spec or self.aog.name}: players must be human agents of the spec "
                             f"({', '.join(human_names) or 'none'}), not {', '.join(unknown)}", Kind.UNKNOWN_AGENT)
        self.humans, self.inference, self.policies = {}, {}, {}
        for h in human_names:
            own = [s.subtask for s in self.mind.schedule.agents.get(h, [])]
            others = [s.subtask for a, slots in self.mind.schedule.agents.items() if a != h for s in slots]
            belief = make_belief(self.world, own, others, cfg.traits, rng, agent=h)
            truth = make_belief(self.world, own, others, HumanTraits(), rng, agent=h)
            self.humans[h] = (Player(self.world, h) if h in cfg.players else
                              SimulatedHuman(self.world, cfg.traits, belief, rng, name=h, truth=truth))
            sampler = make_sampler(p.sampler, self.world.kitchen, p.samples, cfg.seed, beta=p.sample_noise,
                                   iterations=p.rrt_iterations, max_range=p.rrt_range)
            # the robot assumes the spec's speed for the human (it does not know the participant's)
            speed = next(a.speed for a in self.aog.agents if a.name == h)
            self.inference[h] = Inference(self.world.kitchen, sampler, p, speed=speed, tick=cfg.tick)
            self.policies[h] = make_policy(cfg.condition, p)
        self.posteriors = dict.fromkeys(human_names)

    # -- one tick -----------------------------------------------------------------------------

    def tick(self) -> list[logs.Message]:
        import time

        w, cfg = self.world, self.config
        last, w.events = w.events, []  # the caller read the last tick's events (tick_record)
        for h, inf in self.inference.items():
            t0 = time.perf_counter()
            cands = candidates(w, h, idle=cfg.params.idle_candidate, other=cfg.params.other_candidate,
                               unready=cfg.params.unready_weight)
            self.posteriors[h] = inf.update(observe_agent(w, h, interacted=interacted(w, h, last)), cands)
            self.update_seconds.append(time.perf_counter() - t0)
        self.history.append(dict(self.posteriors))
        replans = len(self.mind.replans)
        if not cfg.solo:
            self.mind.step(self.posteriors)
        if any(r.ok for r in self.mind.replans[replans:]):
            self._new_plan()
        messages = [m for h in self.humans for m in self._explain(h)]
        for h, human in self.humans.items():
            if not cfg.solo or h in cfg.players:
                human.act()
        self._account()
        w.step()
        if w.events or any(b.moving for b in w.bodies.values()):
            self.last_progress = w.t
        for root in self.world.tasks.order_roots():
            if root not in self.order_times and w.tasks.complete(root, w.done):
                self.order_times[root] = w.t
        return messages

    def _new_plan(self) -> None:
        """The ground truth follows the robot's new plan: a human without the error would know what
        pg^r now expects of it (the simulated humans themselves learn it only from explanations)."""
        agents = self.mind.schedule.agents
        for h, human in self.humans.items():
            if human.truth is None:  # a person
                continue
            human.truth.queue = [s.subtask for s in agents.get(h, [])]
            human.truth.robot = {s.subtask for a, slots in agents.items() if a != h for s in slots}

    def _account(self) -> None:
        w, dt = self.world, self.config.tick
        for a, body in w.bodies.items():
            if not body.busy and not body.moving:
                self.idle_by_agent[a] = self.idle_by_agent.get(a, 0.0) + dt
        for h, human in self.humans.items():
            body = w.bodies[h]
            if not body.busy and not body.moving:
                self.idle += dt
            if human.erring:
                self.erring += dt
                if human.misled:
                    self.misled += dt
        for r in self.robots:
            if not w.bodies[r].busy and not w.bodies[r].moving:
                self.robot_idle += dt

    def _explain(self, h: str) -> list[logs.Message]:
        w, cfg, mind = self.world, self.config, self.mind
        post = self.posteriors[h]
        if post is None:
            return []
        body = w.bodies[h]
        disparity = mind.disparity(h, post)
        p_match = mind.p_match(h, post)
        policy = self.policies[h]
        trigger = policy.decide(ExplainSignals(w.t, body.last_action_time, body.busy, p_match, disparity,
                                               mind.evident(h)))
        if trigger is None or not self.robots or (policy.name == "mind" and mind.reading(h)):
            return []  # (the mind does not talk over its last explanation; the paper's heuristic keeps its 9.3 s)
        policy.fired(w.t)
        speaker = mind.speaker(post)
        hsub = mind.planned(h)[0]
        inferred = post.best()
        c = mind.explanation(h, post, disparity)
        level = cfg.params.level
        human = self.humans[h]
        erring = human.erring
        must_wait = tuple(x.inferred for x in c.said_causes if x.waits_for and x.inferred) if level >= 3 else ()
        text = c.text(level)
        words = len(text.split())
        said = c.sentences(level)
        lead = next((len(" ".join(said[:i + 1]).split()) for i, x in enumerate(said)
                     if c.human_subtask and c.human_goal in x), 0)
        mind.explained(h, words)
        heard = Heard(goal=c.human_subtask, others_goals=(c.robot_subtask,) if c.robot_subtask else (),
                      must_wait=must_wait, fluents=c.shown_fluents(level), text=text,
                      step=c.human_action if c.human_subtask and c.human_action else None, lead=lead)
        retained = human.receive(heard)
        if c.human_subtask is not None:
            self.inference[h].explain(c.human_subtask)
        rec = ExplanationRecord(time=w.t, level=level, text=text, trigger=f"{policy.name}: {trigger}",
                                receiver=h, retained=retained, human_erring=erring,
                                human_error=human.initial_error, p_match=round(p_match, 4), data=c.data())
        self.explanations.append(rec)
        inferred_sub = inferred if inferred in w.tasks.subtasks else None
        pg_r = set(mind.schedule.parse_graph)
        self.snapshots.append(Snapshot(h, pg_r, human_parse_graph(w.tasks, pg_r, hsub, inferred_sub), inferred,
                                       set(w.fluents), c))
        return [logs.Message(tick=w.step_index, t=w.t, sender=speaker, receiver=h, level=level,
                             trigger=rec.trigger, text=text,
                             data={**c.data(), "retained": retained, "levels": {str(k): c.text(k) for k in (1, 2, 3)}})]

    def done(self) -> bool:
        w, p = self.world, self.config.params
        if self.outcome is None:
            if w.finished():
                self.outcome = "goal reached"
            elif w.t >= p.max_time - 1e-9:
                self.outcome = "time limit"
            elif not w.running and not w.tasks.remaining(w.done):
                self.outcome = "goal not reached"
            elif w.t - self.last_progress >= p.stuck_time - 1e-9:
                self.outcome = "stuck"
        return self.outcome is not None

    def pictures(self) -> list[ExplanationPicture]:
        """The explanations as plain data for :func:`xcook.render.diff.write_report`."""
        out = []
        for i, (rec, snap) in enumerate(zip(self.explanations, self.snapshots, strict=True), start=1):
            c = snap.content
            wrong = {c.cause.fluent: bool(c.cause.truth)} if c.cause and c.cause.fluent else {}
            out.append(ExplanationPicture(
                index=i, time=rec.time, level=rec.level, text=rec.text, trigger=rec.trigger,
                receiver=snap.receiver, texts={str(k): c.text(k) for k in (1, 2, 3)}, inferred=snap.inferred,
                expected=c.human_subtask, pg_robot=frozenset(snap.pg_robot), pg_human=frozenset(snap.pg_human),
                before=frozenset(snap.fluents),
                after=frozenset((snap.fluents - set(c.after_delete)) | set(c.after_add)),
                title=capitalize(c.human_action_text) or "no expected action", wrong=wrong))
        return out

    def reason(self) -> str:
        w, p = self.world, self.config.params
        if self.outcome == "time limit":
            return f"time limit: {p.max_time:g} s reached with {len(w.tasks.remaining(w.done))} sub-task(s) left"
        if self.outcome == "stuck":
            waiting = ", ".join(f"{a} ({self._waiting(a)})" for a in w.bodies)
            return f"stuck: no agent moved or acted for {p.stuck_time:g} s; {waiting}"
        if self.outcome == "goal not reached":
            return "goal not reached: every sub-task is finished or excluded but the goal does not hold"
        return "goal reached" if self.outcome else "running"

    def _waiting(self, agent: str) -> str:
        w = self.world
        sid, tid = self.mind.goal(agent) if agent in self.robots else (self.humans[agent].current, None)
        if sid is None:
            return "nothing to do"
        tid = tid or w.tasks.next_terminal(sid, w.done)
        why = waiting_for(w, Speech(w.aog, speaker=agent), sid, tid, agent,
                          {s: self.mind.owner(s) for s in w.tasks.subtasks})
        label = w.tasks.subtasks[sid].label
        return f"{label}: waiting {why}" if why else f"{label}"

    # -- logging ------------------------------------------------------------------------------

    def header(self) -> logs.Header:
        aog, cfg = self.aog, self.config
        return logs.Header(
            spec=self.spec or aog.name, aog=aog_digest(aog),
            layout=logs.LayoutInfo(name=aog.name, rows=list(aog.layout.rows),
                                   stations={s.name: [tuple(c) for c in s.cells] for s in aog.layout.stations}),
            agents=[logs.AgentInfo(name=a.name, role=a.kind or "agent", speed=a.speed,
                                   start=(float(a.start[0]), float(a.start[1]))) for a in aog.agents],
            tick=cfg.tick,
            source=logs.Source(kind="simulation", tool="xcook run"),
            condition=cfg.condition, seed=cfg.seed,
            meta={"traits": vars(cfg.traits), "params": cfg.params.model_dump(),
                  "plan": self.mind.history[0].model_dump(mode="json"), "choices": dict(cfg.choices)},
        )

    def tick_record(self, before: set[str], events: list[object], replans: int = 0) -> logs.Tick:
        """The tick just stepped; ``replans``: how many replans the mind had before it (new ones
        are recorded with their plans, for replay)."""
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
        first = next(iter(self.humans), None)
        post = self.posteriors.get(first) if first is not None else None
        if post is not None and first is not None:
            extra["posterior"] = {k: round(v, 4) for k, v in post.probs.items()}
            extra["p_match"] = round(self.mind.p_match(first, post), 4)
        if events:  # all of them, in order (an agent may start and finish actions on one tick)
            extra["events"] = [[e.kind, e.agent, e.terminal] for e in events]  # type: ignore[attr-defined]
        new = [r for r in self.mind.replans[replans:] if r.ok]
        failed = [r for r in self.mind.replans[replans:] if not r.ok]
        if failed:  # the plan stays, but the disparities were reset (replay does the same)
            extra["replan_failed"] = failed[-1].reason
        if new:
            extra["replan"] = {"reason": new[-1].reason, "plan": self.mind.schedule.model_dump(mode="json")}
        return logs.Tick(tick=w.step_index, t=w.t, agents=agents, fluents_added=sorted(w.fluents - before),
                         fluents_deleted=sorted(before - w.fluents), extra=extra)

    def summary(self) -> Summary:
        w, cfg = self.world, self.config
        orders = self.world.tasks.order_roots()
        return Summary(
            spec=self.spec or self.aog.name, condition=cfg.condition, seed=cfg.seed,
            success=self.outcome == "goal reached", outcome=self.outcome or "time limit", reason=self.reason(),
            agents={a.name: a.kind or "agent" for a in self.aog.agents},
            order_times=[round(self.order_times[o], 3) for o in orders if o in self.order_times],
            total_time=round(w.t, 3), explanations=self.explanations,
            replans=sum(1 for r in self.mind.replans if r.ok),
            replan_events=[ReplanRecord(time=r.t, reason=r.reason, ok=r.ok, makespan=r.makespan,
                                        commitments=list(r.commitments)) for r in self.mind.replans],
            idle_time=round(self.idle, 3), robot_idle_time=round(self.robot_idle, 3),
            idle_by_agent={a.name: round(self.idle_by_agent.get(a.name, 0.0), 3) for a in self.aog.agents},
            erring_time=round(self.erring, 3), misled_time=round(self.misled, 3),
            planned_makespan=self.mind.history[0].makespan,
            human={k: v for k, v in vars(cfg.traits).items()},
            inference_ms=round(float(np.median(self.update_seconds)) * 1e3, 3) if self.update_seconds else 0.0,
        )


def _object_of(world: World, tid: str) -> str | None:
    term = world.tasks.terminal(tid)
    objs = [a for a in term.label.split()[1:] if world.aog.objects.get(a) not in (None, "station", "agent")]
    return objs[0] if objs else None


def run_episode(aog: ir.AoG, config: EpisodeConfig, *, planner: Planner | None = None, spec: str = "",
                log: str | Path | None = None) -> Summary:
    """Run one episode to the end; optionally stream its log."""
    return play(Episode(aog, config, planner or default_planner(seed=config.seed), spec=spec), log=log)


def play(ep: Episode, *, log: str | Path | None = None, every: float = 30.0,
         progress: Callable[[Episode], None] | None = None) -> Summary:
    """Play ``ep`` to the end, streaming its log to ``log``; ``progress(ep)`` is called every ``every``
    seconds of the episode (the caller reports it). Its pictures (:meth:`Episode.pictures`) are the
    caller's to write."""
    writer = logs.LogWriter(log, ep.header()) if log is not None else None
    try:
        last = 0.0
        while not ep.done():
            before, replans = set(ep.world.fluents), len(ep.mind.replans)
            messages = ep.tick()
            if writer is not None:
                writer.write(ep.tick_record(before, list(ep.world.events), replans))
                for m in messages:
                    writer.write(m)
            if progress is not None and ep.world.t - last >= every:
                last = ep.world.t
                progress(ep)
        summary = ep.summary()
        if writer is not None:
            writer.write(logs.Outcome(tick=ep.world.step_index, t=ep.world.t, success=summary.success,
                                      order_times=summary.order_times, reason=summary.reason,
                                      data={"outcome": summary.outcome, "replans": summary.replans,
                                            "idle_time": summary.idle_time}))
            writer.close()
    except BaseException:
        if writer is not None:
            writer.abort()
        raise
    return summary
