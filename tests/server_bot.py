"""A scripted participant for the server tests and the benchmark: walks to stations by BFS over
the map the server sent, faces them and presses space."""

from __future__ import annotations

from collections import deque
from typing import Any

STEPS = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}


class Bot:
    def __init__(self, start: dict[str, Any], plan: list[str]) -> None:
        """``plan``: station names to interact at, in order."""
        self.rows = start["rows"]
        self.stations = {s["name"]: s for s in start["stations"]}
        self.blocked = {tuple(c) for s in start["stations"] for c in s["cells"]}
        self.you = start["you"]
        self.plan = list(plan)
        self.seq = 0
        self.wait_until = -1.0
        self.last_busy = False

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

    def decide(self, state: dict[str, Any]) -> dict[str, Any] | None:
        """The next input (or None) after a ``state`` message."""
        me = state["agents"][self.you]
        r, c = me["pos"]
        if not self.plan or me["action"] not in ("wait",) or abs(r - round(r)) + abs(c - round(c)) > 1e-6:
            return None
        if state["t"] < self.wait_until or state["ack"] < self.seq:  # the last input is not applied yet
            return None
        cell = (round(r), round(c))
        station = self.stations[self.plan[0]]
        access = {tuple(a) for a in station["access"]}
        if cell not in access:
            moves = self.route(cell, access)
            return self._send(move=moves[0]) if moves else None
        face = next(m for m, (dr, dc) in STEPS.items() if [cell[0] + dr, cell[1] + dc] in station["cells"])
        self.plan.pop(0)
        self.wait_until = state["t"] + 0.3  # the action starts on the next tick
        return self._send(move=face, interact=True)

    def _send(self, move: str | None = None, interact: bool = False) -> dict[str, Any]:
        self.seq += 1
        return {"type": "input", "seq": self.seq, "move": move, "interact": interact}
