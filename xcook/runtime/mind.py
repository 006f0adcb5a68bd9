"""The robot mind: Algorithm 1 of the paper.

Every tick: if replanning is needed, call the planner from the current state with the running and
inferred sub-tasks as commitments (the planner drops finished nodes, re-orders the rest and fixes
the Or choices already made: the AoG re-organised); then find the robot's next atomic action from
its first unfinished sub-task in pg^r, walk to its station and execute it when its pre-conditions
hold, otherwise wait. The caller predicts the human's intention (:mod:`xcook.runtime.inference`)
and decides on explanations (:mod:`xcook.runtime.explain`) with :meth:`RobotMind.p_match`.

Replanning is needed when

* ``world`` - the world no longer matches the plan: the human started an action of a sub-task the
  plan does not expect of it now (the robot's, or a later one of its own), or the robot's next
  sub-task was taken or became impossible;
* ``intent`` - the human is inferred (posterior >= ``replan_confidence``) to pursue another sub-task
  than planned for ``replan_patience`` seconds (an idle human, or one pursuing none of the
  possible sub-tasks, is not replanned around: it is explained to).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

from xcook.compiler import ir
from xcook.runtime.inference import IDLE, OTHER, Posterior
from xcook.runtime.params import Params
from xcook.runtime.world import Event, World
from xcook.solvers.schedule import Schedule, Slot
from xcook.solvers.state import Commitment, WorldState

Planner = Callable[[ir.AoG, WorldState | None, Sequence[Commitment]], Schedule]


def default_planner(solver: str = "dp", time_limit: float = 5.0, seed: int = 0) -> Planner:
    """The project's planner (:func:`xcook.solvers.plan`) with these options."""
    from xcook.solvers import SOLVERS, plan

    if solver not in SOLVERS:
        raise KeyError(solver)

    def call(aog: ir.AoG, state: WorldState | None, commitments: Sequence[Commitment]) -> Schedule:
        return plan(aog, solver=solver, state=state, commitments=commitments, time_limit=time_limit, seed=seed)

    return call


@dataclass(frozen=True)
class Replan:
    t: float
    reason: str
    commitments: tuple[tuple[str, str], ...]  # (agent, sub-task)
    ok: bool
    makespan: float | None


