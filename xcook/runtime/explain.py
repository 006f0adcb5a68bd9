"""Explanations (Sec. V): when to explain (timing policies) and what to say (three content levels).

Timing, the paper's three conditions (all respect a cool-down after the previous explanation):

* ``control`` - never;
* ``heuristic`` - after ``heuristic_idle`` (9.3) seconds without a human action, counted from the
  human's last action (start or end of an atomic action) or the last explanation, whichever is
  later; never while the human is performing an action;
* ``mind`` - when there has been a disparity for ``mind_patience`` seconds: ``P(pg^h = pg^r) <
  tau`` (and, from the runtime, the evidence against the plan's expectation by a Bayes factor,
  see :meth:`xcook.runtime.mind.RobotMind.disparity`), the patience counted while the disparity is
  evident (the Bayes factor holds on every tick, ``Signals.evident``).

Content, as data (:class:`Content`) and text; each level includes the ones below it:

1. both agents' expected sub-goals ("My current goal is preparing the lettuce. Meanwhile, your
   expected goal is fetching the plate."); only ready sub-tasks are named: an agent whose next
   sub-task must wait is "waiting for" what it waits for;
2. both agents' next atomic actions: the robot's real one (running, or the next it will execute),
   or what it is waiting for;
3. the fluent change of the human's expected action: the state before (its pre-conditions) and
   after (its effects), and, when the robot infers that the human is wrong about a fluent, that
   fluent as it is; drawn as pictures by :mod:`xcook.render.diff`.

The robot also infers the *cause* of the disparity (:func:`diagnose`, Sec. V's three causes): of
the beliefs with one error that could make the human act against the plan (:func:`hypotheses`:
``order`` - another sub-task of its own first, or one that must wait; ``assignment`` - another
agent's sub-task, or idle, believing its own someone else's; ``fluent`` - an atom about the world
believed wrongly, which sends it to an action that cannot start), the one that makes the observed
walk since the human's last action most likely (:func:`likelihood`), with a prior per cause.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Literal, Protocol

from xcook.compiler import ir
from xcook.phrasing import Speech, capitalize, join
from xcook.runtime.inference import Posterior
from xcook.runtime.params import DEFAULT, Params
from xcook.runtime.tasks import TaskModel
from xcook.runtime.world import World

Condition = Literal["control", "heuristic", "mind"]
CONDITIONS: tuple[Condition, ...] = ("control", "heuristic", "mind")


# -- timing -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Signals:
    """What a timing policy sees on one tick."""

    t: float
    human_last_action: float  # time of the human's last action start or end
    human_busy: bool  # performing an atomic action now
    p_match: float  # P(pg^h_hat = pg^r)
    disparity: bool | None = None  # the runtime's disparity test; None: p_match < tau
    evident: bool = True  # the disparity is on evidence now (RobotMind.evident): mind's patience runs only then


class TimingPolicy(Protocol):
    name: str

    def decide(self, s: Signals) -> str | None:
        """The trigger (a short reason) when an explanation is due now, else None."""
        ...

    def fired(self, t: float) -> None: ...


class Control:
    name = "control"

    def decide(self, s: Signals) -> str | None:
        return None

    def fired(self, t: float) -> None:
        return None


@dataclass
class Heuristic:
    idle: float = 9.3
    cooldown: float = 8.0
    name: str = "heuristic"
    last: float = float("-inf")

    def decide(self, s: Signals) -> str | None:
        if s.human_busy or s.t - self.last < self.cooldown - 1e-9:
            return None
        quiet_since = max(s.human_last_action, self.last)
        if s.t - quiet_since >= self.idle - 1e-9:
            return f"no human action for {s.t - s.human_last_action:.1f} s"
        return None

    def fired(self, t: float) -> None:
        self.last = t


@dataclass
class Mind:
    tau: float = 0.35
    patience: float = 1.0
    cooldown: float = 8.0
    name: str = "mind"
    last: float = float("-inf")
    below_since: float | None = None

    def decide(self, s: Signals) -> str | None:
        # the patience runs while the disparity is on evidence (the Bayes factor against the plan's
        # expectation holds on the tick), not only while P(match) < tau holds it: a step or two of a
        # noisy walk that looks like another sub-task, or a human walking back from where it saw its
        # mistake (its walk there still in the evidence), keeps P(match) low without being against the
        # plan for a whole second
        held = s.p_match < self.tau if s.disparity is None else s.disparity and s.evident
        if not held:
            self.below_since = None
            return None
        if self.below_since is None:
            self.below_since = s.t
        if s.t - self.below_since >= self.patience - 1e-9 and s.t - self.last >= self.cooldown - 1e-9:
            return f"P(pg^h = pg^r) = {s.p_match:.2f} < tau = {self.tau:.2f}"
        return None

    def fired(self, t: float) -> None:
        self.last = t
        self.below_since = None


def make_policy(condition: str, params: Params) -> Control | Heuristic | Mind:
    if condition == "heuristic":
        return Heuristic(params.heuristic_idle, params.cooldown)
    if condition == "mind":
        return Mind(params.tau, params.mind_patience, params.cooldown)
    return Control()


# -- content ------------------------------------------------------------------------------------


CauseKind = Literal["order", "assignment", "fluent"]
CAUSES: tuple[CauseKind, ...] = ("order", "assignment", "fluent")  # an exact tie goes to the first


@dataclass(frozen=True)
class Cause:
    """The robot's reading of a disparity: why the human does what it does."""

    kind: CauseKind
    inferred: str | None  # the sub-task the human is inferred to pursue (None: idle or none of them)
    fluent: str | None = None  # the atom the human is wrong about (kind 'fluent')
    truth: bool | None = None  # the atom's real value
    waits_for: str | None = None  # the inferred sub-task must wait for this one
    p: float = 1.0  # the posterior probability of this kind of cause (diagnose)
    fits: bool = True  # what was observed does not contradict the hypothesis itself (it stood no longer than it would)
    p_self: float = 1.0  # the posterior probability of this very hypothesis (this atom, this sub-task)
    rivals: tuple[Cause, ...] = ()  # the other causes at least half as likely, each by its likeliest hypothesis
    # whether the evidence singles this cause out (p >= Params.cause_name): else the explanation says what
    # answers it and what answers each of its rivals, naming none
    named: bool = True
    # whether the evidence favours this very hypothesis enough to claim it of the human (min(p, p_self) >=
    # Params.fluent_claim: "you may think ..."); else a fluent is stated as it is, claiming nothing
    claim: bool = True


