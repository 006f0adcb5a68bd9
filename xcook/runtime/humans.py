"""Simulated participants: a human who acts on its own belief of the plan.

The belief is an ordered queue of the sub-tasks the human thinks are its own, the set it thinks
are the robot's, and the sub-tasks whose ordering constraints it is unaware of. It is built from
the robot's first plan and may be wrong in one of these ways (``HumanTraits.error``):

* ``order`` - its first two sub-tasks swapped (the paper's example: it takes the lettuce before
  the plate);
* ``assignment`` - one of its sub-tasks believed to be the robot's, so it never starts it and ends
  up idle while the robot waits for it;
* ``precondition`` - one of its sub-tasks with predecessors believed possible at once: it walks
  there first and stands, confused, because the action cannot start.

Each tick the human pursues its current sub-task: it walks a Boltzmann-noisy path to the next
action's station (``rationality`` is the inverse temperature over the distance field) and starts the
action when it can. Its next sub-task is the first one of its queue it believes possible; when
there is none it is idle and *confused*, and leaves that state on its own with a hazard of
``1 / patience`` per second (it then takes the nearest available sub-task). An explanation is
retained with probability ``retention``: the human then adopts the expected sub-task it was told
(levels 1-2), learns the robot's own goal, and with level 3 also the pre-condition it missed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from xcook.runtime.sampling import noisy_path
from xcook.runtime.world import World

ErrorKind = Literal["none", "order", "assignment", "precondition"]
ERRORS: tuple[ErrorKind, ...] = ("none", "order", "assignment", "precondition")


@dataclass(frozen=True)
class HumanTraits:
    """One participant. Defaults: a careful, rational participant with a correct belief."""

    error: ErrorKind = "none"
    rationality: float = 3.0  # inverse temperature of the path noise (higher = straighter)
    retention: float = 0.9  # probability an explanation is understood and kept
    patience: float = 20.0  # mean seconds idle before it works out what to do by itself
    speed: float = 1.0  # factor on the spec's speed


def sample_population(n: int, seed: int, *, error_rates: dict[str, float] | None = None) -> list[HumanTraits]:
    """``n`` participants: error kind by ``error_rates`` (default 40% none, 20% each of the others),
    rationality log-normal around 3, retention Beta(8, 2), patience 10-30 s, speed N(1, 0.08)."""
    rates = error_rates or {"none": 0.4, "order": 0.2, "assignment": 0.2, "precondition": 0.2}
    kinds = list(rates)
    p = np.array([rates[k] for k in kinds], dtype=float)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        kind = kinds[int(rng.choice(len(kinds), p=p / p.sum()))]
        out.append(
            HumanTraits(
                error=kind,  # type: ignore[arg-type]
                rationality=float(np.exp(rng.normal(np.log(3.0), 0.3))),
                retention=float(rng.beta(8, 2)),
                patience=float(rng.uniform(10, 30)),
                speed=float(np.clip(rng.normal(1.0, 0.08), 0.7, 1.3)),
            )
        )
    return out


@dataclass
class Belief:
    queue: list[str]
    robot: set[str] = field(default_factory=set)
    unaware: set[str] = field(default_factory=set)

    def copy(self) -> Belief:
        return Belief(list(self.queue), set(self.robot), set(self.unaware))


def make_belief(world: World, own: list[str], robot_own: list[str], traits: HumanTraits,
                rng: np.random.Generator) -> Belief:
    """The belief ``traits.error`` gives, from the plan's sub-tasks for the human and the robot."""
    belief = Belief(list(own), set(robot_own))
    if traits.error == "order" and len(belief.queue) >= 2:
        belief.queue[0], belief.queue[1] = belief.queue[1], belief.queue[0]
    elif traits.error == "assignment" and belief.queue:
        victim = belief.queue[int(rng.integers(len(belief.queue)))]
        belief.queue.remove(victim)
        belief.robot.add(victim)
    elif traits.error == "precondition":
        blocked = [s for s in belief.queue if not world.tasks.ready(s, frozenset())]
        if blocked:
            victim = blocked[int(rng.integers(len(blocked)))]
            belief.queue.remove(victim)
            belief.queue.insert(0, victim)
            belief.unaware.add(victim)
    return belief


