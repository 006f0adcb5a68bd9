"""The robot mind: Algorithm 1 of the paper, for one or more robots and one or more humans.

The robots share one joint plan pg^r (every robot runs this mind on the same plan: they plan
together, each acts on its own row). Every tick, per human, the caller gives the posterior of the
human's sub-task (:mod:`xcook.runtime.inference`); the mind then

1. tracks the *disparity* of each human: ``P(pg^h = pg^r) < tau`` and the evidence against the
   plan's expectation is at least the Bayes factor ``disparity_factor`` (the prior odds the
   uninformed prior gives the expectation over its posterior odds: so a uniform prior over many
   candidates is not a disparity before any evidence, nor is a walk that cannot tell the
   expectation from the other sub-tasks at its station); once begun it lasts while
   ``P(pg^h = pg^r) < tau``. The robot acts on a disparity (explains, or replans around a human it
   has not explained to) only once it has been *evident* - the Bayes factor holding on every tick
   (:meth:`RobotMind.evident`) - for its patience ``mind_patience``: a P(match) that has come back
   to about the prior's share says the robot no longer knows better than its prior, and one or two
   improbable steps of a noisy walk (through another station's access cell) are evidence for a
   moment only;
2. replans when needed: at once when the plan became impossible (a robot's next sub-task was
   taken by someone else); on a disparity only when the human *persists after the explanation*:
   the disparity still holds ``replan_patience`` seconds after a slow reader could have read the
   explanation given during it and reacted (``read_wpm``, ``react_time``; not for a human already in
   the middle of a sub-task against the plan: the world has no "put it down", it cannot turn round) (or,
   when none was given - the condition does not explain on disparity, or the cool-down held it
   back - once it has been evident ``mind_patience + replan_patience`` seconds), and the human pursues a
   sub-task (inferred with posterior >= ``replan_confidence``, or started). An idle human, or one
   pursuing none of the possible sub-tasks, is not replanned around: it is explained to; only
   when it stays idle ``takeover_patience`` seconds into the disparity does a robot that may do
   the human's next planned sub-task take it over (so that no one waits for ever in a condition
   that does not explain).
   The planner is called from the current state with the running sub-tasks and the persisting
   human's sub-task as commitments (finished nodes dropped, the rest re-ordered, the Or choices
   already made fixed: the AoG re-organised), keeping the Or choices forced on the first plan
   when it still can (in a game, a planner with a budget answers at once and may hand over a better
   plan later, adopted while it fits what the agents did: :mod:`xcook.runtime.replanning`);
3. acts for every robot: the next atomic action of its first unfinished sub-task in pg^r, walking
   to its station and executing it when its pre-conditions hold, otherwise waiting.

Per tick the caller (:mod:`xcook.runtime.episode`) calls :meth:`RobotMind.step` (replan, act),
then per human :meth:`RobotMind.disparity` for the timing policy (:mod:`xcook.runtime.explain`)
and, when it explains, :meth:`RobotMind.explained`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from xcook.compiler import ir
from xcook.runtime.explain import Content, content, diagnose
from xcook.runtime.inference import IDLE, OTHER, Posterior
from xcook.runtime.params import Params
from xcook.runtime.replanning import IMPROVED, Anytime, solver_call
from xcook.runtime.world import World
from xcook.solvers.schedule import Schedule, Slot
from xcook.solvers.state import Commitment, WorldState

Planner = Callable[[ir.AoG, WorldState | None, Sequence[Commitment]], Schedule]
EXPECTED_MEMO = 256  # RobotMind.expected's answers remembered per plan (forgotten all at once beyond)


def default_planner(solver: str = "dp", time_limit: float = 5.0, seed: int = 0) -> Planner:
    """The project's planner (:func:`xcook.solvers.plan`) with these options."""
    from xcook.solvers import SOLVERS

    if solver not in SOLVERS:
        raise KeyError(solver)
    solve = solver_call(solver, seed)

    def call(aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment]) -> Schedule:
        return solve(aog, state, commitments, time_limit)

    return call