@dataclass(frozen=True)
class Content:
    """What an explanation says, at all three levels: the ids and atoms (``data``) and their words."""

    robot_subtask: str | None  # named only when ready (or running)
    human_subtask: str | None  # named only when ready
    robot_goal: str  # "preparing the second lettuce"
    human_goal: str
    robot_action: str | None = None  # terminal id: running, or the next it will execute
    human_action: str | None = None
    robot_action_text: str = ""  # "cutting the second lettuce at the board"
    human_action_text: str = ""  # "cut the second lettuce at the board" (what the human is to do)
    robot_waiting: str = ""  # "for you to finish fetching the plate", "until the water is hot"
    human_waiting: str = ""
    before: list[str] = field(default_factory=list)  # fluents the human's action needs
    after_add: list[str] = field(default_factory=list)
    after_delete: list[str] = field(default_factory=list)
    cause: Cause | None = None
    goals: dict[str, str] = field(default_factory=dict)  # the causes' sub-tasks -> their words
    owners: dict[str, str] = field(default_factory=dict)  # the causes' sub-tasks pg^r gives another -> "arm2's"
    pending: list[str] = field(default_factory=list)  # the expected sub-task's effects others need, not yet true
    instead: list[str] = field(default_factory=list)  # what holds of the wrong fluent's object instead
    speaker: str = ""  # the robot that speaks
    introduce: bool = False  # several robots: the speaker says who it is
    human_first: str = ""  # "prepare the first lettuce": the human's own sub-task its expected one waits for
    words: dict[str, str] = field(default_factory=dict)  # atom (or "not atom") -> its sentence for the listener

    @property
    def claimed(self) -> bool:
        """Whether the explanation claims a belief of the human: a fluent cause the evidence favours."""
        c = self.cause
        return c is not None and c.kind == "fluent" and c.claim and c.fits

    @property
    def said_causes(self) -> list[Cause]:
        """The causes the explanation answers: the diagnosed one, and when it is not named its rivals."""
        c = self.cause
        if c is None:
            return []
        return [c] if c.named else [c, *c.rivals]

    def _say(self, atom: str, value: bool = True) -> str:
        return self.words.get(atom if value else f"not {atom}", atom)

    def sentences(self, level: int) -> list[str]:
        """The explanation's sentences up to ``level``, each said once."""
        out: list[str] = []
        if self.introduce:
            out.append(f"This is {self.speaker}.")
        if self.robot_subtask:
            out.append(f"My current goal is {self.robot_goal}.")
        else:
            out.append(f"I am waiting {self.robot_waiting}." if self.robot_waiting else
                       "I have nothing left to do in the plan.")
        if self.human_subtask and self.human_action:  # the goal, and the step it starts with (news to a human
            # who pursues that goal another way: the disparity is in its next step)
            out.append(f"Meanwhile, your expected goal is {self.human_goal}; your next step is to "
                       f"{self.human_action_text}.")
        elif self.human_subtask:
            out.append(f"Meanwhile, your expected goal is {self.human_goal}.")
        elif self.human_first:
            out.append(f"Meanwhile, you are expected to {self.human_first} first.")
        else:
            out.append(f"Meanwhile, you are expected to wait {self.human_waiting}." if self.human_waiting else
                       "Meanwhile, you have nothing left to do in the plan.")
        if level >= 2:
            if self.robot_action and self.robot_subtask:
                out.append(f"Right now I am {self.robot_action_text}.")
            if self.human_subtask and self.human_waiting:
                out.append(f"Before that, you need to wait {self.human_waiting}.")
        if level >= 3:
            out += self._cause_sentences()
            if self.human_action:
                needs = join([self._say(a) for a in self.before])
                changes = join([self._say(a) for a in self.after_add] +
                               [self._say(a, False) for a in self.after_delete])
                when = f" when {needs}" if needs else ""
                then = f"; then {changes}" if changes else ""
                out.append(f"You can {self.human_action_text}{when}{then}.")
        return list(dict.fromkeys(out))

    def _cause_sentences(self) -> list[str]:
        return [line for c in self.said_causes for line in self._answer(c)]

    def _answer(self, c: Cause) -> list[str]:
        """What corrects the human if ``c`` is why it acts as it does."""
        out = []
        if c.kind == "fluent" and c.fluent is not None and c.truth is not None:
            instead = join([self._say(a) for a in self.instead]) if c is self.cause else ""
            if self.claimed and c is self.cause:
                out.append(f"You may think {self._say(c.fluent, not c.truth)}, but {instead or 'that is not so'}.")
            elif instead or not self._says_pending(c.fluent, c.truth):
                out.append(f"Note that {instead or self._say(c.fluent, c.truth)}.")
        if c.waits_for in self.goals and c.inferred in self.goals:
            assert c.waits_for is not None and c.inferred is not None
            out.append(f"{capitalize(self.goals[c.inferred])} has to wait: {self.goals[c.waits_for]} comes first.")
        if c.kind == "order" and c.inferred is not None and self.human_subtask and self.pending:
            # skipping the expected sub-task: it is not done (the human may believe its effect holds)
            out.append(f"{capitalize(self.human_goal)} is still to be done: "
                       f"{join([self._say(a, False) for a in self.pending])} yet.")
        if c.kind == "assignment" and c.inferred in self.owners:
            assert c.inferred is not None
            out.append(f"{capitalize(self.goals[c.inferred])} is {self.owners[c.inferred]} part of the plan.")
        if c.kind == "assignment" and c.inferred is None and self.human_subtask:
            out.append(f"{capitalize(self.human_goal)} is your part of the plan.")
        return out

    def _says_pending(self, atom: str, value: bool) -> bool:
        """An answered order cause already says the atom does not hold yet ("... is still to be done: ...")."""
        return (not value and atom in self.pending and bool(self.human_subtask)
                and any(c.kind == "order" and c.inferred is not None for c in self.said_causes))

    def text(self, level: int) -> str:
        return " ".join(self.sentences(level))

    def shown_fluents(self, level: int) -> dict[str, bool]:
        """The fluents the text shows the human (atom -> its real value): level 3 only."""
        if level < 3:
            return {}
        out = dict.fromkeys(self.before, True)
        for c in self.said_causes:
            if c.kind == "order" and c.inferred is not None:
                out.update(dict.fromkeys(self.pending, False))
            if c.fluent is not None and c.truth is not None:
                out[c.fluent] = c.truth
                if c is self.cause:
                    out.update(dict.fromkeys(self.instead, True))
        return out

    def data(self) -> dict[str, object]:
        c = self.cause
        return {
            "speaker": self.speaker,
            "robot_subtask": self.robot_subtask, "human_subtask": self.human_subtask,
            "robot_goal": self.robot_goal, "human_goal": self.human_goal,
            "robot_action": self.robot_action, "human_action": self.human_action,
            "robot_action_text": self.robot_action_text, "human_action_text": self.human_action_text,
            "robot_waiting": self.robot_waiting, "human_waiting": self.human_waiting,
            "before": self.before, "after_add": self.after_add, "after_delete": self.after_delete,
            "pending": self.pending, "instead": self.instead,
            "cause": None if c is None else {"kind": c.kind, "inferred": c.inferred, "fluent": c.fluent,
                                             "truth": c.truth, "waits_for": c.waits_for, "p": round(c.p, 4),
                                             "fits": c.fits, "claimed": self.claimed, "named": c.named,
                                             "rivals": [r.kind for r in c.rivals]},
            "words": self.words,
        }


