"""Trajectory samplers: K plausible paths from a position to a station, for the likelihood of
human mind inference.

* :class:`GridSampler` - noisy shortest paths on the grid: from each cell the next one is drawn
  with probability proportional to ``exp(-beta * (distance-to-goal after the step))`` (a Boltzmann
  policy over the BFS distance field), so paths are mostly shortest with some detours. Cheap.
* :class:`RRTStarSampler` - RRT* on the continuous map with OMPL's ``RRTstar`` (the ``ompl`` PyPI
  package): for each access cell of a station, K trees are grown from that cell (with K seeds) over
  the free space, and a path from any start is the straight segment to the nearest visible tree
  vertex followed by the tree's (near-optimal) branch to the root. One tree answers every start,
  so the cost is paid once per (station access cell, sample).

Both are deterministic for a given seed and cache what they compute. :func:`timed` turns a
polyline into a trajectory of one point per tick at the agent's speed.
"""

from __future__ import annotations

import atexit
import functools
import os
import zlib
from typing import Any, Protocol

import numpy as np

try:
    from numpy._core.multiarray import interp as _interp  # what np.interp calls, for float arrays
except ImportError:  # pragma: no cover - another numpy layout
    _interp = np.interp

from xcook.compiler.layout import Cell
from xcook.extras import need
from xcook.runtime.world import Kitchen


def stable_seed(*parts: object) -> int:
    """A seed from values, stable across processes (Python's ``hash`` of strings is not)."""
    return zlib.crc32(repr(parts).encode("utf-8"))


Weighted = list[tuple[np.ndarray, float]]  # distinct polylines (n, 2) and their sample frequencies


class Sampler(Protocol):
    samples: int

    def paths(self, start: Cell, station: str) -> Weighted:
        """``samples`` polylines from the centre of ``start`` to an access cell of the station, the
        identical ones merged: (polyline, frequency), frequencies summing to 1."""
        ...


def merge(paths: list[np.ndarray]) -> Weighted:
    counts: dict[bytes, tuple[np.ndarray, int]] = {}
    for p in paths:
        key = np.round(p, 6).tobytes()
        arr, n = counts.get(key, (p, 0))
        counts[key] = (arr, n + 1)
    total = len(paths)
    return [(arr, n / total) for arr, n in counts.values()]


class GridSampler:
    def __init__(self, kitchen: Kitchen, samples: int = 8, beta: float = 2.0, seed: int = 0) -> None:
        self.kitchen = kitchen
        self.samples = samples
        self.beta = beta
        self.seed = seed
        self._cache: dict[tuple[Cell, str], Weighted] = {}

    def paths(self, start: Cell, station: str) -> Weighted:
        key = (start, station)
        if key not in self._cache:
            rng = np.random.default_rng(stable_seed(self.seed, start, station))
            dist = self.kitchen.station_distances(station)
            self._cache[key] = merge([self._one(start, dist, rng) for _ in range(self.samples)])
        return self._cache[key]

    def _one(self, start: Cell, dist: dict[Cell, int], rng: np.random.Generator) -> np.ndarray:
        return np.array(noisy_path(self.kitchen, start, dist, self.beta, rng), dtype=float)


def noisy_path(
    kitchen: Kitchen, start: Cell, dist: dict[Cell, int], beta: float, rng: np.random.Generator
) -> list[Cell]:
    """A Boltzmann-noisy walk down the distance field ``dist`` from ``start`` to a cell at 0."""
    if start not in dist:
        return [start]
    path = [start]
    limit = 4 * (dist[start] + 2)
    while dist[path[-1]] > 0 and len(path) < limit:
        cur = path[-1]
        options = [n for n in kitchen.neighbours(cur) if n in dist]
        if len(path) > 1 and dist[path[-2]] >= dist[cur]:  # no immediate U-turns, except back
            options = [n for n in options if n != path[-2]] or options  # toward the goal after a wrong step
        energy = np.array([dist[n] for n in options], dtype=float)
        w = np.exp(-beta * (energy - energy.min()))
        path.append(options[draw(rng, w / w.sum())])
    while dist[path[-1]] > 0:  # walk the rest greedily (bounded detours)
        cur = path[-1]
        path.append(min(kitchen.neighbours(cur), key=lambda n: (dist.get(n, 1 << 30), n)))
    return path


def draw(rng: np.random.Generator, p: np.ndarray) -> int:
    """``rng.choice(len(p), p=p)``: the same draw from the same state (numpy's own steps - the cumulative
    sum scaled to end at 1, one uniform, the first index above it), without its argument checks, which
    cost twice the draw (a walk draws once per step)."""
    cdf = p.cumsum()
    cdf /= cdf[-1]
    return int(cdf.searchsorted(rng.random(), side="right"))


def timed(polyline: np.ndarray, start: np.ndarray, step: float, n: int) -> np.ndarray:
    """``n`` points along ``start -> polyline``, ``step`` apart (speed * tick), holding at the end."""
    # this runs for every sample on every tick: numpy's ufuncs and compiled interp called directly
    # (the same arithmetic as vstack / diff / cumsum / np.interp, without their Python wrappers)
    pts = np.empty((len(polyline) + 1, 2))
    pts[0] = start
    pts[1:] = polyline
    seg = pts[1:] - pts[:-1]
    cum = np.empty(len(pts))
    cum[0] = 0.0
    np.add.accumulate(np.hypot(seg[:, 0], seg[:, 1]), out=cum[1:])
    s = np.minimum(_distances(n, step), cum[-1])
    out = np.empty((n, 2))
    out[:, 0] = _interp(s, cum, pts[:, 0])
    out[:, 1] = _interp(s, cum, pts[:, 1])
    return out


