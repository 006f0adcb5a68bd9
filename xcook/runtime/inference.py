"""Online human mind inference (Sec. IV-B): a forward filter over the human's parse graph.

The hidden state is the sub-task the human pursues (a candidate: a sub-task of the AoG, with the Or
choices on its path; ``idle``; ``other``, none of them). The engine is the one every command uses
(``xcook run``, ``replay``, ``evaluate``, ``fit``): it is given, once per tick, an
:class:`Observation` - what a robot can see of the human: position, facing, held object, the atomic
action it is seen running, whether it just interacted, the explanations the robot gave it - and the
candidates possible now, each with its prior weight ``w(c)`` (``candidates`` gives the AoG's Or
probabilities P: the product of the branch probabilities on the sub-task's path; replay multiplies
in the tables fitted on recorded people). It never sees the simulated human's mind (its belief, its
traits, its true speed: the speed is estimated from the observed movement).

Per tick, in log space (``b`` is the filtered belief, fed back):

    b_t(c)  ∝ [(1 - eps) (b_{t-1}(c) + lost w(c)) + eps w(c)]       transition (``lost``: mass of
                                                                   candidates that disappeared)
              * exp(-beta (d_c(x_t) - d_c(x_{t-1})))               progress: the newest step; dtw: the
                                                                   steps leaving the DTW window
              * p(action | c)  on the tick an action starts         1 if c contains it, else action_likelihood
              * p(dwell | c)   per tick idle while c could start   dwell_likelihood
              * p(stand | c)   dtw: per tick standing still, not    stand_likelihood
                               acting, away from c's station
              * lambda^n       on the tick n explanations about c are given
    P_t(c)  ∝ b_t(c) * L_t(c)                                      the prediction (not fed back)
    L_t(c)  = facing_likelihood^[c's station is the one faced]
              * sum_k w_k exp(-DTW(o_t, s_k(c)) / T)                (evidence dtw: the paper's term over
                                                                   the recent window, counted once)

The posterior also carries the walk since the agent's last action (its cells, and how long it has
stood still since): the evidence from which the robot infers the cause of a disparity
(:func:`xcook.runtime.explain.diagnose`).

``eps`` is ``redecide_probability`` on the tick after an interaction (or when new candidates
appear) and ``switch_probability`` otherwise. Every observation enters the belief once. The
paper's original update, ``evidence = "window"``, multiplies the DTW likelihood of the whole
last window into the belief on every tick (so each step counts about window/tick times); it is
kept for comparison. ``s_k(c)`` are trajectories sampled from where the window starts toward c's
station, timed at the estimated speed (identical samples merged, with their frequencies).
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

from xcook.runtime.dtw import dtw_energy
from xcook.runtime.params import Params
from xcook.runtime.sampling import Sampler, timed
from xcook.runtime.world import Event, Kitchen, World

IDLE = "idle"
OTHER = "other"  # pursuing something that is none of the candidates
Cell = tuple[int, int]
PATH_CELLS = 60  # at most this many cells of the walk since the last action are kept
SAME_WINDOWS = 64  # trajectory likelihoods remembered by their exact inputs (forgotten all at once beyond)


@dataclass(frozen=True, slots=True)
class Observation:
    """What a robot can observe of one agent on one tick (nothing of its mind)."""

    t: float
    pos: tuple[float, float]
    held: str | None = None
    facing: tuple[float, float] | None = None  # direction vector (drow, dcol)
    action: str | None = None  # the atomic action (AoG terminal) it is seen running
    interacted: bool = False  # it finished an interaction on the previous tick
    messages: tuple[str, ...] = ()  # sub-tasks the robot told it it is expected to do, this tick


def observe_agent(world: World, agent: str, *, interacted: bool = False,
                  messages: Sequence[str] = ()) -> Observation:
    """The observation of ``agent`` in a world: its body's position, what it holds, its running action."""
    body = world.bodies[agent]
    return Observation(world.t, (float(body.pos[0]), float(body.pos[1])), world.held(agent),
                       action=world.running_action(agent), interacted=interacted, messages=tuple(messages))


