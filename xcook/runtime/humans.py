"""Simulated participants: a human who acts on its own belief of the plan and of the world.

The belief is an ordered queue of the sub-tasks the human thinks are its own, the set it thinks
are another agent's, the sub-tasks whose ordering constraints it is unaware of, and its believed
fluents f^h: the world's fluents except the ones it is wrong about (``Belief.fluents``, atom ->
believed truth). It is built from the robot's first plan and may be wrong in one way
(``HumanTraits.error``):

* ``order`` - its first two sub-tasks swapped (the paper's example: it takes the lettuce before
  the plate);
* ``assignment`` - one of its sub-tasks believed to be the robot's, so it never starts it and ends
  up idle while the robot waits for it;
* ``precondition`` - one of its sub-tasks with predecessors believed possible at once: it walks
  there first and stands, confused, because the action cannot start;
* ``fluent`` - a false fluent: it believes true an atom about the world that one of its actions
  needs and an earlier action of the same sub-task would make true (the lettuce is already on the
  board), in its first sub-task that has one whose action is at another station than the
  sub-task's first; so it believes the steps up to that earlier action done and goes straight to
  the action that needs the atom (to the board, to cut). Without such an atom: an effect of the
  last action of its first sub-task that has one which another sub-task needs (the plate is already
  at the serving counter), so it believes that sub-task done, skips it, and later goes to the action
  that needs the atom.

Each tick the human pursues its current sub-task: it walks a Boltzmann-noisy path to its work cell
(the access cell the plan's travel leads to) at the station of the next action *it believes* it
must do (the first not done, after the last one whose effects it wrongly believes hold already; a
sub-task all of whose steps it believes done is done for it; ``rationality`` is the inverse
temperature over the distance field) and starts the action when it can. Its next sub-task is the
first one of its queue it believes possible and not done; when its queue holds nothing more while
work it does not believe another agent's is available (or it waits while no other agent moves or
acts and no process runs) it is *confused*, and leaves that state on its own with a hazard of
``1 / patience`` per second (it then takes the nearest available sub-task). When the next sub-task
of its queue must wait for another agent's work, it walks ahead to where that one begins and waits
there (as the plan has it do); a sub-task whose remaining actions are processes running on their
own (the grill) is over for it. Standing at a station it sees the fluents about that station and
the objects there; an action it came to do that cannot start shows it the action's pre-conditions.
What it sees that contradicts its belief (the apple it came to slice is not on the board) it does
not take in at once: it stands looking for what it expected ``search`` seconds (3 s by default: a
look around the station and the counters beside it, and the decision to go back; a modelling
choice, not measured) and then corrects its belief; told its goal meanwhile, it stops looking. A
human unaware that its action must wait likewise tries and looks ``search`` seconds before its
confusion hazard may let it work out why alone.

An explanation is read first: the human stands while it reads the text at its ``reading_wpm`` and
acts on it ``reaction`` seconds later (a text it read before it recognises at a glance). It is
retained with probability ``retention``; the human then takes in what it actually said (and, with
probability ``hint``, that a sub-task it pursued unaware that it must wait does wait): the sub-task
named as its expected goal goes first in its queue (and it switches to it unless it has started its
current one), the robot's named goal is the robot's, and at level 3 the fluents shown (the
pre-conditions of its expected action and the fluent it is wrong about) replace its belief of them,
and a sub-task it was told must wait is no longer believed possible.
A retained explanation that names no goal for it changes nothing in its queue.

``erring`` is the ground truth the measurements use: the human's intention now (its current
sub-task, or the one it would choose, and the action it would do next in it; none = idle)
differs from what the same human would do with
the error removed (a copy of its belief without the error, kept in step with what it is told;
the episode gives that copy the robot's new plan on every replan).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from xcook.compiler import ir
from xcook.runtime.sampling import noisy_path
from xcook.runtime.world import World

ErrorKind = Literal["none", "order", "assignment", "precondition", "fluent"]
ERRORS: tuple[ErrorKind, ...] = ("none", "order", "assignment", "precondition", "fluent")
# the cause of disparity (Sec. V) each belief error is: order, assignment or fluent
CAUSE: dict[str, str] = {"order": "order", "precondition": "order", "assignment": "assignment", "fluent": "fluent"}


@dataclass(frozen=True)
class HumanTraits:
    """One participant. Defaults: a careful, rational participant with a correct belief."""

    error: ErrorKind = "none"
    rationality: float = 3.0  # inverse temperature of the path noise (higher = straighter)
    retention: float = 0.9  # probability an explanation is understood and kept
    patience: float = 20.0  # mean seconds idle before it works out what to do by itself
    speed: float = 1.0  # factor on the spec's speed
    search: float = 3.0  # seconds it looks for what it believed at a station before it accepts it is not so
    reading_wpm: float = 238.0  # silent reading rate, words per minute (Brysbaert 2019: adults' mean)
    reaction: float = 0.5  # seconds from having read an explanation to acting on it (a choice reaction)
    hint: float = 1.0  # probability that being told another goal than a sub-task it pursues unaware that it
    # must wait teaches it that this one waits (the paper's premise: the expected sub-goal corrects it)
    step_hint: float = 1.0  # probability that being told its next step teaches it that the step is not done
    # (a fluent error: the apple it believed on the board is not)
    recur: float = 0.0  # probability that its error, knowledge of the recipe, recurs in each later order
    transfer: float = 1.0  # probability that what it learned of its error in one order carries into the later ones
    resumption: float = 0.0  # seconds it takes to resume its own goal after an explanation that did not change it
    skim: float = 0.0  # probability that it reads an explanation to do (Sticht et al. 1977): it stops at the
    # sentence that names its goal and acts on it, leaving the rest unread
    pause: float = 0.0  # median seconds it stands after finishing an action before it moves on
    pause_spread: float = 0.0  # log-sd of those pauses (each pause drawn log-normal)


def sample_population(n: int, seed: int, *, error_rates: dict[str, float] | None = None) -> list[HumanTraits]:
    """``n`` participants: error kind by ``error_rates`` (default 40% none, 15% each of the others),
    rationality log-normal around 3, retention Beta(8, 2), patience 10-30 s, speed N(1, 0.08); the
    look ``search`` is every participant's default (not drawn, so earlier populations stay the same)."""
    rates = error_rates or {"none": 0.4, "order": 0.15, "assignment": 0.15, "precondition": 0.15, "fluent": 0.15}
    kinds = list(rates)
    p = np.array([rates[k] for k in kinds], dtype=float)
    rng = np.random.default_rng(seed)
    reading = np.random.default_rng([seed, 1])  # its own stream: the other traits are as they were before it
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
                reading_wpm=reading_rate(reading, READING_WPM, READING_SD),
                reaction=reaction_time(reading, REACTION, REACTION_SD),
            )
        )
    return out


