"""The kitchen grid: which cells are floor, where stations and agents are, shortest paths.

Symbols: ``X`` (or ``#``) is a counter, ``' '`` or ``.`` is floor, a station's symbol is a counter
cell holding that station, an agent's start symbol is a floor cell. An agent works at a station
from a floor cell next to it (4-neighbourhood).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

Cell = tuple[int, int]  # (row, col)

COUNTER = frozenset("X#")
FLOOR = frozenset(" .")
NEIGHBOURS = ((-1, 0), (1, 0), (0, -1), (0, 1))


@dataclass
class Grid:
    rows: list[str]
    station_cells: dict[str, list[Cell]] = field(default_factory=dict)  # station symbol -> cells
    start_cells: dict[str, Cell] = field(default_factory=dict)  # agent start symbol -> cell

    @property
    def height(self) -> int:
        return len(self.rows)

    @property
    def width(self) -> int:
        return max((len(r) for r in self.rows), default=0)

    def is_floor(self, cell: Cell) -> bool:
        r, c = cell
        if not (0 <= r < self.height and 0 <= c < len(self.rows[r])):
            return False
        ch = self.rows[r][c]
        return ch in FLOOR or ch in self.start_cells

    def floor_neighbours(self, cell: Cell) -> list[Cell]:
        return [(cell[0] + dr, cell[1] + dc) for dr, dc in NEIGHBOURS if self.is_floor((cell[0] + dr, cell[1] + dc))]

    def access_cells(self, symbol: str) -> list[Cell]:
        """Floor cells from which an agent can work at a station."""
        cells = {n for cell in self.station_cells.get(symbol, []) for n in self.floor_neighbours(cell)}
        return sorted(cells)


def read_grid(rows: list[str], station_symbols: set[str], start_symbols: set[str]) -> Grid:
    """Index a (validated) layout: station and start cells by symbol."""
    grid = Grid(rows=list(rows))
    for r, row in enumerate(rows):
        for c, ch in enumerate(row):
            if ch in station_symbols:
                grid.station_cells.setdefault(ch, []).append((r, c))
            elif ch in start_symbols:
                grid.start_cells[ch] = (r, c)
    return grid


def flood(sources: Iterable[Cell], neighbours: Callable[[Cell], list[Cell]],
          is_floor: Callable[[Cell], bool]) -> dict[Cell, int]:
    """Breadth-first steps from the nearest source (a floor cell) to every reachable floor cell."""
    dist = {s: 0 for s in sources if is_floor(s)}
    queue = deque(dist)
    while queue:
        cell = queue.popleft()
        for n in neighbours(cell):
            if n not in dist:
                dist[n] = dist[cell] + 1
                queue.append(n)
    return dist


def bfs(grid: Grid, sources: list[Cell]) -> dict[Cell, int]:
    """Steps from the nearest source to every reachable floor cell of the grid."""
    return flood(sources, grid.floor_neighbours, grid.is_floor)


def reachable_floor(grid: Grid, start: Cell) -> set[Cell]:
    return set(bfs(grid, [start]))


def shortest_path(grid: Grid, start: Cell, goals: set[Cell]) -> list[Cell] | None:
    """A shortest floor path from ``start`` to any cell of ``goals`` (both ends included)."""
    if start in goals:
        return [start]
    parent: dict[Cell, Cell | None] = {start: None}
    queue = deque([start])
    while queue:
        cell = queue.popleft()
        for n in grid.floor_neighbours(cell):
            if n in parent:
                continue
            parent[n] = cell
            if n in goals:
                path = [n]
                while parent[path[-1]] is not None:
                    path.append(parent[path[-1]])  # type: ignore[arg-type]
                return path[::-1]
            queue.append(n)
    return None
