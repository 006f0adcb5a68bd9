"""Replaying a recorded log: the human mind inference over what a person actually did.

The recorded trajectory is taken as it happened (positions are placed, not simulated). Each tick,
the candidate sub-tasks of the inferred player come from the spec's AoG and the recorded state,
and :class:`~xcook.runtime.inference.Inference` updates its posterior from the player's recent
trajectory. Two sources of candidates:

* **terminal events** (logs written by ``xcook run``): events that name AoG terminals are applied to
  a :class:`~xcook.runtime.world.World` (``force``), and the candidates are the sub-tasks available
  in that world (:func:`~xcook.runtime.inference.candidates`);
* **held objects and station kinds** (imported logs, e.g. Overcooked, whose events name stations, not
  terminals): each AoG sub-task is read as a *template*, the sequence of stations its actions
  happen at and what the agent holds before each; a template is a candidate when what the player
  holds matches one of its steps and the recorded objects allow the step (a pot that is not full
  for an onion, a cooking or ready soup for a dish, an object on a counter to pick up), and its
  target is that step's station. Templates keep their identity across steps, so the posterior
  carries the sub-task the player is in from one interaction to the next.

Per tick the result has the posterior over candidates and ``next_target``: the probability of
each station kind being the target of the player's next interaction.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.special import logsumexp

from xcook.compiler import ir
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import Kind, XcookError
from xcook.evaluation.baselines import EPS, Markov, Track, kind_distances, tracks_of
from xcook.logs.schema import AgentState, Log
from xcook.runtime.dtw import dtw_energy
from xcook.runtime.explain import Signals, content, human_parse_graph, make_policy
from xcook.runtime.inference import IDLE, Candidate, Inference, Posterior, candidates
from xcook.runtime.mind import RobotMind
from xcook.runtime.params import Params
from xcook.runtime.sampling import make_sampler, timed
from xcook.runtime.tasks import build_task_model
from xcook.runtime.world import Kitchen, World
from xcook.solvers.schedule import Schedule

HOLD_AFTER = {"place": None, "put-in-pot": None, "deliver": None, "scoop": "soup"}
NOT_INTERACTIVE = frozenset({"cook"})  # 2019 rules: the pot starts cooking by itself
OFF = "off:"  # off-task candidates (Params.off_task): an interaction with a station kind outside the sub-tasks


@dataclass(frozen=True)
class Step:
    station: str
    kind: str  # station kind
    action: str
    held: str | None  # what the agent holds before the step (object type)


@dataclass(frozen=True)
class Template:
    id: str
    label: str
    steps: tuple[Step, ...]
    terminals: frozenset[str] = frozenset()
    agents: frozenset[str] = frozenset()  # who can carry it out (the AoG's agents of its actions)


def templates(aog: ir.AoG, station_kinds: dict[str, str]) -> list[Template]:
    """The AoG's sub-tasks as station sequences, one per distinct (method, stations)."""
    tasks = build_task_model(aog)
    seen: dict[tuple[str, tuple[Step, ...]], Template] = {}
    for st in tasks.subtasks.values():
        held: str | None = None
        steps = []
        for tid in st.terminals:
            term = tasks.terminal(tid)
            if term.action in NOT_INTERACTIVE or term.station is None:
                continue
            steps.append(Step(term.station, station_kinds.get(term.station, term.station), term.action, held))
            if term.action == "pick":
                obj = next((a for a in term.args if a in aog.objects), None)
                held = aog.objects.get(obj, obj) if obj else None
            else:
                held = HOLD_AFTER.get(term.action, held)
        if not steps:
            continue
        method = st.label.split(" ")[0]
        key = (method, tuple(steps))
        if key not in seen:
            stations = ">".join(s.station for s in steps)
            seen[key] = Template(f"{method}[{stations}]", f"{method} ({stations})", tuple(steps),
                                 frozenset(st.terminals), frozenset(st.agents))
        else:
            old = seen[key]
            seen[key] = Template(old.id, old.label, old.steps, old.terminals, old.agents | st.agents)
    return list(seen.values())