# Reading and reacting to an explanation (docs/runtime.md, "Reading an explanation"):
READING_WPM, READING_SD = 238.0, 32.0  # Brysbaert (2019): silent reading of English non-fiction, mean 238 wpm,
# most adults 175-300 wpm (taken as the mean -/+ 2 SD)
REACTION, REACTION_SD = 0.5, 0.1  # a choice reaction: simple visual reaction ~0.23 s (Woods et al. 2015) plus
# ~0.15 s per bit of choice (Hick 1952) among a person's few next sub-tasks (1-2 bits)


def reading_rate(rng: np.random.Generator, mean: float, sd: float) -> float:
    """One participant's reading rate (wpm): normal, clipped to [100, 500]."""
    return float(np.clip(rng.normal(mean, sd), 100.0, 500.0))


def reaction_time(rng: np.random.Generator, mean: float, sd: float) -> float:
    """One participant's reaction time (s): normal, clipped to [0.2, 2]."""
    return float(np.clip(rng.normal(mean, sd), 0.2, 2.0))


def reading_time(words: int, wpm: float) -> float:
    """Seconds to read ``words`` words at ``wpm`` words per minute."""
    return 60.0 * words / wpm


@dataclass
class Belief:
    queue: list[str]
    robot: set[str] = field(default_factory=set)  # sub-tasks it believes are another agent's
    unaware: set[str] = field(default_factory=set)  # believed possible although not ready
    fluents: dict[str, bool] = field(default_factory=dict)  # atoms it is wrong about -> believed truth
    told: set[str] = field(default_factory=set)  # sub-tasks an explanation named as its goal
    # its error where it recurs in the later orders: the sub-task (or atom) of the first order it concerns
    # -> what it believes wrongly of its counterparts (``Lesson``), undone when it learns the first one
    lessons: dict[str, Lesson] = field(default_factory=dict)
    plan: list[str] = field(default_factory=list)  # its sub-tasks as the plan had them (where a lesson puts one back)

    def copy(self) -> Belief:
        return Belief(list(self.queue), set(self.robot), set(self.unaware), dict(self.fluents), set(self.told),
                      dict(self.lessons), list(self.plan))

    def believed(self, world_fluents: set[str]) -> set[str]:
        """f^h: the world's fluents as this belief sees them."""
        wrong_true = {a for a, v in self.fluents.items() if v}
        wrong_false = {a for a, v in self.fluents.items() if not v}
        return (world_fluents - wrong_false) | wrong_true