def waiting_for(world: World, speech: Speech, sid: str | None, tid: str | None, agent: str,
                owner: dict[str, str | None]) -> str:
    """What the agent's next action waits for, as words that follow "waiting": "for you to finish
    fetching the plate" (an unfinished sub-task that must come first, and who the plan gives it to),
    else "until the water is hot" (the first of its pre-conditions that does not hold); "" when it
    can go on."""
    if sid is None or tid is None or sid not in world.tasks.subtasks:
        return ""
    first = blocking_subtask(world, sid)
    if first is not None:
        who = owner.get(first)
        done = speech.subtask(world.aog, first, who, "ing")
        if who is not None and who != agent:
            return f"for {speech.agent(who, 'object')} to finish {done}"
        return f"until {done} is done"
    missing = missing_fluents(world, tid, agent)
    return f"until {speech.fluent(missing[0][0], missing[0][1])}" if missing else ""


def blocking_subtask(world: World, sid: str) -> str | None:
    """An unfinished, live sub-task ordered before ``sid`` (or before one of its ancestors)."""
    tasks = world.tasks
    for node in [sid, *tasks.ancestors(sid)]:
        for pred in tasks.before.get(node, []):
            if tasks.complete(pred, world.done):
                continue
            for other in tasks.subtasks_under(pred):
                if not tasks.finished(other, world.done) and not tasks.dead(other, world.begun):
                    return other
    return None


