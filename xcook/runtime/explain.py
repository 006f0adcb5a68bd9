"""Explanations (Sec. V): when to explain (timing policies) and what to say (three content levels).

Timing, the paper's three conditions (all respect a cool-down after the previous explanation):

* ``control`` - never;
* ``heuristic`` - after ``heuristic_idle`` (9.3) seconds without a human action, counted from the
  human's last action (start or end of an atomic action) or the last explanation, whichever is
  later; never while the human is performing an action;
* ``mind`` - when ``P(pg^h = pg^r) < tau`` has held for ``mind_patience`` seconds.

Content, as data (:class:`Content`) and text:

1. both agents' expected sub-goals ("My current goal is preparing the lettuce. Meanwhile, your
   expected goal is fetching the plate.");
2. both agents' expected atomic actions;
3. the fluent change of the human's expected action: the state before (its pre-conditions) and
   after (its effects), also drawn as pictures by :mod:`xcook.render.diff`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol

from xcook.compiler import ir
from xcook.runtime.params import Params
from xcook.runtime.tasks import TaskModel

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
        if s.p_match >= self.tau:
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


@dataclass(frozen=True)
class Content:
    """What an explanation says, at all three levels."""

    robot_subtask: str | None
    human_subtask: str | None
    robot_goal: str  # phrase, e.g. "preparing the lettuce"
    human_goal: str
    robot_action: str | None = None  # terminal id
    human_action: str | None = None
    robot_action_text: str = ""
    human_action_text: str = ""
    before: list[str] = field(default_factory=list)  # fluents the human's action needs
    after_add: list[str] = field(default_factory=list)
    after_delete: list[str] = field(default_factory=list)

    def text(self, level: int) -> str:
        if level == 1:
            mine = f"My current goal is {self.robot_goal}." if self.robot_subtask else "I am waiting."
            yours = (f"your expected goal is {self.human_goal}." if self.human_subtask
                     else "you are expected to wait.")
            return f"{mine} Meanwhile, {yours}"
        if level == 2:
            mine = self.robot_action_text or "waiting"
            yours = self.human_action_text or "waiting"
            return f"I am {mine}. Next, you are expected to be {yours}."
        if not self.human_action:
            return f"Your expected goal is {self.human_goal}."
        changes = [f"{fluent_phrase(a)}" for a in self.after_add] + [
            f"no longer {fluent_phrase(a)}" for a in self.after_delete
        ]
        need = ", ".join(fluent_phrase(a) for a in self.before) or "nothing"
        return (f"{self.human_action_text.capitalize()} needs {need}; "
                f"afterwards {', '.join(changes) or 'nothing changes'}.")

    def data(self) -> dict[str, object]:
        return {
            "robot_subtask": self.robot_subtask, "human_subtask": self.human_subtask,
            "robot_goal": self.robot_goal, "human_goal": self.human_goal,
            "robot_action": self.robot_action, "human_action": self.human_action,
            "before": self.before, "after_add": self.after_add, "after_delete": self.after_delete,
        }


def gerund(verb: str) -> str:
    irregular = {"get": "getting", "put": "putting", "cut": "cutting", "run": "running", "pick": "picking up"}
    if verb in irregular:
        return irregular[verb]
    if verb.endswith("ie"):
        return verb[:-2] + "ying"
    if verb.endswith("e") and not verb.endswith("ee"):
        return verb[:-1] + "ing"
    return verb + "ing"


def _object_phrase(aog: ir.AoG, name: str) -> str:
    kind = aog.objects.get(name)
    if kind == "station":
        return f"the {name.replace('-', ' ')}"
    if kind is None or kind == "agent":
        return name
    return f"the {kind}"


def subtask_phrase(tasks: TaskModel, sid: str | None) -> str:
    """"preparing the lettuce", "fetching the plate"; "waiting" for none."""
    if sid is None or sid not in tasks.subtasks:
        return "waiting"
    aog = tasks.aog
    node = aog.node(sid)
    task = node.task if isinstance(node, ir.AndNode) else None
    for anc in tasks.ancestors(sid):
        if task:
            break
        anc_node = aog.node(anc)
        task = anc_node.task if isinstance(anc_node, ir.OrNode) else None
    words = (task or (node.label.split()[0] if node.label else sid)).split("-")
    phrase = [gerund(words[0]), *words[1:]]
    objects = [a for a in node.label.split()[1:] if a in aog.objects]
    named = set(words[1:])
    extra = [_object_phrase(aog, o) for o in objects if aog.objects.get(o) not in named]
    if extra:
        head = " ".join(phrase[:1] + ["the"] + phrase[1:]) if len(phrase) > 1 else phrase[0]
        if len(phrase) > 1:
            return f"{head} with {extra[0]}" if len(extra) == 1 else f"{head}"
        return f"{head} {extra[0]}"
    return " ".join(phrase[:1] + (["the"] if len(phrase) > 1 else []) + phrase[1:])


def action_phrase(tasks: TaskModel, tid: str | None) -> str:
    """"picking up the lettuce at the basket"."""
    if tid is None:
        return ""
    term = tasks.terminal(tid)
    aog = tasks.aog
    words = [gerund(term.action.split("-")[0]), *term.action.split("-")[1:]]
    objects = [a for a in term.label.split()[1:] if a in aog.objects and aog.objects[a] not in ("agent",)]
    things = [_object_phrase(aog, o) for o in objects if aog.objects.get(o) != "station"]
    places = [_object_phrase(aog, o) for o in objects if aog.objects.get(o) == "station"]
    text = " ".join(words)
    if things:
        text += " " + " and ".join(things[:2])
    if places or term.station:
        text += " at " + (places[-1] if places else f"the {term.station}")
    return text


def fluent_phrase(atom: str) -> str:
    pred, *args = ir.atom_parts(atom)
    pred = pred.replace("-", " ")
    if len(args) == 1:
        return f"{args[0]} {pred}"
    if len(args) == 2:
        return f"{args[0]} {pred} {args[1]}"
    return f"{pred}({', '.join(args)})"


def content(tasks: TaskModel, robot_sub: str | None, robot_tid: str | None, human_sub: str | None,
            human_tid: str | None, human: str = "human") -> Content:
    before: list[str] = []
    add: list[str] = []
    delete: list[str] = []
    if human_tid is not None:
        term = tasks.terminal(human_tid)
        before = sorted(ir.bind_agent(a, human) for a in term.pre)
        add = sorted(ir.bind_agent(a, human) for a in term.add)
        delete = sorted(ir.bind_agent(a, human) for a in term.delete)
    robot_goal, human_goal = subtask_phrase(tasks, robot_sub), subtask_phrase(tasks, human_sub)
    if robot_goal == human_goal and robot_sub != human_sub:  # "the lettuce" twice: say which one
        robot_goal, human_goal = _qualified(tasks, robot_sub, robot_goal), _qualified(tasks, human_sub, human_goal)
    return Content(
        robot_subtask=robot_sub, human_subtask=human_sub,
        robot_goal=robot_goal, human_goal=human_goal,
        robot_action=robot_tid, human_action=human_tid,
        robot_action_text=action_phrase(tasks, robot_tid), human_action_text=action_phrase(tasks, human_tid),
        before=before, after_add=add, after_delete=delete,
    )


def _qualified(tasks: TaskModel, sid: str | None, phrase: str) -> str:
    """``preparing the lettuce (lettuce2)``: the sub-task's own objects, to tell two alike apart."""
    if sid is None or sid not in tasks.subtasks:
        return phrase
    aog = tasks.aog
    names = [a for a in aog.node(sid).label.split()[1:] if aog.objects.get(a) not in (None, "agent", "station")]
    return f"{phrase} ({', '.join(names)})" if names else phrase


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
