"""What a solver returns: the joint schedule, the Or choices and the robot's parse graph pg^r."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field

from xcook.solvers.problem import Problem


class _Frozen(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")


class Step(_Frozen):
    """One step of a sub-task split where its agent may wait (see docs/planning.md, the model of time)."""

    id: str
    start: float = Field(description="seconds, absolute: the agent begins it")
    end: float = Field(description="seconds, absolute: the agent is done with it")
    ready: float = Field(description="seconds, absolute: its effects hold (later than end for a passive process)")


class Slot(_Frozen):
    """One sub-task in an agent's row of the schedule."""

    subtask: str
    label: str
    start: float = Field(description="seconds, absolute")
    end: float = Field(description="seconds, absolute: the sub-task's effects all hold")
    steps: list[Step] = Field(default=[], description="its steps, when it has several or a passive process")

    def units(self) -> list[tuple[str, float, float, float]]:
        """(problem task id, start, agent's end, effects) of each step (the slot itself when it has none)."""
        if not self.steps:
            return [(self.subtask, self.start, self.end, self.end)]
        return [(s.id, s.start, s.end, s.ready) for s in self.steps]


class Schedule(_Frozen):
    format: str = "xcook-schedule/1"
    solver: str
    problem: str = ""
    agents: dict[str, list[Slot]] = Field(description="per agent, its sub-tasks ordered by start")
    choices: dict[str, str] = Field(default={}, description="Or node id -> chosen child id")
    makespan: float
    optimal: bool = Field(description="proven optimal")
    bound: float = Field(description="proven lower bound on the makespan")
    seconds: float = Field(description="wall-clock solve time")
    parse_graph: list[str] = Field(default=[], description="pg^r: the AoG node ids of the chosen parse graph")
    ticks_per_second: int = 100

    def slot(self, subtask: str) -> tuple[str, Slot] | None:
        """The agent doing ``subtask`` and its slot, or None."""
        for agent, slots in self.agents.items():
            for s in slots:
                if s.subtask == subtask:
                    return agent, s
        return None

    def next_for(self, agent: str) -> Slot | None:
        slots = self.agents.get(agent, [])
        return slots[0] if slots else None

    def summary(self) -> str:
        """A plain-text table: one line per slot."""
        lines = [f"{self.solver}: makespan {self.makespan:.2f} s "
                 f"({'optimal' if self.optimal else f'bound {self.bound:.2f} s'}, {self.seconds:.2f} s)"]
        for agent, slots in self.agents.items():
            for s in slots:
                lines.append(f"  {agent:<8} {s.start:8.2f} {s.end:8.2f}  {s.subtask:<6} {s.label}")
                for st in s.steps:
                    ready = f" (ready {st.ready:.2f})" if st.ready != st.end else ""
                    lines.append(f"  {'':<8} {st.start:8.2f} {st.end:8.2f}    {st.id}{ready}")
        for node, child in sorted(self.choices.items()):
            lines.append(f"  choice   {node} -> {child}")
        return "\n".join(lines)


def build_schedule(problem: Problem, solver: str, assignment: dict[str, tuple[str, int]],
                   chosen: frozenset[str], *, optimal: bool, bound: int, seconds: float) -> Schedule:
    """Assemble a Schedule from ``task -> (agent, start tick)`` (ticks converted to seconds)."""
    scale = problem.ticks_per_second
    rows: dict[str, list[tuple[int, Slot]]] = {a: [] for a in problem.agents}
    end_max = problem.t0
    ends = {tid: start + problem.task(tid).duration[agent] for tid, (agent, start) in assignment.items()
            if tid not in problem.fixed}
    # a committed sub-task waiting for a need ends later: after its producers' effects
    ends.update(problem.fixed_ends({tid: e + problem.task(tid).process for tid, e in ends.items()}))
    by_sub: dict[str, list[str]] = {}
    for task_id in sorted(assignment, key=lambda t: (problem.task(t).step, assignment[t][1])):
        by_sub.setdefault(problem.task(task_id).sub, []).append(task_id)
    for sub, steps in by_sub.items():
        agent = assignment[steps[0]][0]
        first = problem.task(steps[0])
        parts = [(tid, assignment[tid][1], ends[tid], ends[tid] + problem.task(tid).process) for tid in steps]
        done = max(r for _, _, _, r in parts)
        end_max = max(end_max, done)
        detail = [Step(id=tid, start=a / scale, end=b / scale, ready=r / scale) for tid, a, b, r in parts]
        if len(parts) == 1 and not first.group and not first.process:
            detail = []
        rows[agent].append((parts[0][1], Slot(subtask=sub, label=first.label, start=parts[0][1] / scale,
                                              end=done / scale, steps=detail)))
    agents = {a: [s for _, s in sorted(r, key=lambda x: (x[0], x[1].subtask))] for a, r in rows.items()}
    choices = {problem.option(o).or_node: problem.option(o).child for o in sorted(chosen)}
    return Schedule(solver=solver, problem=problem.name, agents=agents, choices=choices,
                    makespan=end_max / scale, optimal=optimal, bound=min(bound, end_max) / scale,
                    seconds=round(seconds, 4), parse_graph=problem.parse_graph(chosen),
                    ticks_per_second=scale)