@dataclass
class TemplateCandidates:
    """Candidates of a player from what it holds and the recorded objects (imported logs)."""

    templates: list[Template]
    station_cells: dict[str, list[tuple[int, int]]]

    def __call__(self, held: str | None, objects: dict[str, str], agent: str | None = None,
                 coming: int = 0) -> tuple[list[Candidate], dict[str, str]]:
        """The candidates, and for those whose step's precondition does not hold yet, why (the
        blocked action: a person often walks to the pot before the soup is on, so they stay
        candidates, down-weighted)."""
        out: list[Candidate] = []
        blocked: dict[str, str] = {}
        for tpl in self.templates:
            if agent is not None and tpl.agents and agent not in tpl.agents:
                continue  # the layout keeps this player from it (forced coordination)
            for k, step in enumerate(tpl.steps):
                if step.held == held:
                    out.append(Candidate(tpl.id, tpl.label, step.station, tpl.terminals))
                    nxt = tpl.steps[k + 1] if k + 1 < len(tpl.steps) else None
                    # blocked: this step cannot happen yet, or the pot step after it cannot
                    if not self._allowed(step, nxt, objects, coming):
                        blocked[tpl.id] = step.action
                    elif nxt is not None and nxt.kind == "pot" and not self._allowed(nxt, None, objects, coming):
                        blocked[tpl.id] = nxt.action
                    break
        return out, blocked

    def _allowed(self, step: Step, nxt: Step | None, objects: dict[str, str], coming: int = 0) -> bool:
        """``coming``: onions the other players carry, counted as on their way into the pot (the
        partner's held object is part of the joint state a person plans with)."""
        cells = [f"{r},{c}" for r, c in self.station_cells.get(step.station, [])]
        if step.action == "pick" and step.kind == "counter":  # something of the right type lies there
            want = {"put-in-pot": "onion", "scoop": "dish"}.get(nxt.action if nxt else "")
            return want is None or any(objects.get(c, "").split(":")[0] == want for c in cells)
        soups = [_soup(objects.get(c)) for c in cells]
        if step.action == "put-in-pot":  # a pot with room for an onion
            return any(s is None or (s[1] == "idle" and s[0] + coming < 3) for s in soups)
        if step.action == "scoop":  # a soup that cooks or is ready, or will once the partner's onions are in
            return any(s is not None and (s[1] in ("cooking", "ready") or s[0] + coming >= 3) for s in soups)
        return True


def _lse(values: Iterable[float]) -> float:
    """log sum exp of a few floats (scipy's is slow for short lists, and this runs every tick)."""
    vals = list(values)
    m = max(vals)
    return m + math.log(sum(math.exp(v - m) for v in vals))


def _soup(thing: str | None) -> tuple[int, str] | None:
    if not thing or not thing.startswith("soup:"):
        return None
    _, count, status = (thing.split(":") + ["", ""])[:3]
    return (int(count) if count.isdigit() else 0, status)


@dataclass(frozen=True)
class Evidence:
    """What replay adds to the inference engine for recorded logs (documented in docs/logs.md).

    ``weights``: prior weight of each template (the AoG's Or-branch probabilities, refitted per
    layout on train logs by :func:`fit_weights`): new and switching mass goes to candidates in
    proportion to them. ``blocked``: factor for a candidate whose step cannot happen yet
    (``blocked_by``: per blocked action, fitted per layout by :func:`fit_blocked`).
    ``facing``: likelihood factor for the candidate whose target station the player stands next to
    and faces (the recorded orientation is evidence of the coming interaction)."""

    weights: dict[str, float] = field(default_factory=dict)
    blocked: float = 0.3
    blocked_by: dict[str, float] = field(default_factory=dict)
    facing: float = 4.0