def missing_fluents(world: World, tid: str, agent: str) -> list[tuple[str, bool]]:
    """The action's pre-conditions that do not hold now: (atom, the value it needs)."""
    bd = world.bound(tid, agent)
    missing = [(a, True) for a in sorted(bd.pre - world.fluents)]
    return missing + [(a, False) for a in sorted(bd.pre_not & world.fluents)]


# the robot's model of how a belief moves a person (for the cause of a disparity): Params.step_beta,
# idle_step, still_rate, look and cause_prior (docs/runtime.md, "The cause of a disparity")


@dataclass(frozen=True)
class Hypothesis:
    """One belief that would explain a disparity: its cause, where it sends the human (None: it
    stays where it is), and how long, arrived there, the human stands: ``0`` (it acts), ``look``
    (it came for an action a wrong fluent made it believe possible, and sees the truth there), or
    for ever (unaware that the action must wait, it cannot tell why it cannot start)."""

    cause: Cause
    station: str | None
    stands: float = 0.0


def hypotheses(world: World, human: str, expected: set[str], planned: str | None,
               owner: dict[str, str | None], then: str | None = None, look: float = DEFAULT.look) -> list[Hypothesis]:
    """Every belief, with one error, that could make the human act against pg^r now (from the
    world as the robot knows it and the plan; ``planned``: pg^r's sub-task for the human):

    * ``order`` - it pursues another sub-task of its own (or nobody's) that is ready, or one of its
      own that must wait for another (it walks there and stands, unable to start);
    * ``assignment`` - it pursues a sub-task pg^r gives another agent (or its own way of a choice
      pg^r gives another agent: the plate the robot is to fetch), or it believes its planned sub-task
      someone else's: it goes on to the next one pg^r gives it (``then``) and, that one having to
      wait, waits where it begins; with nothing else of its own to do, it stays where it is;
    * ``fluent`` - it believes an atom true (or false) that is not (it stands ``look`` seconds at the
      action it believed possible before it accepts that it is not): pursuing its expected sub-task,
      an action of it whose one missing pre-condition (about the world, not its own hands) the
      previous step would make true (so it believes the steps before done and goes to that action),
      or its next action with a pre-condition that does not hold; or pursuing another sub-task,
      whose next action needs an effect of its expected one that does not hold yet (it believes
      that one done).
    A human in the middle of a sub-task pursues that one."""
    tasks, done = world.tasks, world.done
    others = {a for a in world.bodies if a != human}
    taken = {tasks.subtask_of[t] for t, who in world.performer.items() if who in others and t in tasks.subtask_of}
    available = [s for s in tasks.available(human, done, taken, world.begun) if not world.work_done(s)]
    current = [s for s in available if world.subtask_owner(s) == human]
    pool = sorted(current or available, key=lambda s: (s != planned, s not in expected, s))
    skipped = world.pending_effects(planned, human) if planned in tasks.subtasks else set()
    out: list[Hypothesis] = []
    for sid in pool:
        pending = [t for t in tasks.subtasks[sid].terminals if t not in done]
        if not pending:
            continue
        if sid in expected:
            for i, tid in enumerate(pending):
                if tid in world.begun:
                    continue
                miss = _world_missing(world, tid, human)
                if len(miss) == 1 and (i == 0 or miss[0][0] in world.bound(pending[i - 1], human).add):
                    atom, needed = miss[0]
                    out.append(Hypothesis(Cause("fluent", sid, fluent=atom, truth=not needed),
                                          tasks.terminal(tid).station, stands=look))
            continue
        # another agent's in pg^r (with no sub-task alike - another lettuce - the human's or nobody's),
        # or the human's way of a choice pg^r makes another agent's (it fetches the plate the robot would)
        alike = [o for o in pool if o == sid or _alike(world, o, sid)]
        theirs = all(owner.get(o) not in (None, human) for o in alike) or (
            owner.get(sid) is None and _others_branch(world, sid, human, owner))
        kind: CauseKind = "assignment" if theirs else "order"
        out.append(Hypothesis(Cause(kind, sid), tasks.terminal(pending[0]).station))
        miss = _world_missing(world, pending[0], human) if pending[0] not in world.begun else []
        if len(miss) == 1 and miss[0][0] in skipped:
            atom, needed = miss[0]
            out.append(Hypothesis(Cause("fluent", sid, fluent=atom, truth=not needed),
                                  tasks.terminal(pending[0]).station, stands=look))
    if current:
        return out
    # its planned sub-task believed another's: it walks ahead to its next one, which must wait, and waits
    # there (as a plan without the planned one would have it do)
    ahead = then if planned is not None and owner.get(planned) == human and planned in available else None
    for sid, st in tasks.subtasks.items():
        if (human in st.agents and sid not in taken and st.terminals and not tasks.ready(sid, done)
                and not tasks.finished(sid, done) and not tasks.dead(sid, world.begun)):
            first = blocking_subtask(world, sid)
            station = tasks.terminal(st.terminals[0]).station
            theirs = owner.get(sid) not in (None, human)
            out.append(Hypothesis(Cause("assignment" if theirs else "order", sid, waits_for=first), station,
                                  stands=math.inf))
            if sid == ahead:
                out.append(Hypothesis(Cause("assignment", None), station, stands=math.inf))
    # idle: its sub-task believed another's, and nothing else of its own to do (else it would do that)
    own = [sid for sid in available if owner.get(sid) == human and tasks.ready(sid, done) and sid != planned]
    if not own:
        out.append(Hypothesis(Cause("assignment", None), None))
    return out