class RobotMind:
    def __init__(self, world: World, planner: Planner, params: Params, *, robot: str = "robot",
                 human: str = "human", choices: dict[str, str] | None = None) -> None:
        self.world = world
        self.planner = planner
        self.params = params
        self.robot = robot
        self.human = human
        self.choices = dict(choices or {})
        state = WorldState(choices=self.choices) if self.choices else None
        self.schedule = planner(world.aog, state, [])
        self.history: list[Schedule] = [self.schedule]
        self.replans: list[Replan] = []
        self._diverge: tuple[str, float] | None = None  # (candidate, since)
        self._walking_to: str | None = None

    # -- the plan as the robot reads it -------------------------------------------------------

    def remaining(self, agent: str) -> list[Slot]:
        w = self.world
        out = []
        for slot in self.schedule.agents.get(agent, []):
            sid = slot.subtask
            if sid not in w.tasks.subtasks or w.tasks.finished(sid, w.done) or w.tasks.dead(sid, w.begun):
                continue
            out.append(slot)
        return out

    def expected_human(self) -> set[str]:
        """pg^r's sub-task for the human now, with its equivalents (same method and target);
        ``idle`` when the plan has nothing for the human yet."""
        w = self.world
        slots = self.remaining(self.human)
        if not slots:
            return {IDLE}
        sid = slots[0].subtask
        out = {sid, *self.equivalents(sid)}
        if not w.tasks.ready(sid, w.done):
            out.add(IDLE)
        return out

    def equivalents(self, sid: str) -> set[str]:
        w = self.world
        node = w.aog.node(sid)
        method = node.method if isinstance(node, ir.AndNode) else None
        station = w.tasks.target_station(sid, w.done)
        out = set()
        for other in w.tasks.available(self.human, w.done, None, w.begun):
            o = w.aog.node(other)
            if (isinstance(o, ir.AndNode) and o.method == method and method is not None
                    and w.tasks.target_station(other, w.done) == station
                    and w.subtask_owner(other) in (None, self.human)):
                out.add(other)
        return out

    def p_match(self, post: Posterior) -> float:
        """P(pg^h_hat = pg^r): the posterior mass of what the plan expects of the human."""
        return post.prob(self.expected_human())

    def robot_goal(self) -> tuple[str | None, str | None]:
        """The robot's current sub-task and its next action."""
        w = self.world
        running = w.running_action(self.robot)
        if running is not None:
            return w.tasks.subtask_of.get(running), running
        slots = self.remaining(self.robot)
        if not slots:
            return None, None
        sid = slots[0].subtask
        return sid, w.tasks.next_terminal(sid, w.done)

    def human_goal(self) -> tuple[str | None, str | None]:
        slots = self.remaining(self.human)
        if not slots:
            return None, None
        sid = slots[0].subtask
        return sid, self.world.tasks.next_terminal(sid, self.world.done)

    # -- Algorithm 1 -------------------------------------------------------------------------

    def step(self, post: Posterior | None, events: Sequence[Event]) -> None:
        reason, inferred = self._replan_needed(post, events)
        if reason is not None:
            self.replan(reason, inferred)
        self._act()

    def _replan_needed(self, post: Posterior | None, events: Sequence[Event]) -> tuple[str | None, str | None]:
        w = self.world
        expected = self.expected_human()
        for ev in events:
            if ev.kind == "start" and ev.agent == self.human:
                sid = w.tasks.subtask_of.get(ev.terminal)
                if sid is not None and sid not in expected:
                    return f"world: the human started {w.tasks.subtasks[sid].label}", sid
        for slot in self.remaining(self.robot)[:1]:
            owner = w.subtask_owner(slot.subtask)
            if owner is not None and owner != self.robot:
                return f"world: {owner} took {slot.label}", None
        if post is None:
            return None, None
        best = post.best()
        if best in (IDLE, OTHER) or best in expected or post.probs[best] < self.params.replan_confidence:
            self._diverge = None
            return None, None
        if self._diverge is None or self._diverge[0] != best:
            self._diverge = (best, w.t)
        if w.t - self._diverge[1] >= self.params.replan_patience - 1e-9:
            self._diverge = None
            return f"intent: the human pursues {post.labels.get(best, best)}", best
        return None, None

    def replan(self, reason: str, inferred: str | None) -> bool:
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
        if inferred is not None and self.human not in committed and inferred not in done:
            commitments.append(Commitment(agent=self.human, subtask=inferred, start=w.t))
        # the first plan's forced choices are not kept: the planner may switch an Or alternative
        # that nothing has started yet (it keeps the ones started sub-tasks decided)
        state = WorldState(
            time=w.t, done=done,
            positions={a: w.cell(a) for a in w.bodies},
            holding={a: w.held(a) for a in w.bodies},
        )
        pairs = tuple((c.agent, c.subtask) for c in commitments)
        try:
            schedule = self.planner(w.aog, state, commitments)
        except Exception as err:  # noqa: BLE001 - keep the old plan; the log says why
            self.replans.append(Replan(w.t, f"{reason} (planner failed: {err})", pairs, False, None))
            return False
        self.schedule = schedule
        self.history.append(schedule)
        self.replans.append(Replan(w.t, reason, pairs, True, schedule.makespan))
        self._walking_to = None
        return True

    def _act(self) -> None:
        w = self.world
        body = w.bodies[self.robot]
        if body.busy:
            return
        sid, tid = self.robot_goal()
        if sid is None or tid is None:
            return
        station = w.tasks.terminal(tid).station
        if station is not None and not w.at_station(self.robot, station):
            if self._walking_to != station or not body.moving:
                w.command_go(self.robot, station)
                self._walking_to = station
            return
        self._walking_to = None
        if w.can_start(self.robot, tid):
            w.start(self.robot, tid)