class SimulatedHuman:
    name = "human"

    def __init__(self, world: World, traits: HumanTraits, belief: Belief, rng: np.random.Generator,
                 name: str = "human") -> None:
        self.name = name
        self.world = world
        self.traits = traits
        self.belief = belief
        self.initial_error = traits.error
        self.rng = rng
        self.current: str | None = None
        self.confused = False
        self._target: str | None = None
        world.bodies[name].speed *= traits.speed

    # -- what it believes -------------------------------------------------------------------

    def _possible(self, sid: str) -> bool:
        w = self.world
        tasks = w.tasks
        if self.name not in tasks.subtasks[sid].agents or tasks.finished(sid, w.done) or tasks.dead(sid, w.begun):
            return False
        if any(w.performer.get(t, self.name) != self.name for t in tasks.subtasks[sid].terminals):
            return False  # someone else took it
        return sid in self.belief.unaware or tasks.ready(sid, w.done)

    def _choose(self) -> str | None:
        for sid in list(self.belief.queue):
            tasks = self.world.tasks
            if tasks.finished(sid, self.world.done) or tasks.dead(sid, self.world.begun):
                self.belief.queue.remove(sid)
                continue
            if self._possible(sid):
                return sid
        return None

    def _nearest_available(self) -> str | None:
        w = self.world
        options = [s for s in w.tasks.available(self.name, w.done, None, w.begun) if self._possible(s)]
        if not options:
            return None
        cell = w.cell(self.name)

        def cost(sid: str) -> tuple[int, str]:
            station = w.tasks.target_station(sid, w.done)
            d = w.kitchen.station_distances(station).get(cell, 1 << 20) if station else 0
            return d, sid

        return min(options, key=cost)

    @property
    def erring(self) -> bool:
        """Its belief currently misleads it: it is confused, or pursues a sub-task it is wrong about."""
        return self.confused or (self.current is not None and self.current in self.belief.unaware)

    # -- acting -------------------------------------------------------------------------------

    def act(self) -> None:
        """Decide this tick's command (call before ``World.step``)."""
        w = self.world
        body = w.bodies[self.name]
        if body.busy:
            return
        if self.current is not None and (w.tasks.finished(self.current, w.done) or not self._possible(self.current)):
            if self.current in self.belief.queue and w.tasks.finished(self.current, w.done):
                self.belief.queue.remove(self.current)
            self.current = None
        if self.current is None:
            self.current = self._choose()
            if self.current is None:
                self.confused = bool(w.tasks.available(self.name, w.done, None, w.begun))
                if self.confused and self.rng.random() < w.tick / self.traits.patience:
                    self.current = self._nearest_available()  # works it out alone
                if self.current is None:
                    return
        self.confused = False
        tid = w.tasks.next_terminal(self.current, w.done)
        if tid is None or tid in w.running:
            return
        station = w.tasks.terminal(tid).station
        if station is not None and not w.at_station(self.name, station):
            if self._target != station or not body.moving:
                self._walk(station)
            return
        self._target = None
        if w.can_start(self.name, tid):
            w.start(self.name, tid)
        elif self.current in self.belief.unaware or not w.tasks.ready(self.current, w.done):
            self.confused = True  # stands at the station and cannot do it
            if self.rng.random() < w.tick / self.traits.patience:  # works out why, alone
                self.belief.unaware.discard(self.current)
                self.current = None

    def _walk(self, station: str) -> None:
        w = self.world
        dist = w.kitchen.station_distances(station)
        path = noisy_path(w.kitchen, w.cell(self.name), dist, self.traits.rationality, self.rng)
        w.command_path(self.name, path)
        self._target = station

    # -- explanations -------------------------------------------------------------------------

    def receive(self, robot_goal: str | None, expected: str | None, level: int) -> bool:
        """An explanation: the robot's sub-task and the one it expects of the human. Returns whether
        it was retained."""
        if self.rng.random() >= self.traits.retention:
            return False
        b = self.belief
        if robot_goal is not None:
            b.robot.add(robot_goal)
            if robot_goal in b.queue:
                b.queue.remove(robot_goal)
        if level >= 3:
            b.unaware.clear()
        if expected is not None:
            b.robot.discard(expected)
            if expected in b.queue:
                b.queue.remove(expected)
            b.queue.insert(0, expected)
            if self.current != expected and not self._committed():
                self.current = None
                self._target = None
                self.world.command_stop(self.name)
        if self.current in b.unaware and level < 3 and expected is not None and expected != self.current:
            b.unaware.discard(self.current)
        return True

    def _committed(self) -> bool:
        """It has started its current sub-task (holds its object or has done a step of it)."""
        if self.current is None:
            return False
        w = self.world
        return any(t in w.done or t in w.running for t in w.tasks.subtasks[self.current].terminals)