def _alike(world: World, a: str, b: str) -> bool:
    """Two sub-tasks of one method that start at the same station (two lettuces)."""
    na, nb = world.aog.node(a), world.aog.node(b)
    subs = world.tasks.subtasks
    return (isinstance(na, ir.AndNode) and isinstance(nb, ir.AndNode) and na.method is not None
            and na.method == nb.method and bool(subs[a].terminals) and bool(subs[b].terminals)
            and world.tasks.terminal(subs[a].terminals[0]).station
            == world.tasks.terminal(subs[b].terminals[0]).station)


def _others_branch(world: World, sid: str, human: str, owner: dict[str, str | None]) -> bool:
    """Another branch of an Or choice on ``sid``'s path holds a sub-task pg^r gives another agent."""
    tasks = world.tasks
    for or_id, child in tasks.subtasks[sid].choices:
        node = world.aog.node(or_id)
        for other in getattr(node, "children", []):
            if other != child and any(owner.get(s) not in (None, human) for s in tasks.subtasks_under(other)):
                return True
    return False


def _world_missing(world: World, tid: str, human: str) -> list[tuple[str, bool]]:
    """The action's pre-conditions that do not hold, about the world (not the human's own hands)."""
    return [(a, v) for a, v in missing_fluents(world, tid, human) if human not in ir.atom_parts(a)[1:]]