class CachedInference(Inference):
    """The inference engine with the DTW energies memoised per (tick, station), so that parameters
    that do not change the energies (T, switching) can be refitted without recomputing DTW; with
    the prior weights and facing evidence of :class:`Evidence`.

    With ``params.evidence == "progress"`` the filter is an HMM over the candidates: the goal is
    re-drawn from the weighted prior with probability ``redecide_probability`` on the tick after
    each of the player's interactions (a transition of the AoG: which sub-task step follows, given
    what is held; ``kind_prior`` makes it conditional on the last interaction too) and with
    ``switch_probability`` on other ticks; the evidence of a tick is that of the newest step only
    (``-progress_beta (d(now) - d(previous))``, ``distances``), and facing multiplies the current
    prediction without being accumulated."""

    def __init__(self, *args: object, cache: dict[tuple[int, str], np.ndarray] | None = None,
                 evidence: Evidence | None = None, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.cache = cache if cache is not None else {}
        self.evidence = evidence or Evidence()
        self.tick_index = 0
        self.faced: str | None = None
        self.blocked: dict[str, str] = {}
        self.redecide = False  # the player interacted on the previous tick
        self.kind_prior: dict[str, float] | None = None  # P(next kind | held, last kind) on this tick
        self.station_kind: dict[str, str] = {}
        self.distances: dict[str, dict[tuple[int, int], int]] | None = None  # station -> cell -> steps
        self.prev_cell: tuple[int, int] | None = None

    def _weight(self, cid: str) -> float:
        w = self.evidence.weights.get(cid, 1.0)
        why = self.blocked.get(cid)
        if why is None:
            return w
        return w * self.evidence.blocked_by.get(why, self.evidence.blocked)

    def _weights(self, cands: list[Candidate]) -> np.ndarray:
        off = np.array([c.id.startswith(OFF) for c in cands])
        if off.any() and not off.all():
            on = [c for c in cands if not c.id.startswith(OFF)]
            rest = [c for c in cands if c.id.startswith(OFF)]
            kp = self.kind_prior or {}
            r = np.array([kp.get(self.station_kind.get(c.station or "", ""), 1.0) for c in rest], dtype=float)
            r = r / r.sum() if r.sum() > 0 else np.full(len(rest), 1.0 / len(rest))
            mass = self.params.off_task
            wo, wr = iter((1 - mass) * self._weights(on)), iter(mass * r)
            return np.array([next(wr) if o else next(wo) for o in off])
        w = np.array([self._weight(c.id) for c in cands], dtype=float)
        if self.kind_prior is not None:  # P(kind | context), shared within a kind by template weight
            kinds = [self.station_kind.get(c.station or "", c.station or "") for c in cands]
            tw = np.array([self.evidence.weights.get(c.id, 1.0) for c in cands], dtype=float)
            total: dict[str, float] = {}
            for k, x in zip(kinds, tw, strict=True):
                total[k] = total.get(k, 0.0) + x
            w = w * np.array([self.kind_prior.get(k, 0.0) / total[k] for k in kinds])
        return w / w.sum() if w.sum() > 0 else np.full(len(cands), 1.0 / len(cands))

    def _prior(self, cands: list[Candidate]) -> dict[str, float]:
        """As the engine's, with new and switching mass shared by weight instead of uniformly."""
        return self._mix(cands, self.params.switch_probability)

    def _mix(self, cands: list[Candidate], eps: float) -> dict[str, float]:
        w = self._weights(cands)
        old = {c.id: self.logp[c.id] for c in cands if c.id in self.logp}
        lost = max(0.0, 1.0 - float(np.exp(_lse(old.values())))) if old else 1.0
        prior = {}
        for c, wc in zip(cands, w, strict=True):
            p = (float(np.exp(old[c.id])) if c.id in old else 0.0) + lost * wc
            prior[c.id] = float(np.log((1 - eps) * p + eps * wc + 1e-300))
        return prior

    def observe(self, t: float, pos: tuple[float, float] | np.ndarray, cands: list[Candidate],
                action: str | None = None) -> Posterior:
        if self.params.evidence != "progress" or self.distances is None:
            return super().observe(t, pos, cands, action)
        self.t = t
        p = self.params
        logp = self._mix(cands, p.redecide_probability if (self.redecide or not self.logp) else p.switch_probability)
        self.cands = {c.id: c for c in cands}
        cell = (int(round(float(pos[0]))), int(round(float(pos[1]))))
        prev = self.prev_cell
        if prev is not None and cell != prev and p.progress_beta > 0:
            for c in cands:
                d = self.distances.get(c.id) or self.distances.get(c.station or "")
                if d is not None and cell in d and prev in d:
                    logp[c.id] -= p.progress_beta * (d[cell] - d[prev])
        self.prev_cell = cell
        z = _lse(logp.values())
        self.logp = {c: v - z for c, v in logp.items()}
        return self.posterior()

    def posterior(self) -> Posterior:
        if self.params.evidence != "progress" or self.faced is None:
            return super().posterior()
        bonus = float(np.log(self.params.facing_likelihood))
        logp = {c: v + (bonus if self.cands[c].station == self.faced else 0.0) for c, v in self.logp.items()}
        z = _lse(logp.values())
        probs = {c: float(np.exp(v - z)) for c, v in logp.items()}
        stations: dict[str, float] = {}
        for cid, pr in probs.items():
            key = self.cands[cid].station or IDLE
            stations[key] = stations.get(key, 0.0) + pr
        return Posterior(self.t, probs, stations, {c: self.cands[c].label for c in probs})

    def likelihood(self, cand: Candidate, obs: np.ndarray) -> float:
        bonus = float(np.log(self.evidence.facing)) if cand.station is not None and cand.station == self.faced else 0.0
        return self._dtw_term(cand, obs) + bonus

    def _dtw_term(self, cand: Candidate, obs: np.ndarray) -> float:
        """The engine's trajectory term, log sum_k w_k exp(-DTW(o, s_k) / T), with the energies
        cached (the sampler's paths may come weighted, (polyline, frequency), or plain)."""
        key = (self.tick_index, cand.station or "")
        hit = self.cache.get(key)
        if hit is None:
            start = obs[0]
            if cand.station is None:
                weighted = [(np.repeat(start[None, :], len(obs), axis=0), 1.0)]
            else:
                cell = self.kitchen.nearest_floor(start)
                step = self.speed * self.tick
                raw = self.sampler.paths(cell, cand.station)
                pairs = [item if isinstance(item, tuple) else (item, 1.0 / len(raw)) for item in raw]
                weighted = [(timed(p, start, step, len(obs)), float(w)) for p, w in pairs]
            hit = np.array([[dtw_energy(obs, s), w] for s, w in weighted])
            self.cache[key] = hit
        return float(logsumexp(-hit[:, 0] / self.params.temperature, b=hit[:, 1]))


@dataclass
class TickResult:
    tick: int
    t: float
    source_step: int | None
    posterior: dict[str, float]  # candidate label -> probability
    next_target: dict[str, float]  # station kind -> probability
    event: str | None = None  # the player's actual interaction on this tick: "kind@station_kind"


@dataclass
class Decision:
    """An explanation the policy would give at this point of the recorded episode."""

    tick: int
    t: float
    trigger: str
    text: str
    expected: str | None  # the sub-task the plan expects of the player (None: no plan in the log)
    inferred: str | None  # the most probable candidate
    pg_robot: list[str] = field(default_factory=list)
    pg_human: list[str] = field(default_factory=list)


@dataclass
class ReplayResult:
    player: str
    kinds: list[str]
    ticks: list[TickResult] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list)
    seconds: float = 0.0
    mode: str = "templates"
    policy: str = "mind"


