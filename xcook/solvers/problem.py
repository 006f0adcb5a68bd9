"""The scheduling problem both solvers read: sub-tasks, agents, durations, travel, precedences, Or options.

A :class:`Problem` is pure data in integer time (``ticks_per_second`` ticks per second), so that the
DP and CP-SAT optimise exactly the same numbers. It is built from a compiled AoG by
:func:`xcook.solvers.extract.problem_from_aog` or at random by :func:`random_problem`.

Semantics (shared by both solvers and the validator):

- every *present* task is done once, by one agent in ``duration`` (its capable agents), without
  pre-emption, taking ``duration[agent]`` ticks of the agent's time; its effects come ``process``
  ticks later (a passive process: the agent has left); it *ends* then;
- the steps of one sub-task (tasks of one ``group``, by ``step``) are done by one agent, one right
  after the other: between two of them that agent does nothing else (it may wait);
- an agent does one task at a time; between two of its tasks, and from ``origin[agent]`` at
  ``release[agent]`` to its first one, it needs ``travel`` from the previous end station to the
  next start station (no travel for a task without a station);
- ``precedences`` ``(a, b)``: b starts after a ends, when both are present;
- ``requires`` ``(c, producers)``: when c is present one of ``producers`` is present;
- ``goals``: each goal literal holds at the end: one of its ``makers`` is present, or it holds now
  and none of its ``breakers`` is present; every present breaker ends before every present maker
  starts (in ``precedences``);
- ``resources``: two tasks sharing a resource never overlap (from start to end);
- ``capacity``: at most ``capacity[s]`` tasks with ``station_use`` s run at once (start to end);
- ``options``: at every Or node whose parent option is chosen (or that has none) exactly one option
  is chosen; a task is present iff its ``option`` is chosen (or it has none); ``forced`` options are
  chosen;
- ``fixed`` tasks (commitments) keep their agent and start; every other task starts at or after ``t0``;
  a fixed task's part ends at ``start + duration`` unless it ``waits``: then it ends at
  ``max(start + duration, end(p) + lag)`` over the present producers p of each of its waits (``end(p)``:
  when p's effects hold, its process included; a wait is a need that did not hold when the task was
  committed; ``lag`` = the part of the task from the first action needing the fluent to its end), and
  its agent and its resources are busy until that end;
- the makespan is the latest end (at least ``t0``), minimised.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field, replace

TICKS_PER_SECOND = 100
NO_STATION = None


def ticks(seconds: float, scale: int = TICKS_PER_SECOND) -> int:
    """Seconds to integer ticks, rounding half up (the rounding rule of the planner's durations)."""
    return int(seconds * scale + 0.5)


def walk_ticks(cells: float, speed: float, scale: int = TICKS_PER_SECOND) -> int:
    """Ticks to walk ``cells`` at ``speed`` cells per second, rounded up: the world moves an agent
    ``speed / scale`` cells per tick and it arrives on the first tick that covers the distance (1.2
    cells/s walks one cell in 84 ticks of 0.01 s, not 83)."""
    return max(0, math.ceil(cells / speed * scale - 1e-6))


@dataclass(frozen=True)
class Task:
    id: str
    label: str
    duration: dict[str, int]  # capable agent -> ticks
    start_station: str | None = None
    end_station: str | None = None
    resources: frozenset[str] = frozenset()
    option: str | None = None  # the innermost Or option this task lies under
    key: tuple[str, ...] = ()  # signature tokens; renaming objects in it gives the symmetric task
    nodes: tuple[str, ...] = ()  # the AoG nodes this task covers (its And node and terminals)
    group: str = ""  # the sub-task this task is a step of ("" = the task is a whole sub-task)
    step: int = 0  # its index among the group's steps
    process: int = 0  # ticks from the end of the agent's part to its effects (a passive process)
    station_use: str | None = None  # the capacity-limited station its process occupies

    @property
    def agents(self) -> tuple[str, ...]:
        return tuple(self.duration)

    @property
    def sub(self) -> str:
        """The sub-task id (the group, or the task itself)."""
        return self.group or self.id


@dataclass(frozen=True)
class Wait:
    """Committed ``task`` needs ``fluent`` = ``value``, which did not hold when it was committed: it ends
    no earlier than ``lag`` ticks after every present producer ends."""

    task: str
    fluent: str
    value: bool
    producers: tuple[str, ...]
    lag: int

    @property
    def literal(self) -> str:
        return self.fluent if self.value else f"(not {self.fluent})"


@dataclass(frozen=True)
class Goal:
    """A goal literal ``fluent`` = ``value``: ``makers`` set it, ``breakers`` undo it; ``holds`` now."""

    fluent: str
    value: bool
    makers: tuple[str, ...]
    breakers: tuple[str, ...]
    holds: bool

    @property
    def literal(self) -> str:
        return self.fluent if self.value else f"(not {self.fluent})"

    def reached(self, present: set[str] | frozenset[str]) -> bool:
        """Whether this choice of present tasks leaves the literal true at the end."""
        if any(m in present for m in self.makers):
            return True
        return self.holds and not any(b in present for b in self.breakers)


@dataclass(frozen=True)
class Option:
    id: str  # "<or node id>/<child id>"
    or_node: str
    child: str
    parent: str | None  # the option the Or node itself lies under


@dataclass(frozen=True)
class Problem:
    name: str
    agents: tuple[str, ...]
    tasks: tuple[Task, ...]
    travel: dict[str, dict[str, dict[str, int]]]  # agent -> from -> to -> ticks
    origin: dict[str, str]  # agent -> location key in travel ("@start", a station, "@r,c")
    precedences: tuple[tuple[str, str], ...] = ()
    requires: tuple[tuple[str, tuple[str, ...]], ...] = ()
    waits: tuple[Wait, ...] = ()  # committed tasks that must wait for a need (see Wait)
    goals: tuple[Goal, ...] = ()  # the goal literals (see Goal)
    inside: tuple[Wait, ...] = ()  # needs of the later steps of committed sub-tasks (lag 0; for messages)
    options: tuple[Option, ...] = ()
    forced: frozenset[str] = frozenset()  # option ids already decided
    fixed: dict[str, tuple[str, int]] = field(default_factory=dict)  # task -> (agent, start tick)
    release: dict[str, int] = field(default_factory=dict)  # agent -> tick it is free (default t0)
    t0: int = 0
    ticks_per_second: int = TICKS_PER_SECOND
    objects: frozenset[str] = frozenset()  # renamable tokens of Task.key (symmetry detection)
    # the AoG tree, for the parse graph: node -> children; Or nodes; always-present nodes
    tree: dict[str, tuple[str, ...]] = field(default_factory=dict)
    or_nodes: frozenset[str] = frozenset()
    root: str = ""
    fluents: frozenset[str] = frozenset()  # the current fluents (for the validator's simulation)
    done: frozenset[str] = frozenset()  # finished task (step) ids (not in tasks)
    capacity: dict[str, int] = field(default_factory=dict)  # station -> processes it runs at once

    def next_step(self, task_id: str) -> str | None:
        """The step that follows ``task_id`` in its sub-task (same agent, right after it), or None."""
        cached = self.__dict__.get("_next")
        if cached is None:
            cached = self._next_steps()
            object.__setattr__(self, "_next", cached)
        return cached.get(task_id)

    def _next_steps(self) -> dict[str, str]:
        by_group: dict[str, list[Task]] = {}
        for t in self.tasks:
            if t.group:
                by_group.setdefault(t.group, []).append(t)
        out: dict[str, str] = {}
        for steps in by_group.values():
            steps.sort(key=lambda t: t.step)
            out.update({a.id: b.id for a, b in zip(steps, steps[1:], strict=False)})
        return out

    def groups(self) -> dict[str, list[str]]:
        """Sub-task id -> its open steps in order."""
        out: dict[str, list[Task]] = {}
        for t in self.tasks:
            out.setdefault(t.sub, []).append(t)
        return {g: [t.id for t in sorted(ts, key=lambda t: t.step)] for g, ts in out.items()}

    def task(self, task_id: str) -> Task:
        return self.index[task_id]

    @property
    def index(self) -> dict[str, Task]:
        cached = self.__dict__.get("_index")
        if cached is None:
            cached = {t.id: t for t in self.tasks}
            object.__setattr__(self, "_index", cached)
        return cached

    def travel_time(self, agent: str, here: str | None, there: str | None) -> int:
        if here is None or there is None or here == there:
            return 0
        return self.travel[agent][here][there]

    def agent_release(self, agent: str) -> int:
        return self.release.get(agent, self.t0)

    def lags(self) -> dict[tuple[str, str], int]:
        """(producer, committed task) -> the largest lag of the committed task's waits on it."""
        out: dict[tuple[str, str], int] = {}
        for w in self.waits:
            for p in w.producers:
                out[p, w.task] = max(out.get((p, w.task), 0), w.lag)
        return out

    def fixed_ends(self, ready: dict[str, int]) -> dict[str, int]:
        """The end of the agent's part of every fixed task, given when the effects of the other scheduled
        tasks hold (their end plus their process; absent ones left out): ``max(start + duration,
        effects(p) + lag)`` over its present producers p."""
        lags = self.lags()
        out: dict[str, int] = {}

        def end_of(tid: str, seen: frozenset[str]) -> int | None:  # when tid's effects hold
            if tid not in self.fixed:
                return ready.get(tid)
            if tid in out:
                return out[tid] + self.task(tid).process
            agent, at = self.fixed[tid]
            e = at + self.task(tid).duration[agent]
            for (p, c), lag in lags.items():
                if c == tid and p not in seen:
                    pe = end_of(p, seen | {tid})
                    if pe is not None:
                        e = max(e, pe + lag)
            out[tid] = e
            return e + self.task(tid).process

        for tid in self.fixed:
            end_of(tid, frozenset({tid}))
        return out

    def blocked_waits(self) -> str:
        """Why the commitments make the problem infeasible, when they do for a simple reason: in every
        feasible choice of methods, what a committed sub-task waits for can only be made by its own
        agent, who is busy with it until it ends. Empty when there is no such reason."""
        choices = [c for c in self.choice_sets() if self.feasible_choice(c)]
        agent_of = {self.task(f).sub: a for f, (a, _) in self.fixed.items()}
        for w in (*self.waits, *self.inside):
            agent = agent_of[self.task(w.task).sub]
            stuck = []
            for chosen in choices:
                present = {t.id for t in self.present(chosen)}
                makers = [p for p in w.producers if p in present]
                if makers and all(set(self.task(p).duration) == {agent} for p in makers):
                    stuck.append(makers)
            if choices and len(stuck) == len(choices):
                by = ", ".join(sorted({f"'{self.task(p).label}' ({p})" for ms in stuck for p in ms}))
                t = self.task(w.task)
                return (f"committed sub-task '{t.label}' ({t.sub}) of {agent} needs {w.literal}, "
                        f"which only {agent} can make ({by}), but {agent} is busy with it until it ends")
        return ""

    def option(self, option_id: str) -> Option:
        for o in self.options:
            if o.id == option_id:
                return o
        raise KeyError(option_id)

    def or_groups(self) -> dict[str, tuple[str | None, list[str]]]:
        """Or node -> (its parent option, its option ids)."""
        out: dict[str, tuple[str | None, list[str]]] = {}
        for o in self.options:
            out.setdefault(o.or_node, (o.parent, []))[1].append(o.id)
        return out

    def choice_sets(self) -> list[frozenset[str]]:
        """Every consistent set of chosen options (one per active Or node), honouring ``forced``."""
        groups = self.or_groups()
        children: dict[str | None, list[str]] = {}
        for or_node, (parent, _) in groups.items():
            children.setdefault(parent, []).append(or_node)

        def expand(pending: list[str], chosen: frozenset[str]) -> list[frozenset[str]]:
            if not pending:
                return [chosen]
            first, rest = pending[0], pending[1:]
            out: list[frozenset[str]] = []
            opts = groups[first][1]
            forced_here = [o for o in opts if o in self.forced]
            for o in forced_here or opts:
                out.extend(expand(rest + children.get(o, []), chosen | {o}))
            return out

        return expand(list(children.get(None, [])), frozenset())

    def present(self, chosen: frozenset[str]) -> list[Task]:
        return [t for t in self.tasks if t.option is None or t.option in chosen]

    def feasible_choice(self, chosen: frozenset[str]) -> bool:
        """The ``requires``, ``goals`` and ``fixed`` conditions hold for this choice of options."""
        present = {t.id for t in self.present(chosen)}
        if any(f not in present for f in self.fixed):
            return False
        if not all(g.reached(present) for g in self.goals):
            return False
        return all(c not in present or any(p in present for p in ps) for c, ps in self.requires)

    def missed_goals(self, chosen: frozenset[str]) -> list[str]:
        """The goal literals this choice of options leaves false."""
        present = {t.id for t in self.present(chosen)}
        return [g.literal for g in self.goals if not g.reached(present)]

    def infeasible_reason(self) -> str:
        """Why no choice of methods gives a schedule, when the goal or the commitments say so simply."""
        choices = self.choice_sets()
        missed = [self.missed_goals(c) for c in choices]
        if choices and all(missed):
            never = [g.literal for g in self.goals if all(g.literal in m for m in missed)]
            if never:
                return f"no parse graph reaches the goal: no branch makes {', '.join(never)}"
            shown = "; ".join(sorted({", ".join(m) for m in missed}))
            return f"no parse graph reaches the whole goal: each one misses some of it ({shown})"
        return self.blocked_waits()

    def parse_graph(self, chosen: frozenset[str]) -> list[str]:
        """The AoG nodes of the parse graph these choices select (one child at every Or node)."""
        if not self.root:
            return []
        chosen_child = {self.option(o).or_node: self.option(o).child for o in chosen}
        out: list[str] = []
        stack = [self.root]
        while stack:
            node = stack.pop()
            out.append(node)
            kids = self.tree.get(node, ())
            if node in self.or_nodes:
                kids = tuple(k for k in kids if chosen_child.get(node) == k)
            stack.extend(reversed(kids))
        return out


def random_problem(n: int, seed: int, *, agents: int = 2, edge_p: float = 0.15, only_p: float = 0.25,
                   resources: int = 2, resource_p: float = 0.3, stations: int = 4, or_nodes: int = 0,
                   twins: int = 0, max_duration: int = 20, steps: int = 0, processes: int = 0,
                   capacity: int = 1, own_walk: bool = False) -> Problem:
    """A seeded random instance: a precedence DAG, capabilities, resources, durations, travel.

    ``only_p`` is the chance that a task is restricted to a single agent; ``or_nodes`` adds Or nodes
    of two options each over disjoint groups of tasks; ``twins`` duplicates tasks (same signature,
    preds and succs) to exercise symmetry pruning. Agents move on a line of ``stations``. ``steps``
    tasks become sub-tasks of two steps (the first holds the task's resources, the second none);
    ``processes`` tasks become passive processes (the agent starts them in no time, the effects come
    after the duration) at the station "oven" of ``capacity``. With ``own_walk`` each task's duration for
    an agent includes that agent's walk from the task's start station to its end station, as a recipe
    step's does (its actions' walks are part of it); without it a task may "carry" its agent between two
    stations faster than the agent walks, which no spec produces.
    """
    rng = random.Random(seed)
    names = [f"a{i}" for i in range(agents)]
    pos = sorted(rng.sample(range(3 * stations + 1), stations))
    station_names = [f"s{i}" for i in range(stations)]
    speed = {a: rng.choice([1, 2]) for a in names}
    locs = {**{s: p for s, p in zip(station_names, pos, strict=True)}, "@start": 0}
    travel = {a: {x: {y: abs(px - py) * speed[a] for y, py in locs.items()} for x, px in locs.items()}
              for a in names}
    res_names = [f"r{i}" for i in range(resources)]
    base = max(0, n - twins)
    tasks: list[Task] = []
    for i in range(base):
        capable = [rng.choice(names)] if rng.random() < only_p else names
        dur = {a: rng.randint(1, max_duration) for a in capable}
        res = frozenset(r for r in res_names if rng.random() < resource_p)
        here = rng.choice(station_names) if station_names else None
        there = rng.choice(station_names) if station_names else None
        tasks.append(Task(id=f"t{i}", label=f"task {i}", duration=dur, start_station=here, end_station=there,
                          resources=res, key=(f"t{i}",), nodes=(f"t{i}",)))
    edges = [(f"t{i}", f"t{j}") for i in range(base) for j in range(i + 1, base) if rng.random() < edge_p]
    for k in range(min(twins, n)):
        if not tasks:
            break
        src = rng.choice(tasks[:base])
        twin = Task(id=f"t{base + k}", label=f"task {base + k}", duration=dict(src.duration),
                    start_station=src.start_station, end_station=src.end_station, resources=src.resources,
                    key=(f"t{base + k}",), nodes=(f"t{base + k}",))
        tasks.append(twin)
        edges += [(a, twin.id) for a, b in edges if b == src.id] + [(twin.id, b) for a, b in edges if a == src.id]
    options: list[Option] = []
    or_ids: list[str] = []
    free = [t.id for t in tasks]
    rng.shuffle(free)
    for k in range(or_nodes):
        if len(free) < 2:
            break
        group_a, group_b = [free.pop()], [free.pop()]
        if len(free) >= 2 and rng.random() < 0.5:
            group_a.append(free.pop())
        or_id = f"or{k}"
        or_ids.append(or_id)
        for child, group in (("A", group_a), ("B", group_b)):
            opt = Option(id=f"{or_id}/{or_id}{child}", or_node=or_id, child=f"{or_id}{child}", parent=None)
            options.append(opt)
            tasks = [replace(t, option=opt.id) if t.id in group else t for t in tasks]
    picked = rng.sample(range(len(tasks)), min(len(tasks), steps + processes))
    for k in picked[steps:]:
        t = tasks[k]
        tasks[k] = replace(t, duration=dict.fromkeys(t.duration, 0), process=min(t.duration.values()),
                           end_station=t.start_station, station_use="oven")  # a process runs at one place
    for k in sorted(picked[:steps], reverse=True):
        t = tasks[k]
        one = Task(id=f"{t.id}.1", label=t.label, duration={a: max(1, d // 2) for a, d in t.duration.items()},
                   start_station=t.start_station, end_station=t.end_station, resources=t.resources, option=t.option,
                   key=t.key, nodes=t.nodes, group=t.id, step=0)
        two = Task(id=f"{t.id}.2", label=t.label, duration={a: d - d // 2 for a, d in t.duration.items()},
                   start_station=t.end_station, end_station=t.end_station, option=t.option, key=(*t.key, "#1"),
                   nodes=(), group=t.id, step=1)
        tasks[k:k + 1] = [one, two]
        edges = [(one.id if a == t.id else a, one.id if b == t.id else b) for a, b in edges]
        edges = [(two.id if a == one.id and b != two.id else a, b) for a, b in edges] + [(one.id, two.id)]
    if own_walk:
        tasks = [replace(t, duration={a: d + travel[a][t.start_station][t.end_station] for a, d in t.duration.items()})
                 if t.start_station is not None and t.end_station is not None else t for t in tasks]
    tree: dict[str, tuple[str, ...]] = {}
    top: list[str] = [t.sub for t in tasks if t.option is None and t.step == 0] + or_ids
    for or_id in or_ids:
        tree[or_id] = tuple(o.child for o in options if o.or_node == or_id)
        for o in options:
            if o.or_node == or_id:
                tree[o.child] = tuple(t.sub for t in tasks if t.option == o.id and t.step == 0)
    tree["root"] = tuple(top)
    return Problem(name=f"random-n{n}-s{seed}", agents=tuple(names), tasks=tuple(tasks), travel=travel,
                   origin={a: "@start" for a in names}, precedences=tuple(edges), options=tuple(options),
                   ticks_per_second=10, objects=frozenset(t.sub for t in tasks), tree=tree,
                   or_nodes=frozenset(or_ids), root="root", capacity={"oven": capacity} if processes else {})
