"""A scripted participant for the server tests and the benchmark: walks to stations by BFS over
the map the server sent, faces them and presses space.

It plays any kitchen: :func:`planned_stations` reads the stations of its own agent's planned
actions from the plan the server recorded in the session's log header (``meta.plan``), and an
``explanation`` that names its expected action (``human_action``) sends it to that action's station
first, as a participant following the robot's instructions would. A press that starts nothing (the
action waits for another agent, a pot still cooking) is repeated, and given up after ``patience``
game seconds. Space starts the first action that can start at the station (the game's rule), which
may not be the planned one; with ``explore`` the bot then, its plan done, tries every station in
turn (pressing again where a press started something), as a participant finding out what is left
would.
"""

from __future__ import annotations

from collections import deque
from typing import Any

from xcook.compiler import ir
from xcook.runtime.tasks import build_task_model
from xcook.solvers.schedule import Schedule

STEPS = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


def planned_stations(aog: ir.AoG, header: dict[str, Any], agent: str) -> list[str]:
    """The stations of ``agent``'s actions in the recorded plan, in its order (the AoG order
    within each sub-task)."""
    plan = Schedule.model_validate(header["meta"]["plan"])
    tasks = build_task_model(aog)
    out = []
    for slot in plan.agents.get(agent, []):
        for tid in tasks.subtasks[slot.subtask].terminals:
            station = tasks.terminal(tid).station
            if station is not None:
                out.append(station)
    return out


class Bot:
    def __init__(self, start: dict[str, Any], plan: list[str], *, aog: ir.AoG | None = None,
                 patience: float = 3.0, explore: bool = False) -> None:
        """``plan``: station names to interact at, in order; ``aog``: the spec, to follow the
        explanations' expected actions (by their labels) too."""
        self.rows = start["rows"]
        self.stations = {s["name"]: s for s in start["stations"]}
        self.blocked = {tuple(c) for s in start["stations"] for c in s["cells"]}
        self.you = start["you"]
        self.plan = list(plan)
        self.tour: list[str] = []  # exploring: the stations left to try
        self.seq = 0
        self.wait_until = -1.0
        self.pressed: tuple[float, tuple[Any, ...]] | None = None  # when, and what the world looked like
        self.patience = patience
        self.explore = explore
        self.followed: list[str] = []  # the expected actions of the explanations it followed
        self.station_of = {} if aog is None else {t.label: t.station for t in aog.terminals() if t.station}

    def floor(self, cell: tuple[int, int]) -> bool:
        r, c = cell
        return (0 <= r < len(self.rows) and 0 <= c < len(self.rows[r]) and self.rows[r][c] not in "X#"
                and cell not in self.blocked)

    def route(self, start: tuple[int, int], goals: set[tuple[int, int]]) -> list[str]:
        prev: dict[tuple[int, int], tuple[tuple[int, int], str] | None] = {start: None}
        queue = deque([start])
        while queue:
            cur = queue.popleft()
            if cur in goals:
                moves = []
                while prev[cur] is not None:
                    cur, m = prev[cur]  # type: ignore[misc]
                    moves.append(m)
                return moves[::-1]
            for m, (dr, dc) in STEPS.items():
                n = (cur[0] + dr, cur[1] + dc)
                if n not in prev and self.floor(n):
                    prev[n] = (cur, m)
                    queue.append(n)
        return []

    def heard(self, explanation: dict[str, Any]) -> None:
        """An explanation: its expected action's station goes first."""
        station = self.station_of.get(explanation.get("human_action") or "")
        if station is not None and station in self.stations:
            self.followed.append(explanation["human_action"])
            if not self.plan or self.plan[0] != station:
                self.plan.insert(0, station)

    def decide(self, state: dict[str, Any]) -> dict[str, Any] | None:
        """The next input (or None) after a ``state`` message."""
        me = state["agents"][self.you]
        r, c = me["pos"]
        if state["ack"] < self.seq:  # the last input is not applied yet
            return None
        mine = [f for f in state["fluents"] if self.you in f.strip("()").split()]
        seen = (me["held"], me["action"], tuple(mine))
        if self.pressed is not None:  # did the press start something?
            when, before = self.pressed
            started = seen != before or me["action"] != "wait"
            if started or state["t"] - when >= (self.patience if self.plan else 0.0):
                self.pressed = None
                if self.plan:
                    self.plan.pop(0)
                elif not started:  # exploring: the next station (after a success, this one again)
                    self.tour.pop(0)
        if not self.plan and not self.tour and self.explore:
            self.tour = list(self.stations)
        targets = self.plan or self.tour
        if not targets or me["action"] != "wait" or abs(r - round(r)) + abs(c - round(c)) > 1e-6:
            return None
        if state["t"] < self.wait_until:
            return None
        cell = (round(r), round(c))
        station = self.stations[targets[0]]
        access = {tuple(a) for a in station["access"]}
        if cell not in access:
            moves = self.route(cell, access)
            if not moves:  # unreachable from here
                targets.pop(0)
                return None
            return self._send(move=moves[0])
        face = next((m for m, (dr, dc) in STEPS.items() if [cell[0] + dr, cell[1] + dc] in station["cells"]), None)
        if self.pressed is None:
            self.pressed = (state["t"], seen)
        self.wait_until = state["t"] + 0.3  # the action starts on the next tick; a retry after a pause
        return self._send(move=face, interact=True)

    def _send(self, move: str | None = None, interact: bool = False) -> dict[str, Any]:
        self.seq += 1
        return {"type": "input", "seq": self.seq, "move": move, "interact": interact}