def load_aog(spec: str | Path) -> ir.AoG:
    return compile_file(spec).aog


def _uses_terminals(log: Log) -> bool:
    return any(st.event is not None and st.event.terminal for tk in log.ticks for st in tk.agents.values())


def replay(aog: ir.AoG, log: Log, player: str | None = None, params: Params | None = None, *, seed: int = 0,
           track: Track | None = None, cache: dict[tuple[int, str], np.ndarray] | None = None,
           evidence: Evidence | None = None, policy: str = "mind",
           kind_prior: np.ndarray | None = None) -> ReplayResult:
    """Run the human mind inference over the recorded trajectory of ``player``. ``kind_prior``:
    per tick, P(next interaction's station kind) over ``track.kinds`` given the context (evidence
    "progress": the transition prior the goal is re-drawn from after each interaction)."""
    params = (params or Params()).for_layout(log.header.layout.name)
    names = log.header.agent_names()
    humans = [a.name for a in log.header.agents if a.role == "human"]
    player = player or (humans[0] if humans else names[0])
    if player not in names:
        raise XcookError(f"{log.path}: no agent {player!r} (agents: {', '.join(names)})", Kind.BAD_VALUE)
    if track is None:
        track = tracks_of(log, [player])[0]
    kinds = track.kinds
    station_kinds = dict(log.header.layout.station_kinds)
    for station in aog.layout.stations:
        station_kinds.setdefault(station.name, station.name)
    kitchen = Kitchen(aog)
    sampler = make_sampler(params.sampler, kitchen, params.samples, seed, beta=params.sample_noise,
                           iterations=params.rrt_iterations, max_range=params.rrt_range)
    info = next((a for a in log.header.agents if a.name == player), None)
    speed = info.speed if info and info.speed else next((a.speed for a in aog.agents if a.name == player), 1.0)
    engine = CachedInference(kitchen, sampler, params, speed=speed, tick=log.header.tick, cache=cache,
                             evidence=evidence)
    terminal_mode = _uses_terminals(log)
    off_task: list[Candidate] = []
    if params.evidence == "progress" and not terminal_mode:
        engine.distances = kind_distances(log, by_station=True)
        engine.station_kind = station_kinds
        if params.off_task > 0:  # one per reachable kind, at its first station, its distance the kind's
            by_kind = kind_distances(log)
            for kind in kinds:
                rep = next((s for s, k in station_kinds.items() if k == kind and s in engine.distances), None)
                if rep is not None:
                    off_task.append(Candidate(f"{OFF}{kind}", f"other ({kind})", rep))
                    engine.distances[f"{OFF}{kind}"] = by_kind[kind]
    world = World(aog, tick=log.header.tick) if terminal_mode else None
    cells = {s.name: [(int(c[0]), int(c[1])) for c in s.cells] for s in aog.layout.stations}
    cell_station = {c: name for name, cs in cells.items() for c in cs}
    source = TemplateCandidates(templates(aog, station_kinds), cells)
    out = ReplayResult(player=player, kinds=kinds, mode="terminals" if terminal_mode else "templates", policy=policy)
    timing = make_policy(policy, params)
    plan_data = log.header.meta.get("plan")
    robot = next((a.name for a in log.header.agents if a.role == "robot"), None)
    # the run's disparity test and explanation content, over the plan the log holds (header, replans)
    mind = _plan_reader(world, plan_data, params, robot, player)
    last_action = 0.0
    started = time.perf_counter()
    for i, tk in enumerate(log.ticks):
        st = tk.agents.get(player)
        pos = st.pos if st is not None else track.positions[i]
        engine.tick_index = i
        if world is not None:
            for name, other in tk.agents.items():
                if name in world.bodies:
                    world.place_agent(name, (float(other.pos[0]), float(other.pos[1])))
            cands = candidates(world, player, idle=params.idle_candidate)
        else:
            cands, engine.blocked = source(track.held[i], track.objects[i], player, track.coming[i])
            cands = cands + off_task
            engine.faced = _faced(st, cell_station) if st is not None else None
            prev = log.ticks[i - 1].agents.get(player) if i else None
            engine.redecide = prev is not None and prev.event is not None and prev.event.kind != "noop"
            if kind_prior is not None:
                engine.kind_prior = dict(zip(kinds, (float(x) for x in kind_prior[i]), strict=True))
        action = st.action if (st is not None and world is not None and st.action in aog.index) else None
        post = engine.observe(tk.t, pos, cands, action) if cands else None
        if st is not None and (st.event is not None and st.event.kind != "noop"):
            last_action = tk.t
        if isinstance(tk.extra.get("replan"), dict):  # the run replanned: its new plan, as the log says
            plan_data = tk.extra["replan"].get("plan", plan_data)
            if mind is not None and isinstance(plan_data, dict):
                mind.schedule = Schedule.model_validate(plan_data)
                mind.disparities = dict.fromkeys(mind.humans)
        if post is not None and policy != "control":
            plan = _planned(plan_data, player)
            pg_r = set(plan_data.get("parse_graph", [])) if isinstance(plan_data, dict) else set()
            expected = next((sid for sid in plan if world is None or not world.tasks.finished(sid, world.done)), None)
            disparity = None
            if mind is not None:
                expected = mind.planned(player)[0]
                disparity = mind.disparity(player, post)
                p_match = mind.p_match(player, post)
            else:
                p_match = post.prob({expected}) if expected else max(post.probs.values())
            trigger = timing.decide(Signals(tk.t, last_action, bool(action), p_match, disparity))
            if trigger is not None:
                timing.fired(tk.t)
                robot_plan = _planned(plan_data, robot) if robot else []
                out.decisions.append(_decision(tk.tick, tk.t, trigger, post, expected, world, pg_r, player,
                                               params.level, robot, robot_plan))
        out.ticks.append(_result(tk.tick, tk.t, tk.source_step, post, kinds, station_kinds,
                                 st.event.kind + "@" + (st.event.station_kind or "?")
                                 if st is not None and st.event is not None else None))
        if world is not None:
            for name, other in tk.agents.items():
                ev = other.event
                if ev is not None and ev.terminal and ev.terminal in aog.index and ev.kind in ("finish", "done"):
                    world.force(name, ev.terminal)
    out.seconds = time.perf_counter() - started
    return out