def interacted(world: World, agent: str, events: Sequence[Event]) -> bool:
    """Whether ``agent`` finished an interaction (an action it performs itself, not a process) among
    the events of the last tick."""
    return any(e.kind == "finish" and e.agent == agent and not world.tasks.terminal(e.terminal).passive
               for e in events)


@dataclass(frozen=True)
class Candidate:
    id: str  # a sub-task id, "idle" or "other"
    label: str
    station: str | None  # target station; None = stay (idle) or unknown (other)
    terminals: frozenset[str] = frozenset()  # actions that belong to it
    startable: bool = False  # its next action could start right now, where the agent stands
    prior: float = 1.0  # w(c): prior weight (new and switching mass is shared in proportion)
    choices: tuple[tuple[str, str], ...] = ()  # (Or node, chosen child) on its path in the AoG


@dataclass(frozen=True)
class Posterior:
    t: float
    probs: dict[str, float]  # candidate id -> probability
    stations: dict[str, float]  # target station (or "idle") -> probability
    labels: dict[str, str] = field(default_factory=dict)
    choices: dict[str, tuple[tuple[str, str], ...]] = field(default_factory=dict)  # candidate -> Or choices
    prior: dict[str, float] = field(default_factory=dict)  # candidate -> normalised prior weight w(c)
    path: tuple[Cell, ...] = ()  # the cells it walked through since its last action (the cause's evidence)
    still: float = 0.0  # seconds it has not moved (and not acted) at the end of ``path``

    def best(self) -> str:
        return max(self.probs, key=lambda c: (self.probs[c], c))

    def prob(self, ids: set[str] | frozenset[str]) -> float:
        return float(sum(p for c, p in self.probs.items() if c in ids))

    def or_choices(self) -> dict[str, dict[str, float]]:
        """P(Or node -> child) implied by the posterior over candidates (the parse graph's choices;
        candidates that do not pass an Or node say nothing about it)."""
        out: dict[str, dict[str, float]] = {}
        for cid, p in self.probs.items():
            for or_id, child in self.choices.get(cid, ()):
                row = out.setdefault(or_id, {})
                row[child] = row.get(child, 0.0) + p
        for row in out.values():
            z = sum(row.values())
            for k in row:
                row[k] /= z if z > 0 else 1.0
        return out


def or_prior(world: World, choices: Iterable[tuple[str, str]]) -> float:
    """The AoG's probability of a path's Or choices: the product of the chosen branches' P."""
    p = 1.0
    for or_id, child in choices:
        node = world.aog.node(or_id)
        kids = list(getattr(node, "children", []))
        probs = list(getattr(node, "probabilities", []))
        if child in kids and len(probs) == len(kids):
            p *= probs[kids.index(child)]
    return p