@dataclass(frozen=True)
class Replan:
    t: float
    reason: str
    commitments: tuple[tuple[str, str], ...]  # (agent, sub-task)
    ok: bool
    makespan: float | None


@dataclass
class Disparity:
    """One human's current disparity: since when, and when it was explained (None: not yet)."""

    since: float
    explained: float | None = None
    reading: float = 0.0  # the allowance for reading the explanation and reacting to it (s)
    evident_since: float | None = None  # since when the evidence has been against the expectation by the
    # Bayes factor on every tick (None: not now)


class RobotMind:
    def __init__(self, world: World, planner: Planner, params: Params, *, robots: Sequence[str],
                 humans: Sequence[str], choices: dict[str, str] | None = None) -> None:
        self.world = world
        self.planner = planner
        self.params = params
        self.robots = list(robots)
        self.humans = list(humans)
        self.choices = dict(choices or {})
        state = WorldState(choices=self.choices) if self.choices else None
        self.schedule = planner(world.aog, state, [])
        self.history: list[Schedule] = [self.schedule]
        self.replans: list[Replan] = []
        self.disparities: dict[str, Disparity | None] = dict.fromkeys(self.humans)
        self.read_until: dict[str, float] = {}  # human -> when a slow reader has read its last explanation
        self._walking_to: dict[str, str | None] = dict.fromkeys(self.robots)
        self._expected_plan: Schedule | None = None  # the plan self._expected was computed for
        self._expected: dict[tuple[object, ...], set[str]] = {}

    # -- the plan as the robot reads it -------------------------------------------------------

    def remaining(self, agent: str) -> list[Slot]:
        w = self.world
        out = []
        for slot in self.schedule.agents.get(agent, []):
            sid = slot.subtask
            if sid not in w.tasks.subtasks or w.work_done(sid) or w.tasks.dead(sid, w.begun):
                continue
            out.append(slot)
        return out

    def owner(self, sid: str) -> str | None:
        """The agent pg^r gives the sub-task to."""
        found = self.schedule.slot(sid)
        return None if found is None else found[0]

    def expected(self, human: str) -> set[str]:
        """pg^r's sub-task for the human now, with its equivalents (same method and target) when it
        is ready, ``idle`` when it must wait; ``idle`` when the plan has nothing for the human.
        Asked several times a tick: remembered for this plan by what it reads of the world."""
        w = self.world
        if self._expected_plan is not self.schedule or len(self._expected) >= EXPECTED_MEMO:
            self._expected_plan, self._expected = self.schedule, {}
        key = (human, frozenset(w.done), frozenset(w.begun), frozenset(w.processes), frozenset(w.performer.items()))
        hit = self._expected.get(key)
        if hit is None:
            hit = self._expected[key] = self._expect(human)
        return set(hit)

    def _expect(self, human: str) -> set[str]:
        w = self.world
        slots = self.remaining(human)
        if not slots:
            return {IDLE}
        sid = slots[0].subtask
        if not w.tasks.ready(sid, w.done):
            # its sub-task must wait: it is expected to wait, not to do a ready one of the same
            # method now (that one is someone else's, or later: not the human's work now)
            return {sid, IDLE}
        return {sid, *self.equivalents(sid, human)}

    def equivalents(self, sid: str, human: str) -> set[str]:
        """Sub-tasks the human may do instead of ``sid`` without a disparity: of the same method,
        starting at the same station (another lettuce), not another agent's."""
        w = self.world
        node = w.aog.node(sid)
        method = node.method if isinstance(node, ir.AndNode) else None
        if method is None:
            return set()
        station = w.tasks.terminal(w.tasks.subtasks[sid].terminals[0]).station
        out = set()
        for other in w.tasks.available(human, w.done, None, w.begun):
            o = w.aog.node(other)
            if (isinstance(o, ir.AndNode) and o.method == method
                    and w.tasks.terminal(w.tasks.subtasks[other].terminals[0]).station == station
                    and w.subtask_owner(other) in (None, human)):
                out.add(other)
        return out

    def p_match(self, human: str, post: Posterior) -> float:
        """P(pg^h_hat = pg^r): the posterior mass of what the plan expects of the human."""
        return post.prob(self.expected(human))

    def prior_match(self, human: str, post: Posterior) -> float:
        """What the uninformed prior gives the plan's expectation: its candidates' share of the prior
        weights (of the candidates, when the posterior carries no prior)."""
        expected = self.expected(human)
        if post.prior:
            return float(sum(w for c, w in post.prior.items() if c in expected))
        return len(expected & set(post.probs)) / max(1, len(post.probs))

    def goal(self, agent: str) -> tuple[str | None, str | None]:
        """The agent's current sub-task in pg^r (its running one first) and its next action."""
        w = self.world
        running = w.running_action(agent)
        if running is not None:
            return w.tasks.subtask_of.get(running), running
        slots = self.remaining(agent)
        if not slots:
            return None, None
        sid = slots[0].subtask
        return sid, w.tasks.next_terminal(sid, w.done)

    def planned(self, agent: str) -> tuple[str | None, str | None]:
        """pg^r's next sub-task for the agent (its first unfinished slot) and that one's next action."""
        slots = self.remaining(agent)
        if not slots:
            return None, None
        sid = slots[0].subtask
        return sid, self.world.tasks.next_terminal(sid, self.world.done)

    # -- Algorithm 1 -------------------------------------------------------------------------

    def disparity(self, human: str, post: Posterior | None) -> bool:
        """Update and return whether the human's inferred mind disagrees with pg^r now."""
        if post is None:
            self.disparities[human] = None
            return False
        p = self.p_match(human, post)
        share = self.prior_match(human, post)  # 0: what the plan expects is not even possible now
        # a disparity begins when the evidence is against the expectation by the Bayes factor
        # odds(share) / odds(p) and lasts while P(match) stays below tau
        evident = share == 0 or share * (1 - p) >= self.params.disparity_factor * p * (1 - share)
        now = p < self.params.tau and (evident or self.disparities[human] is not None)
        if not now:
            self.disparities[human] = None
            return False
        d = self.disparities[human]
        if d is None:
            d = self.disparities[human] = Disparity(self.world.t)
        if not evident:
            d.evident_since = None
        elif d.evident_since is None:
            d.evident_since = self.world.t
        return True

    def evident(self, human: str) -> bool:
        """Whether the human's disparity is on evidence now (the Bayes factor against the plan's
        expectation, as when it began), not only held by P(match) < tau: acting on it needs that."""
        d = self.disparities.get(human)
        return d is not None and d.evident_since is not None

    def explained(self, human: str, words: int = 0) -> None:
        """An explanation of ``words`` words was just given to the human: the robot takes it to persist
        only ``replan_patience`` after a slow reader could have read it and reacted (``read_wpm``,
        ``react_time``)."""
        reading = 60.0 * words / self.params.read_wpm + self.params.react_time if words else 0.0
        self.read_until[human] = self.world.t + reading
        d = self.disparities.get(human)
        if d is not None:
            d.explained, d.reading = self.world.t, reading

    def reading(self, human: str) -> bool:
        """Whether the human may still be reading the last explanation (a slow reader, and its reaction):
        no new one until it could have read that one - it would repeat or contradict what the human is
        taking in - also when a replan since has opened a new disparity (a reader stands still: not idle)."""
        return self.world.t < self.read_until.get(human, -math.inf) - 1e-9

    def speaker(self, post: Posterior) -> str:
        """The robot that explains: the one pg^r gives the sub-task the human is inferred to pursue
        (with several robots, the disparity is about its plan), else the first robot."""
        inferred = post.best()
        owner = self.owner(inferred) if inferred in self.world.tasks.subtasks else None
        return owner if owner in self.robots else self.robots[0]

    def explanation(self, human: str, post: Posterior, disparity: bool) -> Content:
        """What the speaking robot says to the human now: both agents' goals in pg^r and, on a
        disparity with the plan's expectation, the inferred cause (the run and replay both use it)."""
        w = self.world
        speaker = self.speaker(post)
        rsub, rtid = self.goal(speaker)
        hsub, htid = self.planned(human)
        owner = {sid: self.owner(sid) for sid in w.tasks.subtasks}
        evident = disparity and self.evident(human)  # a cause only on evidence against pg^r's expectation
        then = next((slot.subtask for slot in self.remaining(human)[1:2]), None)
        cause = diagnose(w, human, post, self.expected(human), hsub, owner, then, self.params) if evident else None
        return content(w, speaker, rsub, rtid, human, hsub, htid, cause, owner)

    def step(self, posts: dict[str, Posterior | None]) -> None:
        """Algorithm 1's planning half for this tick: adopt a better plan that an anytime planner
        found in the background (:mod:`xcook.runtime.replanning`), else replan if needed; then every
        robot acts."""
        if not self._improve():
            reason, commit = self._replan_needed(posts)
            if reason is not None:
                self.replan(reason, commit)
        for robot in self.robots:
            self._act(robot)

    def _replan_needed(self, posts: dict[str, Posterior | None]) -> tuple[str | None, dict[str, str]]:
        w, p = self.world, self.params
        for robot in self.robots:
            for slot in self.remaining(robot)[:1]:
                owner = w.subtask_owner(slot.subtask)
                if owner is not None and owner != robot:
                    return f"world: {owner} took {slot.label}", {}
        for human in self.humans:
            d, post = self.disparities.get(human), posts.get(human)
            if d is None or post is None:
                continue
            if d.explained is None:
                waited = w.t - d.since - p.mind_patience
            else:  # a human in the middle of a sub-task against the plan cannot turn round: no time to read
                started = self._started(human)
                against = started is not None and started not in self.expected(human)
                waited = w.t - d.explained - (0.0 if against else d.reading)
            if waited < p.replan_patience - 1e-9:
                continue
            pursued = self._pursued(human, post)
            if pursued is None:
                takeover = self._takeover(human, post, w.t - d.since)
                if takeover is not None:
                    robot, sid = takeover
                    return (f"idle: {human} has not begun {w.tasks.subtasks[sid].label} for "
                            f"{w.t - d.since:.1f} s; {robot} takes it over", {robot: sid})
                continue
            if d.explained is None and (d.evident_since is None or  # unexplained: on evidence held as long
                                        w.t - d.evident_since < p.mind_patience + p.replan_patience - 1e-9):
                continue
            said = "after the explanation" if d.explained is not None else "unexplained"
            return (f"intent: {human} persists in {w.tasks.subtasks[pursued].label} ({said})",
                    {human: pursued})
        return None, {}

    def _takeover(self, human: str, post: Posterior, waited: float) -> tuple[str, str] | None:
        """A robot that may do the human's next planned sub-task, when the human has stood idle in a
        disparity for ``takeover_patience`` seconds (e.g. believing it is the robot's, with nobody
        explaining otherwise): without it, both would wait for each other for ever."""
        if waited < self.params.takeover_patience - 1e-9 or post.best() != IDLE:
            return None
        w = self.world
        for slot in self.remaining(human)[:1]:
            if w.subtask_start(slot.subtask) is not None:
                return None
            agents = w.tasks.subtasks[slot.subtask].agents
            robot = next((r for r in self.robots if r in agents), None)
            return (robot, slot.subtask) if robot is not None else None
        return None

    def _started(self, human: str) -> str | None:
        """The sub-task the human is in the middle of (its running action's, or one it began), if any."""
        w = self.world
        running = w.running_action(human)
        started = [s for s in w.tasks.subtasks if w.subtask_owner(s) == human and not w.work_done(s)]
        if running is not None:
            started.insert(0, w.tasks.subtask_of.get(running, ""))
        return started[0] if started and started[0] in w.tasks.subtasks else None

    def _pursued(self, human: str, post: Posterior) -> str | None:
        """The sub-task the human pursues against the plan: started, or inferred with confidence."""
        w = self.world
        started = self._started(human)
        if started is not None:
            return started if started not in self.expected(human) else None
        best = post.best()
        if best in (IDLE, OTHER) or best in self.expected(human) or post.probs[best] < self.params.replan_confidence:
            return None
        if not w.tasks.ready(best, w.done):
            return None  # a sub-task that must wait cannot be committed to: it is explained, not planned around
        return best

    def replan(self, reason: str, inferred: dict[str, str]) -> bool:
        w = self.world
        done = w.finished_subtasks()
        commitments: list[Commitment] = []
        committed: set[str] = set()
        for sid in w.tasks.subtasks:
            if sid in done or w.tasks.dead(sid, w.begun):
                continue
            start = w.subtask_start(sid)
            owner = w.subtask_owner(sid)
            if start is not None and owner is not None:
                commitments.append(Commitment(agent=owner, subtask=sid, start=start))
                committed.add(owner)
        for human, sid in inferred.items():
            if human not in committed and sid not in done:
                commitments.append(Commitment(agent=human, subtask=sid, start=w.t))
        pairs = tuple((c.agent, c.subtask) for c in commitments)
        base = WorldState(time=w.t, done=done, positions={a: w.cell(a) for a in w.bodies},
                          holding={a: w.held(a) for a in w.bodies})
        # the first plan's forced Or choices are kept while the planner can keep them
        states = [base.model_copy(update={"choices": self.choices}), base] if self.choices else [base]
        error: Exception | None = None
        for state in states:
            try:
                schedule = self.planner(w.aog, state, commitments)
            except Exception as err:  # noqa: BLE001 - keep the old plan; the log says why
                error = err
                continue
            self._adopt(schedule, reason, pairs)
            return True
        self.replans.append(Replan(w.t, f"{reason} (planner failed: {error})", pairs, False, None))
        self.disparities = dict.fromkeys(self.humans)
        return False

    def _adopt(self, schedule: Schedule, reason: str, pairs: tuple[tuple[str, str], ...]) -> None:
        self.schedule = schedule
        self.history.append(schedule)
        self.replans.append(Replan(self.world.t, reason, pairs, True, schedule.makespan))
        self._walking_to = dict.fromkeys(self.robots)
        self.disparities = dict.fromkeys(self.humans)

    def _improve(self) -> bool:
        """Adopt the anytime planner's better plan for the last replan's problem, if it has one and
        it still fits the world: every sub-task begun is in it (but those finished before the replan,
        which neither plan has), with the agent that began it."""
        if not isinstance(self.planner, Anytime) or not self.replans:
            return False
        better = self.planner.improved()
        if better is None:
            return False
        w, last = self.world, self.replans[-1]
        for sid in w.tasks.subtasks:
            owner = w.subtask_owner(sid) if w.subtask_start(sid) is not None else None
            if owner is not None and not w.tasks.dead(sid, w.begun):
                found = better.slot(sid)
                if (found[0] if found is not None else None) != (owner if self.schedule.slot(sid) else None):
                    return False
        self._adopt(better, f"{IMPROVED}: makespan {better.makespan:g} s instead of {self.schedule.makespan:g} s, "
                            f"found in the background after the replan at {last.t:g} s", last.commitments)
        return True

    def _act(self, robot: str) -> None:
        w = self.world
        body = w.bodies[robot]
        if body.busy:
            return
        sid, tid = self.goal(robot)
        if sid is None or tid is None:
            return
        station = w.tasks.terminal(tid).station
        if station is not None and not w.at_station(robot, station):
            if self._walking_to[robot] != station or not body.moving:
                w.command_work(robot, station)
                self._walking_to[robot] = station
            return
        self._walking_to[robot] = None
        if w.can_start(robot, tid):
            w.start(robot, tid)