def _plan_reader(world: World | None, plan: object, params: Params, robot: str | None,
                 player: str) -> RobotMind | None:
    """The robot mind over the logged plan (it never plans: the log's replans replace its plan)."""
    if world is None or not isinstance(plan, dict):
        return None
    schedule = Schedule.model_validate(plan)
    return RobotMind(world, lambda *_: schedule, params, robots=[robot] if robot else [], humans=[player])


def _planned(plan: object, player: str) -> list[str]:
    """The sub-tasks the logged plan gives the player, in order (none for imported logs)."""
    if not isinstance(plan, dict):
        return []
    steps = plan.get("agents", {}).get(player, [])
    return [s["subtask"] for s in steps if isinstance(s, dict) and "subtask" in s]


def _decision(tick: int, t: float, trigger: str, post: Posterior, expected: str | None, world: World | None,
              pg_r: set[str], player: str, level: int, robot: str | None = None,
              robot_plan: list[str] | None = None) -> Decision:
    inferred = post.best()
    if world is not None:
        tasks = world.tasks
        tid = tasks.next_terminal(expected, world.done) if expected in tasks.subtasks else None
        rsub = next((s for s in robot_plan or [] if s in tasks.subtasks and not tasks.finished(s, world.done)
                     and not tasks.dead(s, world.begun)), None)
        rtid = tasks.next_terminal(rsub, world.done) if rsub is not None else None
        text = content(world, robot or "robot", rsub, rtid, player, expected, tid).text(level)
        inferred_sub = inferred if inferred in tasks.subtasks else None
        pg_h = human_parse_graph(tasks, pg_r, expected, inferred_sub) if pg_r else set()
        return Decision(tick, t, trigger, text, expected, inferred, sorted(pg_r), sorted(pg_h))
    label = post.labels.get(inferred, inferred)
    text = f"I think you are doing {label}; tell me if not."
    return Decision(tick, t, trigger, text, expected, label)