def likelihood(world: World, h: Hypothesis, path: tuple[tuple[int, int], ...], still: float,
               params: Params = DEFAULT) -> float:
    """log p(the walk since the last action, the time standing still since | the hypothesis): each
    step a Boltzmann choice (``params.step_beta``) among the cell's neighbours by their distance to
    ``h.station`` (``params.idle_step`` per step for a human with nowhere to go); standing still costs
    ``params.still_rate`` per second, except where the hypothesis has it stand (idle anywhere; arrived,
    for ``h.stands`` seconds)."""
    beta = params.step_beta
    kitchen = world.kitchen
    dist = kitchen.station_distances(h.station) if h.station is not None else None
    logp = 0.0
    for a, b in zip(path, path[1:], strict=False):
        if dist is None:
            logp += math.log(params.idle_step)
        elif a in dist and b in dist:
            options = {n for n in kitchen.neighbours(a) if n in dist} | {b}
            m = min(dist[n] for n in options)
            z = sum(math.exp(-beta * (dist[n] - m)) for n in options)
            logp += -beta * (dist[b] - m) - math.log(z)
    if dist is not None and still > 0 and path:
        allowed = h.stands if dist.get(path[-1]) == 0 else 0.0
        logp -= params.still_rate * max(0.0, still - allowed)
    return logp