@functools.lru_cache(maxsize=256)
def _distances(n: int, step: float) -> np.ndarray:
    """``arange(n) * step`` (read-only: shared by the samples of a tick)."""
    out = np.arange(n) * step
    out.flags.writeable = False
    return out


# -- RRT* (OMPL) ------------------------------------------------------------------------------


_SILENCED = False


def _silence_nanobind_at_exit() -> None:
    """OMPL's bindings print reference-leak warnings while the interpreter shuts down; send
    stderr to /dev/null after the program has finished so they do not reach the user."""
    global _SILENCED
    if _SILENCED:
        return
    _SILENCED = True

    def close_stderr() -> None:
        try:
            fd = os.open(os.devnull, os.O_WRONLY)
            os.dup2(fd, 2)
        except OSError:  # pragma: no cover
            pass

    atexit.register(close_stderr)


def _ompl() -> tuple[Any, Any, Any]:
    ob, og, ou = need("ompl.base"), need("ompl.geometric"), need("ompl.util")
    ou.setLogLevel(ou.LogLevel.LOG_NONE)
    _silence_nanobind_at_exit()
    return ob, og, ou


class Tree:
    """An RRT* tree: vertices (v, 2) and the parent index of each (the root's is -1)."""

    def __init__(self, points: np.ndarray, parent: np.ndarray) -> None:
        self.points = points
        self.parent = parent

    def branch(self, i: int) -> np.ndarray:
        out = []
        while i >= 0:
            out.append(self.points[i])
            i = int(self.parent[i])
        return np.array(out)


class RRTStarSampler:
    def __init__(
        self, kitchen: Kitchen, samples: int = 8, iterations: int = 300, max_range: float = 0.7, seed: int = 0
    ) -> None:
        self.kitchen = kitchen
        self.samples = samples
        self.iterations = iterations
        self.range = max_range
        self.seed = seed
        self._trees: dict[tuple[Cell, int], Tree] = {}
        self._cache: dict[tuple[Cell, str], Weighted] = {}

    def free(self, r: float, c: float) -> bool:
        return self.kitchen.is_floor((int(round(r)), int(round(c))))

    def segment_free(self, a: np.ndarray, b: np.ndarray, resolution: float = 0.05) -> bool:
        n = max(2, int(np.ceil(float(np.hypot(*(b - a))) / resolution)) + 1)
        return all(self.free(r, c) for r, c in np.linspace(a, b, n))

    def tree(self, root: Cell, k: int) -> Tree:
        key = (root, k)
        if key not in self._trees:
            self._trees[key] = self._grow(root, stable_seed(self.seed, root, k) or 1)
        return self._trees[key]

    def _grow(self, root: Cell, seed: int) -> Tree:
        ob, og, ou = _ompl()
        ou.RNG.setSeed(seed)  # new RNGs draw their seeds from here
        space = ob.RealVectorStateSpace(2)
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, -0.5)
        bounds.setHigh(0, self.kitchen.height - 0.5)
        bounds.setLow(1, -0.5)
        bounds.setHigh(1, self.kitchen.width - 0.5)
        space.setBounds(bounds)
        si = ob.SpaceInformation(space)
        si.setStateValidityChecker(lambda s: self.free(s[0], s[1]))
        si.setStateValidityCheckingResolution(0.02)
        si.setup()
        start, goal = space.allocState(), space.allocState()
        start[0], start[1] = float(root[0]), float(root[1])
        goal[0], goal[1] = -1e3, -1e3  # unreachable: grow the tree for the whole budget
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(start, goal, 1e-3)
        planner = og.RRTstar(si)
        planner.setRange(self.range)
        planner.setGoalBias(0.0)
        planner.setProblemDefinition(pdef)
        planner.setup()
        count = [0]

        def stop() -> bool:
            count[0] += 1
            return count[0] > self.iterations

        planner.solve(ob.PlannerTerminationCondition(stop))
        data = ob.PlannerData(si)
        planner.getPlannerData(data)
        nv = data.numVertices()
        pts = np.array([(data.getVertex(i).getState()[0], data.getVertex(i).getState()[1]) for i in range(nv)])
        parent = np.full(nv, -1, dtype=int)
        for i in range(nv):
            incoming = data.getIncomingEdges(i)
            if incoming:
                parent[i] = int(incoming[0])
        return Tree(pts, parent)

    def paths(self, start: Cell, station: str) -> Weighted:
        key = (start, station)
        if key in self._cache:
            return self._cache[key]
        dist = {a: self.kitchen.distances_to([a]).get(start, 1 << 30) for a in self.kitchen.access(station)}
        root = min(dist, key=lambda a: (dist[a], a))
        p = np.array(start, dtype=float)
        out = []
        for k in range(self.samples):
            tree = self.tree(root, k)
            order = np.argsort(np.hypot(*(tree.points - p).T))
            chosen = next((int(i) for i in order[:50] if self.segment_free(p, tree.points[i])), None)
            if chosen is None:
                out.append(np.array([p, *map(np.array, [root])], dtype=float))
            else:
                out.append(np.vstack([p[None, :], tree.branch(chosen)]))
        self._cache[key] = merge(out)
        return self._cache[key]


def make_sampler(kind: str, kitchen: Kitchen, samples: int, seed: int, *, beta: float = 2.0,
                 iterations: int = 300, max_range: float = 0.7) -> GridSampler | RRTStarSampler:
    if kind == "rrtstar":
        return RRTStarSampler(kitchen, samples, iterations, max_range, seed)
    return GridSampler(kitchen, samples, beta, seed)