@dataclass(frozen=True)
class Lesson:
    """An error of recipe knowledge in the later orders: ``kind`` (the error) and, per later order,
    what it believes wrongly there - a swapped pair of sub-tasks (``order``), a sub-task (``assignment``,
    ``precondition``) or an atom (``fluent``)."""

    kind: ErrorKind
    later: tuple[tuple[str, ...], ...]


def counterparts(world: World, sid: str) -> list[str]:
    """The sub-tasks that play ``sid``'s part in the later orders: of the same method, at the same rank
    among that method's sub-tasks of their order (the third apple of the second juice)."""
    tasks = world.tasks
    roots = tasks.order_roots()
    node = world.aog.node(sid)
    method = node.method if isinstance(node, ir.AndNode) else None
    home = next((i for i, r in enumerate(roots) if sid in tasks.subtasks_under(r)), None)
    if method is None or home is None:
        return []

    def alike(root: str) -> list[str]:
        return [s for s in tasks.subtasks_under(root)
                if isinstance(n := world.aog.node(s), ir.AndNode) and n.method == method]

    rank = alike(roots[home]).index(sid)
    return [same[rank] for same in map(alike, roots[home + 1:]) if rank < len(same)]


def make_belief(world: World, own: list[str], robot_own: list[str], traits: HumanTraits,
                rng: np.random.Generator, agent: str = "human") -> Belief:
    """The belief ``traits.error`` gives, from the plan's sub-tasks for the human and the others. The
    error is knowledge of the recipe: where it first shows, it recurs, with probability ``recur``
    each, at its counterparts in the later orders (``counterparts``, ``Belief.lessons``)."""
    belief = Belief(list(own), set(robot_own), plan=list(own))
    first = list(belief.queue)
    mine = set(belief.queue)

    def later(sid: str) -> list[str]:
        return [c for c in counterparts(world, sid) if c in mine and _draw(rng, traits.recur)]

    if traits.error == "order" and len(first) >= 2:
        pairs = [(first[0], first[1])]
        pairs += [p for p in zip(later(first[0]), later(first[1]), strict=False)]
        for a, b in pairs:
            i, j = belief.queue.index(a), belief.queue.index(b)
            belief.queue[i], belief.queue[j] = b, a
        belief.lessons[first[0]] = Lesson("order", tuple(pairs[1:]))
    elif traits.error == "assignment" and first:
        victim = first[int(rng.integers(len(first)))]
        again = later(victim)
        for sid in (victim, *again):
            belief.queue.remove(sid)
            belief.robot.add(sid)
        belief.lessons[victim] = Lesson("assignment", tuple((c,) for c in again))
    elif traits.error == "precondition":
        blocked = [s for s in first if not world.tasks.ready(s, frozenset())]
        if blocked:
            victim = blocked[int(rng.integers(len(blocked)))]
            again = later(victim)
            for sid in (victim, *again):  # tried first (its counterparts: first in their order)
                start = 0 if sid == victim else next(i for i, s in enumerate(belief.queue)
                                                     if _same_order(world, s, sid))
                belief.queue.remove(sid)
                belief.queue.insert(start, sid)
                belief.unaware.add(sid)
            belief.lessons[victim] = Lesson("precondition", tuple((c,) for c in again))
    elif traits.error == "fluent" and first:
        # an atom that sends it past the first steps of a sub-task, else an effect of a sub-task's last action
        # that an action outside it needs (in its first sub-task that has one): believing it, it believes the
        # sub-task done
        found = skip_atoms if any(skip_atoms(world, s, agent) for s in first) else done_atoms
        options, sid = next(((o, s) for s in first if (o := found(world, s, agent))), ([], ""))
        if options:
            k = int(rng.integers(len(options)))
            belief.fluents[options[k]] = True
            again = [o[k] for c in later(sid) if len(o := found(world, c, agent)) > k]
            for atom in again:
                belief.fluents[atom] = True
            belief.lessons[options[k]] = Lesson("fluent", tuple((a,) for a in again))
    return belief


