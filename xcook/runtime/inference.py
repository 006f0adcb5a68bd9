"""Online human mind inference (Sec. IV-B): a posterior over the human's candidate sub-tasks.

Each tick, with the human's observed trajectory over the last ``window`` seconds ``o``:

    log P_t(c) = log[(1 - eps) P_{t-1}(c) + eps / N]            (switching: a change of mind;
                                                                 eps is larger on a tick when new
                                                                 candidates became available)
               + logsumexp_k(-DTW(o, s_k(c)) / T) - log K        (p(a_obs | pg) = sum_k p(s_k) p(o | s_k))
               + log p(action | c)                               (1 if c contains the running action)
               + log p(dwell | c)                                (idle although c's action could start)
               + n_new(c) log(lambda)                            (an explanation about c was just given)
    normalised.

``s_k(c)`` are ``K`` trajectories sampled from where the window starts toward the candidate's
target station, timed at the human's speed (identical samples merged, with their frequencies as
weights). A candidate is a sub-task (its target is the station of its next action) or, optionally,
``idle``: standing still, with its own smaller temperature (a person going nowhere hardly moves,
while a person walking to a goal varies the route), and ``other``: a goal that is none of these,
whose likelihood is that of a fixed DTW energy ``other_energy`` (the posterior can say "none of
them" when no candidate explains the trajectory, e.g. a human walking to a sub-task that is not
possible yet). The window restarts when an action runs and
drops a leading stationary stretch, so samples start moving when the human did. Everything is in
log space; the samplers are seeded, so a run is deterministic.

The engine does not need a simulation: call :meth:`Inference.observe` once per tick with the
position, the running action and the candidate set, e.g. from a recorded log (``candidates``
builds the set from a :class:`~xcook.runtime.world.World`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.special import logsumexp

from xcook.runtime.dtw import dtw_energy
from xcook.runtime.params import Params
from xcook.runtime.sampling import Sampler, timed
from xcook.runtime.world import Kitchen, World

IDLE = "idle"
OTHER = "other"  # pursuing something that is none of the candidates


@dataclass(frozen=True)
class Candidate:
    id: str  # a sub-task id, or "idle"
    label: str
    station: str | None  # target station; None = stay (idle)
    terminals: frozenset[str] = frozenset()  # actions that belong to it
    startable: bool = False  # its next action could start right now, where the agent stands


@dataclass(frozen=True)
class Posterior:
    t: float
    probs: dict[str, float]  # candidate id -> probability
    stations: dict[str, float]  # target station (or "idle") -> probability
    labels: dict[str, str] = field(default_factory=dict)

    def best(self) -> str:
        return max(self.probs, key=lambda c: (self.probs[c], c))

    def prob(self, ids: set[str] | frozenset[str]) -> float:
        return float(sum(p for c, p in self.probs.items() if c in ids))


def candidates(world: World, agent: str, *, idle: bool = True, other: bool = True) -> list[Candidate]:
    """The sub-tasks the agent could be pursuing: available now (including its current one).

    While the agent is in the middle of a sub-task (it has done some of its actions) that one is
    the only sub-task candidate: the simulated and the paper's agents do not interleave sub-tasks.
    """
    tasks = world.tasks
    others = {a for a in world.bodies if a != agent}
    taken = {
        tasks.subtask_of[tid]
        for tid, who in world.performer.items()
        if who in others and tid in tasks.subtask_of
    }
    out = []
    available = tasks.available(agent, world.done, taken, world.begun)
    current = [s for s in available if world.subtask_owner(s) == agent]
    for sid in current or available:  # an agent in the middle of a sub-task keeps to it
        pending = [t for t in tasks.subtasks[sid].terminals if t not in world.done]
        station = tasks.terminal(pending[0]).station if pending else None
        startable = bool(pending) and world.can_start(agent, pending[0])
        out.append(Candidate(sid, tasks.subtasks[sid].label, station, frozenset(tasks.subtasks[sid].terminals),
                             startable))
    if idle:
        out.append(Candidate(IDLE, IDLE, None))
    if other:
        out.append(Candidate(OTHER, OTHER, None))
    return out


class Inference:
    """The recursive Bayesian filter over one agent's candidate sub-tasks."""

    def __init__(self, kitchen: Kitchen, sampler: Sampler, params: Params, *, speed: float, tick: float) -> None:
        self.kitchen = kitchen
        self.sampler = sampler
        self.params = params
        self.speed = speed
        self.tick = tick
        self.length = max(2, int(round(params.window / tick)) + 1)
        self.history: deque[np.ndarray] = deque(maxlen=self.length)
        self.logp: dict[str, float] = {}
        self.cands: dict[str, Candidate] = {}
        self.explained: dict[str, int] = {}
        self._applied: dict[str, int] = {}
        self.t = 0.0

    def explain(self, cid: str) -> None:
        """The robot explained that the human's expected sub-task is ``cid`` (one more lambda)."""
        self.explained[cid] = self.explained.get(cid, 0) + 1

    def _prior(self, cands: list[Candidate]) -> dict[str, float]:
        """Carry the posterior over to the new candidate set, then mix toward uniform."""
        n = len(cands)
        old = {c.id: self.logp[c.id] for c in cands if c.id in self.logp}
        if old:
            known = logsumexp(list(old.values()))
            # mass of candidates that disappeared is shared uniformly (they finished or became taken)
            lost = max(0.0, 1.0 - float(np.exp(known)))
        else:
            lost = 1.0
        eps = self.params.switch_probability
        if self.logp and any(c.id not in self.logp for c in cands):
            eps = max(eps, self.params.redecide_probability)  # new options: the agent may re-decide
        prior = {}
        for c in cands:
            p = float(np.exp(old[c.id])) if c.id in old else 0.0
            p += lost / n
            prior[c.id] = float(np.log((1 - eps) * p + eps / n + 1e-300))
        return prior

    def likelihood(self, cand: Candidate, obs: np.ndarray) -> float:
        """log p(observed window | candidate): a mixture over sampled trajectories, DTW energies."""
        if cand.id == OTHER:
            return -self.params.other_energy / self.params.temperature
        start = obs[0]
        if cand.station is None:
            samples = [(np.repeat(start[None, :], len(obs), axis=0), 1.0)]
        else:
            cell = self.kitchen.nearest_floor(start)
            step = self.speed * self.tick
            samples = [(timed(p, start, step, len(obs)), w) for p, w in self.sampler.paths(cell, cand.station)]
        energies = np.array([dtw_energy(obs, s) for s, _ in samples])
        weights = np.array([w for _, w in samples])
        temperature = self.params.idle_temperature if cand.station is None else self.params.temperature
        return float(logsumexp(-energies / temperature, b=weights))

    def observe(
        self, t: float, pos: tuple[float, float] | np.ndarray, cands: list[Candidate], action: str | None = None
    ) -> Posterior:
        """One tick: the agent is at ``pos`` and (maybe) running the atomic action ``action``."""
        self.t = t
        if action is not None:
            self.history.clear()  # compare only the movement since the last action
        self.history.append(np.asarray(pos, dtype=float))
        logp = self._prior(cands)
        self.cands = {c.id: c for c in cands}
        obs = _since_moving(np.array(self.history))
        log_miss = float(np.log(self.params.action_likelihood))
        log_lambda = float(np.log(self.params.explanation_weight))
        log_dwell = float(np.log(self.params.dwell_likelihood))
        memo: dict[str, float] = {}  # candidates with the same target share the likelihood
        for c in cands:
            if len(obs) >= 2:
                key = c.station if c.station is not None else f"@{c.id}"
                if key not in memo:
                    memo[key] = self.likelihood(c, obs)
                logp[c.id] += memo[key]
            if action is not None:
                logp[c.id] += 0.0 if action in c.terminals else log_miss
            elif c.startable:
                logp[c.id] += log_dwell
            new = self.explained.get(c.id, 0) - self._applied.get(c.id, 0)
            if new > 0:
                logp[c.id] += new * log_lambda
                self._applied[c.id] = self.explained[c.id]
        z = float(logsumexp(list(logp.values())))
        self.logp = {c: v - z for c, v in logp.items()}
        return self.posterior()

    def posterior(self) -> Posterior:
        probs = {c: float(np.exp(v)) for c, v in self.logp.items()}
        stations: dict[str, float] = {}
        for cid, p in probs.items():
            key = self.cands[cid].station or IDLE
            stations[key] = stations.get(key, 0.0) + p
        return Posterior(self.t, probs, stations, {c: self.cands[c].label for c in probs})


def _since_moving(window: np.ndarray) -> np.ndarray:
    """The window without its leading stationary part (the agent stood, then set off), so that
    sampled trajectories start when the movement did; an all-stationary window is kept whole."""
    moved = np.flatnonzero(np.hypot(*(window - window[0]).T) > 1e-6)
    if len(moved) and moved[0] > 1:
        window = window[moved[0] - 1 :]
    return np.ascontiguousarray(window)