def _faced(st: AgentState, cell_station: dict[tuple[int, int], str]) -> str | None:
    if st.facing is None:
        return None
    cell = (int(round(st.pos[0] + st.facing[0])), int(round(st.pos[1] + st.facing[1])))
    return cell_station.get(cell)


def _result(tick: int, t: float, source_step: int | None, post: Posterior | None, kinds: list[str],
            station_kinds: dict[str, str], event: str | None) -> TickResult:
    if post is None:
        return TickResult(tick, t, source_step, {}, {k: 1.0 / len(kinds) for k in kinds}, event)
    nt = dict.fromkeys(kinds, 0.0)
    for station, p in post.stations.items():
        kind = station_kinds.get(station, station)
        if kind in nt:
            nt[kind] += p
    z = sum(nt.values())
    if z <= 0:
        nt = {k: 1.0 / len(kinds) for k in kinds}
    else:
        nt = {k: v / z for k, v in nt.items()}
    labels = {post.labels.get(c, c): p for c, p in post.probs.items()}
    return TickResult(tick, t, source_step, labels, nt, event)


class MindPredictor:
    """xcook's human mind inference as a next-interaction predictor (for ``xcook evaluate``)."""

    name = "xcook"

    def __init__(self, aogs: dict[str, ir.AoG], logs: dict[str, Log], params: Params | None = None,
                 seed: int = 0, *, facing: float = Evidence.facing, blocked: float = Evidence.blocked) -> None:
        self.aogs = aogs  # layout -> AoG
        self.logs = logs  # track.log -> Log
        self.params = params or Params()
        self.seed = seed
        self.caches: dict[tuple[str, str, int], dict[tuple[int, str], np.ndarray]] = {}
        self.weights: dict[str, dict[str, float]] = {}
        self.blocked_by_layout: dict[str, dict[str, float]] = {}
        self.fit_blocked = True
        self.transition = True  # evidence "progress": condition the prior on the last interaction
        self.markov = Markov()
        self.facing = facing
        self.blocked = blocked
        self.seconds = 0.0
        self.ticks = 0

    def fit(self, tracks: list[Track]) -> None:
        """Per layout, the templates' prior weights (the AoG's Or-branch probabilities) from the
        train tracks; T, switching and window come from ``xcook fit`` (``--params``)."""
        self.markov.fit(tracks)
        groups: dict[str, list[Track]] = {}
        for tr in tracks:
            groups.setdefault(tr.layout, []).append(tr)
        for lay, group in groups.items():
            aog = self.aogs.get(lay)
            if aog is None:
                continue
            kinds = dict(self.logs[group[0].log].header.layout.station_kinds)
            tpls = templates(aog, kinds)
            self.weights[lay] = fit_weights(tpls, group)
            if self.fit_blocked:
                cells = {st.name: [(int(c[0]), int(c[1])) for c in st.cells] for st in aog.layout.stations}
                self.blocked_by_layout[lay] = fit_blocked(TemplateCandidates(tpls, cells), group)

    def predict(self, track: Track) -> np.ndarray:
        aog = self.aogs.get(track.layout)
        if aog is None:
            raise XcookError(f"no spec for layout {track.layout!r}", Kind.IO)
        params = self.params.for_layout(track.layout)
        key = (track.log, track.player, _window_ticks(params, self.logs[track.log].header.tick))
        cache = self.caches.setdefault(key, {})
        floor = params.blocked_floor
        blocked_by = {k: max(v, floor) for k, v in self.blocked_by_layout.get(track.layout, {}).items()}
        ev = Evidence(self.weights.get(track.layout, {}), max(self.blocked, floor), blocked_by, self.facing)
        table = self.markov.table(track) if params.evidence == "progress" and self.transition else None
        res = replay(aog, self.logs[track.log], track.player, self.params, seed=self.seed, track=track, cache=cache,
                     evidence=ev, kind_prior=table)
        self.seconds += res.seconds
        self.ticks += len(res.ticks)
        probs = np.array([[r.next_target.get(k, 0.0) for k in track.kinds] for r in res.ticks])
        return (1 - EPS) * probs + EPS / probs.shape[1]