def diagnose(world: World, human: str, post: Posterior, expected: set[str], planned: str | None,
             owner: dict[str, str | None], then: str | None = None, params: Params = DEFAULT) -> Cause:
    """Which cause explains the disparity: inference over :func:`hypotheses`. Each cause is weighed by its
    prior (``params.cause_prior``) times the likelihood of what the robot observed since the human's last action
    (``post.path``, ``post.still``) under the cause's likeliest hypothesis: two causes that send the human
    to the same place weigh the same, however many ways each has of doing so, so the evidence and not the
    count of hypotheses decides. The heaviest cause (an exact tie - a human standing where its last action
    left it may be idle or unable to start - goes to the first of order, assignment, fluent), with that
    hypothesis, its posterior ``p``, the hypothesis' share of its cause's likelihood (``p_self``) and the
    other causes at least half as heavy as its ``rivals``. ``owner``: sub-task -> the agent pg^r gives
    it; ``then``: pg^r's sub-task for the human after ``planned``."""
    hyps = hypotheses(world, human, expected, planned, owner, then, params.look)
    if not hyps:
        inferred = post.best()
        return Cause("order", inferred if inferred in world.tasks.subtasks else None)
    scores = [likelihood(world, h, post.path, post.still, params) for h in hyps]
    best: dict[str, tuple[float, int]] = {}  # cause -> (its likeliest hypothesis' score, index)
    within: dict[str, float] = {}  # cause -> the sum of its hypotheses' likelihoods (relative to its likeliest)
    for i, (h, sc) in enumerate(zip(hyps, scores, strict=True)):
        k = h.cause.kind
        if k not in best or sc > best[k][0]:
            best[k] = (sc, i)
    for h, sc in zip(hyps, scores, strict=True):
        within[h.cause.kind] = within.get(h.cause.kind, 0.0) + math.exp(sc - best[h.cause.kind][0])
    top = max(sc for sc, _ in best.values())
    prior = params.cause_prior
    weight = {k: prior[k] * math.exp(best[k][0] - top) for k in CAUSES if k in best and prior.get(k, 0.0) > 0}
    if not weight:  # only causes the prior rules out would explain it
        inferred = post.best()
        return Cause("order", inferred if inferred in world.tasks.subtasks else None, named=False, claim=False)
    total = sum(weight.values())
    ranked = sorted(weight, key=lambda k: (-weight[k], CAUSES.index(k)))

    def cause(k: CauseKind) -> Cause:
        h = hyps[best[k][1]]
        # a hypothesis is contradicted outright by standing still well past the time it allows (a fluent
        # believer looks params.look s, then knows): a human simply waiting fits no cause
        p, p_self = weight[k] / total, 1.0 / within[k]
        return replace(h.cause, p=p, p_self=p_self, fits=post.still <= h.stands + 1.0, named=p >= params.cause_name,
                       claim=min(p, p_self) >= params.fluent_claim)

    rivals = tuple(cause(k) for k in ranked[1:] if weight[k] >= 0.5 * weight[ranked[0]])
    return replace(cause(ranked[0]), rivals=rivals)