def _draw(rng: np.random.Generator, p: float) -> bool:
    """A draw with probability ``p`` (none for 0 and 1: the random stream stays as it was)."""
    return p >= 1 or (p > 0 and bool(rng.random() < p))


def _same_order(world: World, a: str, b: str) -> bool:
    return any(a in (under := world.tasks.subtasks_under(r)) and b in under for r in world.tasks.order_roots())


def done_atoms(world: World, sid: str, agent: str) -> list[str]:
    """Atoms a person may wrongly believe true that make ``sid`` look done: effects of its last action
    that an action outside it needs, false now, about the world (the plate already at the counter)."""
    terms = world.tasks.subtasks[sid].terminals
    if not terms:
        return []
    last = world.bound(terms[-1], agent).add
    return sorted(a for a in world.pending_effects(sid, agent) & last if agent not in ir.atom_parts(a)[1:])


def skip_atoms(world: World, sid: str, agent: str) -> list[str]:
    """Atoms a person may wrongly believe true that send it past the first steps of ``sid``: false
    now, about the world (not the agent's own hands), made true by one of its actions and needed by
    the next, which is at another station than the sub-task's first action."""
    terms = world.tasks.subtasks[sid].terminals
    if not terms:
        return []
    first = world.tasks.terminal(terms[0]).station
    out: set[str] = set()
    for tid, nxt in zip(terms, terms[1:], strict=False):
        if world.tasks.terminal(nxt).station in (None, first):
            continue
        for atom in world.bound(tid, agent).add & world.bound(nxt, agent).pre:
            if atom not in world.fluents and agent not in ir.atom_parts(atom)[1:]:
                out.add(atom)
    return sorted(out)