def fit_weights(tpls: list[Template], tracks: list[Track], alpha: float = 1.0) -> dict[str, float]:
    """How often each template's consecutive steps (station kind a, then kind b while holding h)
    occur in the tracks' interactions, add-``alpha`` smoothed, normalised to mean 1: the maximum
    likelihood Or-branch probabilities of the AoG, per layout."""
    counts = dict.fromkeys((t.id for t in tpls), 0.0)
    pairs: dict[tuple[str | None, str | None, str], list[str]] = {}
    for t in tpls:
        prev: str | None = None
        for k, step in enumerate(t.steps):
            if k or len(t.steps) == 1:  # a step taken after the first tells templates apart
                pairs.setdefault((prev, step.held, step.kind), []).append(t.id)
            prev = step.kind
    for tr in tracks:
        last: str | None = None
        for i, _kind, station_kind in tr.events:
            held = tr.held[i]
            ids = pairs.get((last, held, station_kind), [])
            for tid in ids:
                counts[tid] += 1.0 / len(ids)
            last = station_kind
    total = sum(counts.values()) + alpha * len(counts)
    return {tid: (c + alpha) * len(counts) / total for tid, c in counts.items()}


def fit_blocked(source: TemplateCandidates, tracks: list[Track], lo: float = 0.02) -> dict[str, float]:
    """How much less often people pursue a candidate whose step cannot happen yet, per blocked
    action: at the start of every segment (after each interaction), the rate at which blocked
    candidates turn out to be the one taken, relative to the rate of unblocked ones (credit shared
    among candidates whose target kind is the kind actually interacted with next). Clipped to
    [lo, 1]."""
    kind_of = {name: name for name in source.station_cells}
    for tpl in source.templates:
        for step in tpl.steps:
            kind_of[step.station] = step.kind
    offered: dict[str, float] = {}  # "" = unblocked, else the blocked action
    chosen: dict[str, float] = {}
    for tr in tracks:
        starts = [0] + [i + 1 for i, _k, _s in tr.events if i + 1 < len(tr.ticks)]
        for i in starts:
            if tr.target[i] is None:
                continue
            cands, blocked = source(tr.held[i], tr.objects[i], tr.player, tr.coming[i])
            match = [c for c in cands if kind_of.get(c.station or "", "") == tr.target[i]]
            for c in cands:
                b = blocked.get(c.id, "")
                offered[b] = offered.get(b, 0.0) + 1
                if c in match:
                    chosen[b] = chosen.get(b, 0.0) + 1.0 / len(match)
    base = chosen.get("", 0.0) / offered[""] if offered.get("") else 0.0
    if base <= 0:
        return {}
    return {why: float(min(1.0, max(lo, ((chosen.get(why, 0.0) + 0.5) / n) / base)))
            for why, n in offered.items() if why}


def _window_ticks(params: Params, tick: float) -> int:
    return max(2, int(round(params.window / tick)) + 1)


def iter_json(result: ReplayResult) -> Iterator[dict[str, object]]:
    """The ``--json`` records: one per tick (with the decisions made on it)."""
    by_tick: dict[int, list[Decision]] = {}
    for d in result.decisions:
        by_tick.setdefault(d.tick, []).append(d)
    for r in result.ticks:
        rec: dict[str, object] = {"tick": r.tick, "t": r.t, "source_step": r.source_step,
                                  "posterior": {k: round(v, 5) for k, v in r.posterior.items()},
                                  "next_target": {k: round(v, 5) for k, v in r.next_target.items()},
                                  "event": r.event}
        if r.tick in by_tick:
            rec["explanations"] = [{"trigger": d.trigger, "text": d.text, "expected": d.expected,
                                    "inferred": d.inferred} for d in by_tick[r.tick]]
        yield rec