def content(world: World, robot: str, robot_sub: str | None, robot_tid: str | None, human: str,
            human_sub: str | None, human_tid: str | None, cause: Cause | None = None,
            owner: dict[str, str | None] | None = None) -> Content:
    """What the robot says to the human: its real current goal and next action (or what it waits for),
    the human's expected ready sub-task and action (or what it should wait for), the fluent change,
    the diagnosed cause; ``owner``: sub-task -> the agent pg^r gives it."""
    tasks, aog = world.tasks, world.aog
    owner = owner or {}
    say = Speech(aog, speaker=robot, listener=human)
    robot_running = robot_tid is not None and robot_tid in world.running
    robot_wait = "" if robot_running else waiting_for(world, say, robot_sub, robot_tid, robot, owner)
    if robot_wait and (robot_sub is None or blocking_subtask(world, robot_sub) is not None):
        robot_sub = None  # its sub-task is not ready: it is not its current goal
    robot_act = robot_tid if robot_running or not robot_wait else None
    human_wait = waiting_for(world, say, human_sub, human_tid, human, owner)
    blocker = blocking_subtask(world, human_sub) if human_sub in tasks.subtasks else None
    human_first = ""
    if blocker is not None and owner.get(blocker) == human:  # its own sub-task must come first: not a wait
        human_first, human_wait = say.subtask(aog, blocker, human, "base"), ""
    human_ready = human_sub is not None and blocker is None
    if not human_ready:
        human_sub = human_tid = None
    elif human_wait:
        human_tid = None  # ready, but its next action waits for a fluent
    before: list[str] = []
    add: list[str] = []
    delete: list[str] = []
    shown = human_tid if human_tid is not None else (
        tasks.next_terminal(human_sub, world.done) if human_sub is not None else None)
    if shown is not None:
        term = tasks.terminal(shown)
        before = sorted(ir.bind_agent(a, human) for a in term.pre)
        add = sorted(ir.bind_agent(a, human) for a in term.add)
        delete = sorted(ir.bind_agent(a, human) for a in term.delete)
    robot_goal = say.subtask(aog, robot_sub, robot) if robot_sub else ""
    human_goal = say.subtask(aog, human_sub, human) if human_sub else ""
    causes = [] if cause is None else [cause, *cause.rivals]
    named = {x for c in causes for x in (c.inferred, c.waits_for) if x is not None and x in tasks.subtasks}
    goals = {sid: say.subtask(aog, sid, human) for sid in sorted(named)}
    owners = {sid: say.agent(who, "possessive") for sid in sorted(named)
              if (who := owner.get(sid)) is not None and who != human}
    pending = sorted(world.pending_effects(human_sub, human)) if human_sub is not None else []
    instead = _instead(world, cause.fluent) if cause is not None and cause.fluent and not cause.truth else []
    wrong = [c.fluent for c in causes if c.fluent]
    atoms = {*before, *add, *delete, *pending, *instead, *wrong}
    words = {a: say.fluent(a) for a in sorted(atoms)}
    words.update({f"not {a}": say.fluent(a, False) for a in sorted(atoms)})
    robots = [a.name for a in aog.agents if a.kind == "robot"]
    return Content(
        robot_subtask=robot_sub, human_subtask=human_sub,
        robot_goal=robot_goal, human_goal=human_goal,
        robot_action=robot_act, human_action=human_tid if human_sub is not None else None,
        robot_action_text=say.action(tasks.terminal(robot_act), robot) if robot_act else "",
        human_action_text=say.action(tasks.terminal(human_tid), human, "base") if human_tid else "",
        robot_waiting="" if robot_act else robot_wait, human_waiting=human_wait,
        before=before, after_add=add, after_delete=delete, cause=cause,
        goals=goals, owners=owners, pending=pending, instead=instead,
        speaker=robot, introduce=len(robots) > 1, words=words, human_first=human_first,
    )


def _instead(world: World, atom: str) -> list[str]:
    """The fluents that hold of the same predicate and object as a false atom: where the lettuce
    is, when the human believes it at the board (none for an object nobody has placed yet)."""
    pred, *args = ir.atom_parts(atom)
    if not args:
        return []
    return sorted(f for f in world.fluents if f != atom and ir.atom_parts(f)[:2] == [pred, args[0]])


def human_parse_graph(tasks: TaskModel, pg_robot: set[str], expected: str | None, inferred: str | None) -> set[str]:
    """pg^h as the robot infers it: pg^r with the sub-task it expects of the human replaced by the
    inferred one (switching the Or alternative when the inferred sub-task lies in another one)."""
    pg = set(pg_robot)
    if expected is not None and expected in tasks.subtasks and expected != inferred:
        pg -= _subtree(tasks.aog, expected)
    if inferred is not None and inferred in tasks.subtasks:
        for or_id, child in tasks.subtasks[inferred].choices:
            node = tasks.aog.node(or_id)
            assert isinstance(node, ir.OrNode)
            for other in node.children:
                if other != child:
                    pg -= _subtree(tasks.aog, other)
        pg |= _subtree(tasks.aog, inferred) | set(tasks.ancestors(inferred))
    return pg


def _subtree(aog: ir.AoG, node_id: str) -> set[str]:
    out = {node_id}
    node = aog.node(node_id)
    if isinstance(node, ir.AndNode | ir.OrNode):
        for c in node.children:
            out |= _subtree(aog, c)
    return out