class SimulatedHuman:
    """One simulated participant. ``truth``: the same belief without the error (built from the same
    plan with ``error="none"``), kept in step, for ``erring``."""

    def __init__(self, world: World, traits: HumanTraits, belief: Belief, rng: np.random.Generator,
                 name: str = "human", truth: Belief | None = None) -> None:
        self.name = name
        self.world = world
        self.traits = traits
        self.belief = belief
        self.truth = truth if truth is not None else belief.copy()
        self.initial_error = traits.error
        self.rng = rng
        self.current: str | None = None
        self.confused = False
        self._target: str | None = None
        self._seen: set[str] = set()  # believed atoms it saw do not hold, and looks for
        self._looking = 0.0  # since when
        self._stuck: tuple[str, float] | None = None  # an action it stands at that cannot start, since when
        self._reading: tuple[float, Heard | None] | None = None  # reads an explanation until then; what it keeps
        self._read_texts: set[str] = set()  # the explanations' texts it has read
        self._last_action = 0.0  # when the last action it saw of its own started or finished
        self._pause_until = 0.0  # it stands after finishing an action until then
        world.bodies[name].speed *= traits.speed

    # -- what it believes -------------------------------------------------------------------

    def _possible(self, sid: str, b: Belief) -> bool:
        w = self.world
        tasks = w.tasks
        if self.name not in tasks.subtasks[sid].agents or w.work_done(sid) or tasks.dead(sid, w.begun):
            return False
        if any(w.performer.get(t, self.name) != self.name for t in tasks.subtasks[sid].terminals):
            return False  # someone else took it
        if sid not in b.told and self.next_action(sid, b) is None:
            return False  # it believes every step of it done: nothing to do
        return sid in b.unaware or tasks.ready(sid, w.done)

    def next_action(self, sid: str, b: Belief) -> str | None:
        """The action of ``sid`` it believes it must do next: the first not done, or the one after
        the last not begun whose effects include an atom it wrongly believes true (None: it believes
        the sub-task done; a sub-task it was told to do goes on from the first not done)."""
        w = self.world
        pending = [t for t in w.tasks.subtasks[sid].terminals if t not in w.done]
        wrong = {a for a, v in b.fluents.items() if v}
        if not pending or not wrong or pending[0] in w.begun:
            return pending[0] if pending else None
        for i in range(len(pending) - 1, -1, -1):
            if w.bound(pending[i], self.name).add & wrong:
                if i + 1 < len(pending):
                    return pending[i + 1]
                return pending[0] if sid in b.told else None
        return pending[0]

    def _choose(self, b: Belief) -> str | None:
        """The first sub-task of the queue it believes possible (pure: ``act`` prunes the queue)."""
        return next((sid for sid in b.queue if self._possible(sid, b)), None)

    def _pending(self, b: Belief) -> bool:
        """Its queue still holds a sub-task that is not finished and not dead."""
        w = self.world
        return any(not w.work_done(s) and not w.tasks.dead(s, w.begun) for s in b.queue)

    def _nearest_available(self) -> str | None:
        w = self.world
        options = [s for s in w.tasks.available(self.name, w.done, None, w.begun) if self._possible(s, self.belief)]
        if not options:
            return None
        cell = w.cell(self.name)

        def cost(sid: str) -> tuple[int, str]:
            station = w.tasks.target_station(sid, w.done)
            d = w.kitchen.station_distances(station).get(cell, 1 << 20) if station else 0
            return d, sid

        return min(options, key=cost)

    def _committed(self, sid: str | None = None) -> bool:
        """It has started this (default: its current) sub-task."""
        sid = self.current if sid is None else sid
        if sid is None:
            return False
        w = self.world
        return any(t in w.done or t in w.running for t in w.tasks.subtasks[sid].terminals)

    def intention(self) -> str | None:
        """The sub-task it pursues now, or the one it would take up (None: idle)."""
        w = self.world
        if (self.current is not None and not w.work_done(self.current)
                and (self._committed() or self._possible(self.current, self.belief))):
            return self.current
        return self._choose(self.belief)

    @property
    def erring(self) -> bool:
        """Its belief misleads it now: what it pursues is not what it would pursue without the error
        (the sub-task, or within the same sub-task the action it believes next), or it stands confused
        where it would have something to do without the error (confused and waiting alike - nothing to
        do either way - it acts as it would without the error)."""
        return self._erring(self._choose(self.truth))

    def _erring(self, right: str | None) -> bool:
        """``erring``, given what it would pursue without the error."""
        mine = self.intention()
        if not self._alike(mine, right) or (self.confused and right is not None):
            return True
        # the same sub-task: is the action it believes next the right one?
        return mine == right and mine is not None and self.next_action(mine, self.belief) != self.next_action(
            mine, self.truth)

    @property
    def misled(self) -> bool:
        """Its belief makes it act otherwise now: ``erring``, and not walking a step that brings it
        closer to where the same human without the error would go (a wrong belief that still sends
        it the right way has cost nothing yet: the board one cell past the basket)."""
        right = self._choose(self.truth)
        if not self._erring(right):
            return False
        w = self.world
        tid = self.next_action(right, self.truth) if right is not None else None
        station = w.tasks.terminal(tid).station if tid is not None else None
        body = w.bodies[self.name]
        if station is None or body.busy or not body.moving:
            return True
        dist = w.kitchen.station_distances(station)
        here = w.cell(self.name)
        ahead = next((c for c in map(w.kitchen.cell_of, body.path) if c != here), here)
        return ahead not in dist or here not in dist or dist[ahead] >= dist[here]

    def _alike(self, a: str | None, b: str | None) -> bool:
        """The same sub-task, or one of the same method starting at the same station (another lettuce)."""
        if a is None or b is None:
            return a == b
        w = self.world
        na, nb = w.aog.node(a), w.aog.node(b)
        first = w.tasks.terminal(w.tasks.subtasks[a].terminals[0]).station
        return a == b or (isinstance(na, ir.AndNode) and isinstance(nb, ir.AndNode) and na.method == nb.method
                          and na.method is not None
                          and w.tasks.terminal(w.tasks.subtasks[b].terminals[0]).station == first)

    # -- acting -------------------------------------------------------------------------------

    def _perceive(self) -> None:
        """At a station it sees the fluents about the station and the objects there (``_notice``)."""
        w = self.world
        body = w.bodies[self.name]
        for atom, value in list(self.belief.fluents.items()):
            if value == (atom in w.fluents):
                del self.belief.fluents[atom]  # the world came to agree with it
                self._seen.discard(atom)
        if body.moving or not self.belief.fluents:
            return
        cell = w.cell(self.name)
        here = {st for st in w.kitchen.stations if cell in w.kitchen.access(st)}
        seen = set(here) | {self.name}
        for f in w.fluents:
            parts = ir.atom_parts(f)
            if any(p in here for p in parts[1:]):
                seen.update(parts[1:])
        self._notice(a for a in self.belief.fluents if any(p in seen for p in ir.atom_parts(a)[1:]))

    def _notice(self, atoms: Iterable[str]) -> None:
        """It sees that these atoms it believed do not hold: it starts looking for what it expected."""
        new = set(atoms) - self._seen
        if new and not self._seen:
            self._looking = self.world.t
        self._seen |= new

    def _searching(self) -> bool:
        """It saw that something it believed does not hold (the apple it came to slice is not on the
        board) and looks for it, standing, ``traits.search`` seconds before it accepts what it sees
        (then its belief of those atoms is the world's)."""
        if not self._seen:
            return False
        if self.world.t - self._looking < self.traits.search - 1e-9:
            return True
        self._accept()
        return False

    def _accept(self) -> None:
        for atom in self._seen:
            if self.belief.fluents.pop(atom, None) is not None:
                self._learn(atom, "fluent")
        self._seen.clear()

    def _learn(self, key: str, kind: ErrorKind) -> None:
        """It found out that its ``kind`` error about ``key`` (a first-order sub-task or atom) was wrong;
        with probability ``transfer`` it knows better at the counterparts in the later orders too."""
        b = self.belief
        lesson = b.lessons.get(key)
        if lesson is None or lesson.kind != kind:
            return
        del b.lessons[key]
        if not self._learns(self.traits.transfer):
            return
        for item in lesson.later:
            if kind == "order" and all(sid in b.queue for sid in item):
                i, j = b.queue.index(item[0]), b.queue.index(item[1])
                b.queue[i], b.queue[j] = b.queue[j], b.queue[i]
            elif kind == "assignment" and item[0] in b.robot:
                b.robot.discard(item[0])
                rank = {sid: i for i, sid in enumerate(b.plan)}
                b.queue.insert(sum(1 for sid in b.queue if rank.get(sid, -1) < rank[item[0]]), item[0])
            elif kind == "precondition":
                b.unaware.discard(item[0])
            elif kind == "fluent":
                b.fluents.pop(item[0], None)

    def _pausing(self) -> bool:
        """It stands a moment after finishing an action before it moves on (``pause``: log-normal with
        median ``pause`` and log-sd ``pause_spread``; none when ``pause`` is 0)."""
        body = self.world.bodies[self.name]
        if self.traits.pause <= 0:
            return False
        if body.last_action_time != self._last_action:
            self._last_action = body.last_action_time
            if not body.busy:  # it finished one
                pause = self.traits.pause * float(np.exp(self.rng.normal(0.0, self.traits.pause_spread)))
                self._pause_until = self.world.t + pause
        return not body.busy and self.world.t < self._pause_until - 1e-9

    def act(self) -> None:
        """Decide this tick's command (call before ``World.step``)."""
        w = self.world
        body = w.bodies[self.name]
        self._perceive()
        if self._read() or self._pausing():
            return
        if body.busy or self._searching():
            return
        for b in (self.belief, self.truth):
            b.queue = [s for s in b.queue if not w.work_done(s) and not w.tasks.dead(s, w.begun)]
        if self.current is not None and (w.work_done(self.current)
                                         or not (self._committed() or self._possible(self.current, self.belief))):
            self.current = None
        if self.current is None:
            self.current = self._choose(self.belief)
            if self.current is None:
                work = w.tasks.available(self.name, w.done, None, w.begun)
                # waiting is not confusion while someone else (or a process, such as a grill) works
                # towards its later sub-tasks, nor when what is left it believes another agent's; when
                # nothing else moves, acts or runs, it is: the sub-task it waits for is nobody's
                stalled = not w.processes and not any(b.busy or b.moving for n, b in w.bodies.items()
                                                      if n != self.name)
                unclaimed = any(s not in self.belief.robot for s in work)
                self.confused = bool(work) and ((unclaimed and not self._pending(self.belief)) or stalled)
                if self.confused and self.rng.random() < w.tick / self.traits.patience:
                    self.current = self._nearest_available()  # works it out alone
                    if self.current is not None:
                        self.belief.queue.insert(0, self.current)
                        if self.current in self.belief.robot:
                            self.belief.robot.discard(self.current)
                            self._learn(self.current, "assignment")
                if self.current is None:
                    if not self.confused:
                        self._walk_ahead()
                    return
        self.confused = False
        tid = self.next_action(self.current, self.belief)
        if tid is None or tid in w.running:
            return
        station = w.tasks.terminal(tid).station
        if station is not None and not w.at_station(self.name, station):
            self._stuck = None
            if self._target != station or not body.moving:
                self._walk(station)
            return
        self._target = None
        if w.can_start(self.name, tid):
            w.start(self.name, tid)
        elif self._look(tid):
            return  # it came to do an action that cannot start and sees why: it looks, then knows better
        elif self.current in self.belief.unaware or not w.tasks.ready(self.current, w.done):
            self.confused = True  # stands at the station and cannot do it
            if self._stuck is None or self._stuck[0] != tid:
                self._stuck = (tid, w.t)
            looked = w.t - self._stuck[1] >= self.traits.search - 1e-9  # it tries and looks first
            if self.rng.random() < w.tick / self.traits.patience and looked:  # then works out why, alone
                self.belief.unaware.discard(self.current)
                self._learn(self.current, "precondition")
                self.current = None

    def _ahead(self, b: Belief) -> str | None:
        """The next sub-task of its queue when that one must wait for others (None: it has one it can
        do, or nothing of its own is left)."""
        w = self.world
        for sid in b.queue:
            st = w.tasks.subtasks[sid]
            if (self.name not in st.agents or w.work_done(sid) or w.tasks.dead(sid, w.begun)
                    or any(w.performer.get(t, self.name) != self.name for t in st.terminals)):
                continue
            return None if self._possible(sid, b) else sid
        return None

    def _walk_ahead(self) -> None:
        """Its next sub-task must wait for another agent's work: it walks to where that one begins
        and waits there, as the plan has it do (it starts the moment the sub-task is ready)."""
        w = self.world
        sid = self._ahead(self.belief)
        tid = self.next_action(sid, self.belief) if sid is not None else None
        station = w.tasks.terminal(tid).station if tid is not None else None
        if station is None or w.at_station(self.name, station):
            return
        if self._target != station or not w.bodies[self.name].moving:
            self._walk(station)

    def _look(self, tid: str) -> bool:
        """Standing at the action it came to do, it sees whether its pre-conditions hold: it notices
        what it wrongly believed about them. Returns whether it noticed anything."""
        bd = self.world.bound(tid, self.name)
        wrong = [a for a in self.belief.fluents if a in bd.pre or a in bd.pre_not]
        self._notice(wrong)
        return bool(wrong)

    def _walk(self, station: str) -> None:
        w = self.world
        dist = w.work_distances(self.name, station)
        path = noisy_path(w.kitchen, w.cell(self.name), dist, self.traits.rationality, self.rng)
        w.command_path(self.name, path)
        self._target = station

    # -- explanations -------------------------------------------------------------------------

    def receive(self, heard: Heard) -> bool:
        """An explanation, as what it told this human. Returns whether it will be retained. The human
        reads it first - ``heard.words`` at its ``reading_wpm``; a text it has read before it
        recognises at a glance - and acts on it ``reaction`` seconds after (:meth:`_read`); meanwhile
        it stands (it cannot read and steer at once), though an action it is doing goes on. A new
        explanation cuts the reading of the last one short: what it had retained of that one it takes
        in at once."""
        retained = self.rng.random() < self.traits.retention
        if self._reading is not None and self._reading[1] is not None:
            self._take_in(self._reading[1])
        # a text it has read before it recognises at a glance: only the reaction
        words = 0 if heard.text in self._read_texts else heard.words
        if 0 < heard.lead < words and self._learns(self.traits.skim):
            words = heard.lead
        self._read_texts.add(heard.text)
        until = self.world.t + reading_time(words, self.traits.reading_wpm) + self.traits.reaction
        if self._interrupted(heard):
            until += self.traits.resumption
        self._reading = (until, heard if retained else None)
        self._read()
        return retained

    def _interrupted(self, heard: Heard) -> bool:
        """The explanation interrupts what it is doing without changing it (it names no goal, or the one
        it pursues and the step it believes next): it then needs ``resumption`` seconds to take up its
        own goal again (Altmann & Trafton 2004)."""
        body = self.world.bodies[self.name]
        mine = self.intention()
        if not (body.busy or body.moving) or mine is None or heard.goal not in (None, mine):
            return False
        return heard.goal is None or heard.step in (None, self.next_action(mine, self.belief))

    def _read(self) -> bool:
        """Whether it is still reading an explanation (it stands: stopped now if it walked); once it
        has read it and reacted, it takes in what it retained."""
        if self._reading is None:
            return False
        until, heard = self._reading
        w = self.world
        if w.t < until - 1e-9:
            if w.bodies[self.name].moving:
                self._target = None
                w.command_stop(self.name)
            return True
        self._reading = None
        if heard is not None:
            self._take_in(heard)
        return False

    @property
    def reading(self) -> bool:
        """It is reading an explanation now (or reacting to one it has read)."""
        return self._reading is not None and self.world.t < self._reading[0] - 1e-9

    def _take_in(self, heard: Heard) -> None:
        """What a retained explanation changes in its belief (see the module docstring). Told another
        goal than the sub-task it pursues while unaware that that one must wait (a ``precondition``
        error), it learns that it waits, with probability ``hint``: the paper's premise that telling a
        novice the expected sub-goal corrects the order it did not know (before, only level 3's "X must
        wait for Y" did, and the error came back at its next sub-task)."""
        pursued = self.current
        if (heard.goal is not None and pursued is not None and pursued != heard.goal
                and pursued in self.belief.unaware and self._learns(self.traits.hint)):
            self.belief.unaware.discard(pursued)
            self._learn(pursued, "precondition")
        if heard.goal is not None:
            if heard.goal in self.belief.robot:
                self._learn(heard.goal, "assignment")  # told its own what it believed another's
            self._learn(heard.goal, "order")
            if heard.step is not None and self._learns(self.traits.step_hint):
                self._told_step(heard.goal, heard.step)
        for sid in heard.must_wait:
            if sid in self.belief.unaware:
                self._learn(sid, "precondition")
        for b in (self.belief, self.truth):
            for sid in heard.others_goals:
                b.robot.add(sid)
                if sid in b.queue:
                    b.queue.remove(sid)
            if heard.goal is not None:
                b.robot.discard(heard.goal)
                if heard.goal in b.queue:
                    b.queue.remove(heard.goal)
                b.queue.insert(0, heard.goal)
                b.told.add(heard.goal)
            b.unaware -= set(heard.must_wait)
        for atom, value in heard.fluents.items():  # level 3: the world as shown
            if atom in self.belief.fluents and self.belief.fluents[atom] != value:
                del self.belief.fluents[atom]
                self._seen.discard(atom)
                self._learn(atom, "fluent")
        if heard.goal is not None:
            self._accept()  # told what to do, it stops looking and takes what it saw as so
        if self.current in heard.must_wait and not self._committed():
            self._drop_current()
        if heard.goal is not None and self.current != heard.goal and not self._committed():
            self._drop_current()

    def _told_step(self, sid: str, step: str) -> None:
        """Told that its next step in ``sid`` is ``step``, it takes that step as not done yet: it no
        longer believes true what the steps from ``step`` to the one it believed next make true (it
        believed the apple on the board; told to pick it up at the box, it knows it is not)."""
        w = self.world
        pending = [t for t in w.tasks.subtasks[sid].terminals if t not in w.done]
        believed = self.next_action(sid, self.belief)
        if step not in pending:
            return
        end = pending.index(believed) if believed in pending else len(pending)
        made = {a for t in pending[pending.index(step):end] for a in w.bound(t, self.name).add}
        for atom in sorted(made & {a for a, v in self.belief.fluents.items() if v}):
            del self.belief.fluents[atom]
            self._seen.discard(atom)
            self._learn(atom, "fluent")

    def _learns(self, p: float) -> bool:
        """A draw with probability ``p`` (none for 0 and 1: the random stream stays as it was)."""
        return _draw(self.rng, p)

    def _drop_current(self) -> None:
        self.current = None
        self._target = None
        self.world.command_stop(self.name)


@dataclass(frozen=True)
class Heard:
    """What an explanation told the human: its expected goal (None: not named), the goals it named
    as the robots', sub-tasks it said must wait, and the fluents it showed (atom -> truth)."""

    goal: str | None = None
    others_goals: tuple[str, ...] = ()
    must_wait: tuple[str, ...] = ()
    fluents: dict[str, bool] = field(default_factory=dict)
    text: str = ""  # the text shown: what the human has to read
    step: str | None = None  # the action it named as the human's next step (level 1 on)
    lead: int = 0  # the words up to the end of the sentence that names the human's goal (0: none does)

    @property
    def words(self) -> int:
        return len(self.text.split())