def candidates(world: World, agent: str, *, idle: bool = True, other: bool = True,
               unready: float = 0.0) -> list[Candidate]:
    """The sub-tasks the agent could be pursuing: available now (including its current one), with
    the AoG's Or probabilities as prior weights; ``idle`` and ``other`` get the mean weight. With
    ``unready`` > 0, the agent's sub-tasks that must wait for others (not ready yet: a person may
    walk to one too early) are candidates too, their weight times ``unready``; none can start.

    While the agent is in the middle of a sub-task (it has done some of its actions) that one is
    the only sub-task candidate: the simulated and the paper's agents do not interleave sub-tasks;
    and there is no ``other`` then: the world has no action outside the AoG (no "put it down
    anywhere"), so an agent in the middle of a sub-task can only go on with it or wait - a detour
    of a noisy walk with the patty in hand is not "none of the candidates".
    The set depends only on what the robot observed (finished and begun actions, who did them).
    """
    tasks = world.tasks
    others = {a for a in world.bodies if a != agent}
    taken = {
        tasks.subtask_of[tid]
        for tid, who in world.performer.items()
        if who in others and tid in tasks.subtask_of
    }
    out = []
    # a sub-task whose actions are all done or running on their own (the grill) asks nothing more of anyone
    available = [s for s in tasks.available(agent, world.done, taken, world.begun) if not world.work_done(s)]
    current = [s for s in available if world.subtask_owner(s) == agent]
    for sid in current or available:  # an agent in the middle of a sub-task keeps to it
        st = tasks.subtasks[sid]
        pending = [t for t in st.terminals if t not in world.done]
        station = tasks.terminal(pending[0]).station if pending else None
        startable = bool(pending) and world.can_start(agent, pending[0])
        out.append(Candidate(sid, st.label, station, frozenset(st.terminals), startable,
                             or_prior(world, st.choices), st.choices))
    mean = sum(c.prior for c in out) / len(out) if out else 1.0
    if unready > 0 and not current:
        for sid, st in tasks.subtasks.items():
            if (agent in st.agents and sid not in taken and not tasks.ready(sid, world.done)
                    and not tasks.finished(sid, world.done) and not tasks.dead(sid, world.begun)):
                station = tasks.terminal(st.terminals[0]).station if st.terminals else None
                out.append(Candidate(sid, st.label, station, frozenset(st.terminals), False,
                                     unready * or_prior(world, st.choices), st.choices))
    if idle:
        out.append(Candidate(IDLE, IDLE, None, prior=mean))
    if other and not current:  # in the middle of a sub-task it goes on with it (or waits): see above
        out.append(Candidate(OTHER, OTHER, None, prior=mean))
    return out


def _lse(values: Iterable[float]) -> float:
    """log sum exp of a few floats (scipy's is slow for short lists, and this runs every tick)."""
    vals = list(values)
    m = max(vals)
    if m == -math.inf:
        return m
    return m + math.log(sum(math.exp(v - m) for v in vals))


class Inference:
    """The forward filter over one agent's candidates (see the module docstring).

    ``speed`` is the agent's nominal speed (the spec's); the engine re-estimates it from the observed
    movement. ``cache`` memoises DTW energies per (time, station) across runs over the same
    trajectory (``xcook fit`` sweeps parameters that do not change them). ``distances``: BFS
    distances (cell -> steps) for candidates whose target is not one station, by candidate id.
    """

    def __init__(self, kitchen: Kitchen, sampler: Sampler | None, params: Params, *, speed: float, tick: float,
                 cache: dict[tuple[float, str], np.ndarray] | None = None) -> None:
        self.kitchen = kitchen
        self.sampler = sampler
        self.params = params
        self.speed = speed
        self.tick = tick
        self.length = max(2, int(round(params.window / tick)) + 1)
        self.history: deque[np.ndarray] = deque(maxlen=self.length)
        self.logp: dict[str, float] = {}
        self.cands: dict[str, Candidate] = {}
        self.cache = cache
        self._same: dict[tuple[str, float, bytes], tuple[np.ndarray, float]] = {}  # see _trajectory
        self.distances: dict[str, dict[Cell, int]] = {}
        self._pending: list[str] = []
        self._prev: Observation | None = None
        self._evidence: dict[str, float] = {}  # this tick's prediction-only terms
        self._station_cells: dict[Cell, str] | None = None
        self._set: list[Candidate] | None = None  # the candidate list last prepared
        self._ids: list[str] = []
        self._w: list[float] = []
        self._prior: dict[str, float] = {}
        self._dists: list[dict[Cell, int] | None] = []
        self._labels: dict[str, str] = {}
        self._choices: dict[str, tuple[tuple[str, str], ...]] = {}
        self._station_of: list[str] = []
        self._startable = False
        self._path: tuple[Cell, ...] = ()
        self._moved = 0.0  # when it last moved or acted
        self.t = 0.0

    # -- inputs -------------------------------------------------------------------------------

    def explain(self, cid: str) -> None:
        """The robot explained that the human's expected sub-task is ``cid`` (counted on the next update)."""
        self._pending.append(cid)

    def observe(self, t: float, pos: tuple[float, float] | np.ndarray, cands: list[Candidate],
                action: str | None = None) -> Posterior:
        """Shorthand for :meth:`update` with an observation of a position and a running action."""
        return self.update(Observation(t, (float(pos[0]), float(pos[1])), action=action), cands)

    def update(self, obs: Observation, cands: list[Candidate]) -> Posterior:
        """One tick: fold ``obs`` into the belief over ``cands`` and return the prediction."""
        p = self.params
        prev = self._prev
        self.t = obs.t
        new_action = obs.action is not None and (prev is None or prev.action != obs.action)
        retired: list[np.ndarray] = []  # dtw: the positions whose steps leave the window, in order
        if p.evidence != "progress":  # the trajectory is compared by DTW
            self._estimate_speed(obs, prev)
            if obs.action is not None and (new_action or p.evidence == "window") or obs.interacted:
                retired = list(self.history)
                self.history.clear()  # compare only the movement since the last action
            elif len(self.history) == self.history.maxlen:
                retired = [self.history[0], self.history[1]]
            self.history.append(np.asarray(obs.pos, dtype=float))
        new_options = False
        if cands is not self._set:
            self._prepare(cands)
            new_options = bool(self.logp) and any(c not in self.logp for c in self._ids)
        eps = p.redecide_probability if (obs.interacted or new_options or not self.logp) else p.switch_probability
        logp = self._transition(eps)
        if p.evidence == "window":
            self._window_evidence(logp, cands, obs)
        else:
            if p.evidence == "progress" and prev is not None:
                self._step_evidence(logp, obs.pos, prev.pos)
            elif p.evidence == "dtw":  # each step once: in the DTW term while in the window, then here
                for a, b in itertools.pairwise(retired):
                    self._step_evidence(logp, b, a)
            if new_action:
                log_miss = math.log(p.action_likelihood)
                for c in cands:
                    if obs.action not in c.terminals:
                        logp[c.id] += log_miss
            elif obs.action is None and self._startable:
                log_dwell = math.log(p.dwell_likelihood)
                for c in cands:
                    if c.startable:
                        logp[c.id] += log_dwell
            if p.evidence == "dtw" and p.stand_likelihood < 1.0 and _standing(obs, prev):
                self._stand_evidence(logp, obs)
        if self._pending or obs.messages:
            log_lambda = math.log(p.explanation_weight)
            for cid in [*self._pending, *obs.messages]:
                if cid in logp:
                    logp[cid] += log_lambda
            self._pending = []
        z = _lse(logp.values())
        self.logp = {c: v - z for c, v in logp.items()}
        self._evidence = self._prediction_terms(cands, obs) if (obs.facing is not None or p.evidence == "dtw") else {}
        self._track(obs, prev, new_action)
        self._prev = obs
        return self.posterior()

    # -- the filter's terms ---------------------------------------------------------------------

    def _prepare(self, cands: list[Candidate]) -> None:
        """What depends on the candidate set only (callers that pass the same list object again
        skip this): ids, normalised prior weights, target distances, labels."""
        self._set = cands
        self.cands = {c.id: c for c in cands}
        self._ids = [c.id for c in cands]
        total = sum(max(c.prior, 0.0) for c in cands)
        self._w = [max(c.prior, 0.0) / total if total > 0 else 1.0 / len(cands) for c in cands]
        self._prior = dict(zip(self._ids, self._w, strict=True))
        self._dists = [None if c.id == IDLE else self._distances(c) for c in cands]
        self._labels = {c.id: c.label for c in cands}
        self._choices = {c.id: c.choices for c in cands if c.choices}
        self._station_of = [c.station or IDLE for c in cands]
        self._startable = any(c.startable for c in cands)

    def _transition(self, eps: float) -> dict[str, float]:
        logp = self.logp
        old = [math.exp(logp[i]) if i in logp else 0.0 for i in self._ids]
        lost = max(0.0, 1.0 - sum(old)) if logp else 1.0
        return {i: math.log((1 - eps) * (q + lost * wc) + eps * wc + 1e-300)
                for i, q, wc in zip(self._ids, old, self._w, strict=True)}

    def _distances(self, c: Candidate) -> dict[Cell, int] | None:
        d = self.distances.get(c.id)
        if d is None and c.station is not None and c.station in self.kitchen.stations:
            d = self.kitchen.station_distances(c.station)
        return d

    def _step_evidence(self, logp: dict[str, float], pos: tuple[float, float] | np.ndarray,
                       prev: tuple[float, float] | np.ndarray) -> None:
        """-beta (d(pos) - d(prev)): a step's cost difference toward each target; standing still is
        no evidence, a step is evidence against ``idle``."""
        beta = self.params.progress_beta
        cell, before = _cell(pos), _cell(prev)
        if cell == before or beta <= 0:
            return
        for cid, d in zip(self._ids, self._dists, strict=True):
            if cid == IDLE:
                logp[cid] -= beta
            elif d is not None and cell in d and before in d:
                logp[cid] -= beta * (d[cell] - d[before])

    def _stand_evidence(self, logp: dict[str, float], obs: Observation) -> None:
        """Standing still, not acting, away from a candidate's station: a person pursuing it would
        walk on (``stand_likelihood`` per tick). ``idle``, ``other`` and the candidates whose station
        it stands at (it may wait there) are unaffected."""
        log_stand = math.log(self.params.stand_likelihood)
        cell = _cell(obs.pos)
        for cid, d in zip(self._ids, self._dists, strict=True):
            if d is not None and d.get(cell, 1) > 0:
                logp[cid] += log_stand

    def _window_evidence(self, logp: dict[str, float], cands: list[Candidate], obs: Observation) -> None:
        """The paper's update: the DTW likelihood of the whole window, every tick (re-counted)."""
        p = self.params
        window = _since_moving(np.array(self.history))
        log_miss = math.log(p.action_likelihood)
        log_dwell = math.log(p.dwell_likelihood)
        memo: dict[str, float] = {}
        for c in cands:
            if len(window) >= 2:
                logp[c.id] += self._trajectory(c, window, memo)
            if obs.action is not None:
                logp[c.id] += 0.0 if obs.action in c.terminals else log_miss
            elif c.startable:
                logp[c.id] += log_dwell

    def _prediction_terms(self, cands: list[Candidate], obs: Observation) -> dict[str, float]:
        """Evidence about the current moment only: facing, and (evidence dtw) the window's DTW term."""
        p = self.params
        out: dict[str, float] = {}
        faced = self._faced(obs)
        if faced is not None and p.facing_likelihood != 1.0 and p.evidence != "window":
            bonus = math.log(p.facing_likelihood)
            for c in cands:
                if c.station == faced:
                    out[c.id] = bonus
        if p.evidence == "dtw":
            window = _since_moving(np.array(self.history))
            if len(window) >= 2:
                memo: dict[str, float] = {}
                for c in cands:
                    out[c.id] = out.get(c.id, 0.0) + self._trajectory(c, window, memo)
        return out

    def _trajectory(self, c: Candidate, window: np.ndarray, memo: dict[str, float]) -> float:
        """log p(window | c) = log sum_k w_k exp(-DTW(window, s_k) / T), shared by candidates with
        the same target; ``other`` has the likelihood of the fixed energy ``other_energy``."""
        p = self.params
        if c.id == OTHER:
            return -p.other_energy / p.temperature
        key = c.station if c.station is not None else f"@{c.id}"
        if key in memo:
            return memo[key]
        hit = self.cache.get((self.t, key)) if self.cache is not None else None
        step = self.speed * self.tick
        # the same window, speed and target as on an earlier tick (standing still, acting): the same energies
        same = (key, step, window.tobytes())
        if hit is None and same in self._same:
            hit = self._same[same][0]
            if self.cache is not None:
                self.cache[(self.t, key)] = hit
            memo[key] = self._same[same][1]
            return memo[key]
        if hit is None:
            start = window[0]
            if c.station is None or self.sampler is None:
                samples = [(np.repeat(start[None, :], len(window), axis=0), 1.0)]
            else:
                cell = self.kitchen.nearest_floor(start)
                raw = self.sampler.paths(cell, c.station)
                pairs = [item if isinstance(item, tuple) else (item, 1.0 / len(raw)) for item in raw]
                samples = [(timed(path, start, step, len(window)), float(w)) for path, w in pairs]
            hit = np.array([[dtw_energy(window, s), w] for s, w in samples])
            if self.cache is not None:
                self.cache[(self.t, key)] = hit
        temperature = p.idle_temperature if c.station is None else p.temperature
        scaled = -hit[:, 0] / temperature
        m = float(scaled.max())
        memo[key] = m + math.log(float(np.sum(hit[:, 1] * np.exp(scaled - m))))
        if len(self._same) >= SAME_WINDOWS:
            self._same.clear()
        self._same[same] = (hit, memo[key])
        return memo[key]

    def _faced(self, obs: Observation) -> str | None:
        if obs.facing is None:
            return None
        cell = _cell((obs.pos[0] + obs.facing[0], obs.pos[1] + obs.facing[1]))
        if self._station_cells is None:
            self._station_cells = {(int(c[0]), int(c[1])): name for name, st in self.kitchen.stations.items()
                                   for c in st.cells}
        return self._station_cells.get(cell)

    def _track(self, obs: Observation, prev: Observation | None, new_action: bool) -> None:
        """The walk since the last action (its cells in order) and since when it stands still."""
        cell = _cell(obs.pos)
        if new_action or obs.interacted or obs.action is not None or not self._path:
            self._path, self._moved = (cell,), obs.t
        elif cell != self._path[-1]:
            self._path = self._path[-PATH_CELLS:] + (cell,)
        if prev is None or prev.pos != obs.pos or obs.action is not None:
            self._moved = obs.t

    def _estimate_speed(self, obs: Observation, prev: Observation | None) -> None:
        """Cells per second while moving, a running average (the spec's speed to start with)."""
        if prev is None or obs.t <= prev.t or obs.interacted:
            return
        step = math.hypot(obs.pos[0] - prev.pos[0], obs.pos[1] - prev.pos[1])
        if 1e-6 < step < 2.0:
            self.speed = 0.8 * self.speed + 0.2 * step / (obs.t - prev.t)

    # -- output -------------------------------------------------------------------------------

    def posterior(self) -> Posterior:
        """The prediction: the belief times this tick's prediction-only terms, normalised."""
        ev = self._evidence
        logp = [self.logp[c] + ev.get(c, 0.0) for c in self._ids] if ev else [self.logp[c] for c in self._ids]
        m = max(logp)
        ex = [math.exp(v - m) for v in logp]
        z = sum(ex)
        probs = {c: x / z for c, x in zip(self._ids, ex, strict=True)}
        stations: dict[str, float] = {}
        for key, pr in zip(self._station_of, probs.values(), strict=True):
            stations[key] = stations.get(key, 0.0) + pr
        return Posterior(self.t, probs, stations, self._labels, self._choices, self._prior, path=self._path,
                         still=round(self.t - self._moved, 9))


def _cell(pos: tuple[float, float] | np.ndarray) -> Cell:
    return (int(round(float(pos[0]))), int(round(float(pos[1]))))


def _standing(obs: Observation, prev: Observation | None) -> bool:
    """The agent stood still since the last tick, neither acting nor just done with an action."""
    return (prev is not None and obs.action is None and not obs.interacted
            and math.hypot(obs.pos[0] - prev.pos[0], obs.pos[1] - prev.pos[1]) < 1e-6)


def _since_moving(window: np.ndarray) -> np.ndarray:
    """The window without its leading stationary part (the agent stood, then set off), so that
    sampled trajectories start when the movement did; an all-stationary window is kept whole."""
    moved = np.flatnonzero(np.hypot(*(window - window[0]).T) > 1e-6)
    if len(moved) and moved[0] > 1:
        window = window[moved[0] - 1 :]
    return np.ascontiguousarray(window)
