"""Predicting the station kind of a human's next interaction: the data and the baselines.

A :class:`Track` is one player of one log, tick by tick: the cell, what is held, the station kind
of the last interaction and where that segment started, and the answer (the kind of the next
effective interaction at or after this tick, and how many ticks ahead it is). Predictors turn a
track into one probability row per tick over the track's station kinds.

Baselines (all fitted per layout, on the tracks passed to ``fit`` only):
``frequent``  the most frequent target;
``nearest``   P(g) ∝ exp(-beta d(now, g));
``markov``    P(g | held object, last interaction's kind), add-one smoothed with back-off;
``goal``      Masters & Sardina: P(g) ∝ exp(-beta (d(now, g) - d(segment start, g))) prior(g);
``product``   markov × the goal recogniser's cost-difference term.
``d`` is the shortest-path distance to a floor cell next to a station of kind ``g``.
"""

from __future__ import annotations

from collections import Counter, defaultdict, deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from xcook.logs.overcooked.source import INGREDIENTS  # what goes into a pot
from xcook.logs.schema import Log

DISH = "dish"
EPS = 1e-3  # every prediction is mixed with this much of the uniform distribution
NOT_INTERACTIONS = frozenset({"noop"})
Cell = tuple[int, int]
BETAS = tuple(float(b) for b in np.round(np.concatenate([np.arange(0, 2, 0.1), np.arange(2, 8.5, 0.5)]), 2))


@dataclass
class Track:
    log: str
    layout: str
    player: str
    kinds: list[str]  # station kinds this player can reach, the prediction space
    ticks: list[int]
    times: list[float]
    source_steps: list[int | None]
    cells: list[Cell]
    positions: list[tuple[float, float]]
    held: list[str | None]
    last: list[str | None]  # kind of the last effective interaction before this tick
    seg_start: list[Cell]  # cell where the current segment started
    target: list[str | None]  # kind of the next effective interaction (at or after this tick)
    ahead: list[int | None]  # records until it (its record index minus this one's)
    events: list[tuple[int, str, str]]  # (tick index, event kind, station kind)
    objects: list[dict[str, str]]
    faced: list[str | None] = field(default_factory=list)  # kind of the station the player faces, if any
    coming: list[int] = field(default_factory=list)  # ingredients (onions, tomatoes) the other players hold
    partner: list[str | None] = field(default_factory=list)  # what the other player holds (the first one)
    pots: list[str] = field(default_factory=list)  # the pots' state: ready, cooking, full-soon, filling, empty
    demand: list[str] = field(default_factory=list)  # dish demand: soups to serve minus the partners' dishes
    dist: dict[str, np.ndarray] = field(default_factory=dict)  # kind -> d(cell) per tick
    start_dist: dict[str, np.ndarray] = field(default_factory=dict)  # kind -> d(segment start)

    def scored(self) -> np.ndarray:
        """Indices of ticks that have an answer."""
        return np.array([i for i, g in enumerate(self.target) if g is not None], dtype=int)

    def target_index(self) -> np.ndarray:
        return np.array([self.kinds.index(g) if g in self.kinds else -1 for g in self.target if g is not None])


def floor_cells(rows: list[str], stations: dict[str, list[Cell]]) -> set[Cell]:
    blocked = {tuple(c) for cells in stations.values() for c in cells}
    return {(r, c) for r, row in enumerate(rows) for c, ch in enumerate(row)
            if ch not in "X#" and (r, c) not in blocked}


def kind_distances(log: Log) -> dict[str, dict[Cell, int]]:
    """Station kind -> BFS steps from each floor cell to the nearest floor cell next to a station of
    that kind."""
    lay = log.header.layout
    rows = lay.rows or []
    floor = floor_cells(rows, lay.stations)
    out: dict[str, dict[Cell, int]] = {}
    by_kind: dict[str, list[Cell]] = defaultdict(list)
    for st, cells in lay.stations.items():
        key = lay.station_kinds.get(st, st)
        by_kind[key].extend(tuple(c) for c in cells)  # type: ignore[misc]
    for kind, cells in by_kind.items():
        goals = {(r + dr, c + dc) for r, c in cells for dr, dc in ((1, 0), (-1, 0), (0, 1), (0, -1))} & floor
        dist = {g: 0 for g in goals}
        queue = deque(goals)
        while queue:
            r, c = queue.popleft()
            for n in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
                if n in floor and n not in dist:
                    dist[n] = dist[(r, c)] + 1
                    queue.append(n)
        out[kind] = dist
    return out


def tracks_of(log: Log, players: list[str] | None = None, name: str | None = None) -> list[Track]:
    """One track per player (default: every agent of the header but its robots, whose moves xcook's
    own plan made: the predictors are scored on people; in a study's log, the participant's agent
    alone - another human there was simulated)."""
    header = log.header
    layout = header.layout_key()
    dists = kind_distances(log)
    lay = header.layout
    cell_kind = {(int(c[0]), int(c[1])): lay.station_kinds.get(st, st) for st, cs in lay.stations.items() for c in cs}
    out = []
    starts = {a.name: a.start for a in header.agents}
    played = header.played()
    for player in players or ([played] if played else [a.name for a in header.agents if a.role != "robot"]):
        n = len(log.ticks)
        cells: list[Cell] = []
        pos: list[tuple[float, float]] = []
        held: list[str | None] = []
        faced: list[str | None] = []
        events: list[tuple[int, str, str]] = []
        first = starts.get(player) or next((tk.agents[player].pos for tk in log.ticks if player in tk.agents),
                                           (0.0, 0.0))
        for i, tk in enumerate(log.ticks):
            st = tk.agents.get(player)
            if st is None:  # the agent is absent from this tick: keep the previous state (at first, its start)
                faced.append(None)
                pos.append(pos[-1] if pos else (float(first[0]), float(first[1])))
                cells.append(cells[-1] if cells else (int(round(first[0])), int(round(first[1]))))
                held.append(held[-1] if held else None)
                continue
            pos.append((float(st.pos[0]), float(st.pos[1])))
            cells.append((int(round(st.pos[0])), int(round(st.pos[1]))))
            held.append(st.held)
            if st.facing is not None:
                fc = (int(round(st.pos[0] + st.facing[0])), int(round(st.pos[1] + st.facing[1])))
                faced.append(cell_kind.get(fc))
            else:
                faced.append(None)
            ev = st.event
            # an Overcooked log names the station's kind, an `xcook run` log the station (its kind by the header)
            kind = (ev.station_kind or (lay.station_kinds.get(ev.station, ev.station) if ev.station else None)
                    if ev is not None else None)
            if ev is not None and ev.kind not in NOT_INTERACTIONS and kind:
                events.append((i, ev.kind, kind))
        target: list[str | None] = [None] * n
        ahead: list[int | None] = [None] * n
        j = 0
        for i in range(n):
            while j < len(events) and events[j][0] < i:
                j += 1
            if j < len(events):
                target[i], ahead[i] = events[j][2], events[j][0] - i
        last: list[str | None] = [None] * n
        seg: list[Cell] = [cells[0] if cells else (0, 0)] * n
        cur_last: str | None = None
        cur_seg = cells[0] if cells else (0, 0)
        k = 0
        for i in range(n):
            while k < len(events) and events[k][0] < i:
                cur_last, cur_seg = events[k][2], cells[events[k][0]]
                k += 1
            last[i], seg[i] = cur_last, cur_seg
        start_cell = cells[0] if cells else (0, 0)
        kinds = sorted(kd for kd, d in dists.items() if start_cell in d)
        if not kinds:
            kinds = sorted(dists)
        tr = Track(log=name or log.path or "?", layout=layout, player=player, kinds=kinds,
                   ticks=[t.tick for t in log.ticks], times=[t.t for t in log.ticks],
                   source_steps=[t.source_step for t in log.ticks], cells=cells, positions=pos, held=held,
                   last=last, seg_start=seg, target=target, ahead=ahead, events=events,
                   objects=[dict(t.extra.get("objects", {})) for t in log.ticks], faced=faced,
                   coming=[sum(1 for a, s in t.agents.items() if a != player and s.held in INGREDIENTS)
                           for t in log.ticks],
                   partner=[next((s.held for a, s in t.agents.items() if a != player), None) for t in log.ticks])
        pot_cells = [f"{int(c[0])},{int(c[1])}" for st, cs in lay.stations.items()
                     if lay.station_kinds.get(st, st) == "pot" for c in cs]
        tr.pots = [pot_state(tk.extra.get("objects", {}), pot_cells, coming)
                   for tk, coming in zip(log.ticks, tr.coming, strict=True)]
        tr.demand = [dish_demand(tk.extra.get("objects", {}), pot_cells, coming,
                                 sum(1 for a, s in tk.agents.items() if a != player and s.held == DISH))
                     for tk, coming in zip(log.ticks, tr.coming, strict=True)]
        big = 1e3
        for kd in kinds:
            d = dists[kd]
            tr.dist[kd] = np.array([d.get(c, big) for c in cells], dtype=float)
            tr.start_dist[kd] = np.array([d.get(c, big) for c in seg], dtype=float)
        out.append(tr)
    return out


def pot_state(objects: object, pot_cells: list[str], coming: int = 0) -> str:
    """The most advanced pot: ``ready``, ``cooking``, ``full-soon`` (full once the partner's onions
    are in), ``filling`` or ``empty`` (what the AoG's cook and serve steps depend on)."""
    objs = objects if isinstance(objects, dict) else {}
    best = "empty"
    order = ("empty", "filling", "full-soon", "cooking", "ready")
    for cell in pot_cells:
        thing = str(objs.get(cell, ""))
        if not thing.startswith("soup:"):
            continue
        _, count, status = (thing.split(":") + ["", ""])[:3]
        n = int(count) if count.isdigit() else 0
        state = status if status in ("cooking", "ready") else ("full-soon" if n + coming >= 3 else "filling")
        if order.index(state) > order.index(best):
            best = state
    return best


def dish_demand(objects: object, pot_cells: list[str], coming: int, dishes: int) -> str:
    """Every pot's soup that wants a dish (cooking, ready, or full once the partners' ingredients are
    in), minus the dishes the other players already carry: ``none``, ``one`` or ``more``."""
    objs = objects if isinstance(objects, dict) else {}
    soups = 0
    for cell in pot_cells:
        thing = str(objs.get(cell, ""))
        if thing.startswith("soup:"):
            _, count, status = (thing.split(":") + ["", ""])[:3]
            n = int(count) if count.isdigit() else 0
            soups += status in ("cooking", "ready") or n + coming >= 3
    left = soups - dishes
    return "none" if left <= 0 else ("one" if left == 1 else "more")


# the variables a transition context may use (Track, tick index) -> value
CONTEXT: dict[str, Callable[[Track, int], str | None]] = {
    "held": lambda tr, i: tr.held[i],
    "last": lambda tr, i: tr.last[i],
    "pot": lambda tr, i: tr.pots[i] if tr.pots else None,
    "partner": lambda tr, i: tr.partner[i] if tr.partner else None,
    "demand": lambda tr, i: tr.demand[i] if tr.demand else None,
}


def count_transitions(tracks: list[Track], names: list[str]) -> dict[tuple[str | None, ...], Counter[str]]:
    """Per context prefix (held), (held, last), ...: how often each kind was the next interaction.
    Every tick with an answer counts, weighted so that each segment (interaction) counts 1 in all."""
    out: dict[tuple[str | None, ...], Counter[str]] = defaultdict(Counter)
    for tr in tracks:
        seg_len: Counter[int] = Counter()
        for i, ahead in enumerate(tr.ahead):
            if ahead is not None:
                seg_len[i + ahead] += 1
        for i, g in enumerate(tr.target):
            if g is None or tr.ahead[i] is None:
                continue
            w = 1.0 / seg_len[i + tr.ahead[i]]  # type: ignore[operator]
            ctx = tuple(CONTEXT[n](tr, i) for n in names)
            for k in range(1, len(names) + 1):
                out[ctx[:k]][g] += w
    return dict(out)


def transition_table(track: Track, prior: dict[str, float], counts: dict[tuple[str | None, ...], Counter[str]],
                     names: list[str], alpha: float = 0.5) -> np.ndarray:
    """P(next kind | context) per tick over ``track.kinds``, add-``alpha`` smoothing that backs off
    from the finest context to coarser ones and to ``prior``."""
    base = np.array([prior.get(k, 1e-6) for k in track.kinds])
    base = base / base.sum()
    m = alpha * len(track.kinds)
    cache: dict[tuple[str | None, ...], np.ndarray] = {}
    rows = np.empty((len(track.ticks), len(track.kinds)))
    for i in range(len(track.ticks)):
        ctx = tuple(CONTEXT[n](track, i) for n in names)
        if ctx not in cache:
            p = base
            for k in range(1, len(names) + 1):
                cnt = counts.get(ctx[:k])
                if cnt is None:
                    break
                c = np.array([cnt.get(kd, 0.0) for kd in track.kinds])
                p = (c + m * p) / (c.sum() + m)
            cache[ctx] = p / p.sum()
        rows[i] = cache[ctx]
    return rows


# -- predictors -------------------------------------------------------------------------------


class Predictor(Protocol):
    name: str

    def fit(self, tracks: list[Track]) -> None: ...

    def predict(self, track: Track) -> np.ndarray:
        """(ticks, len(track.kinds)) probabilities, rows summing to one."""
        ...


def _normalise(scores: np.ndarray) -> np.ndarray:
    """Rows of log-scores -> probabilities mixed with EPS of the uniform."""
    s = scores - scores.max(axis=1, keepdims=True)
    p = np.exp(s)
    p /= p.sum(axis=1, keepdims=True)
    return floored(p)


def floored(probs: np.ndarray) -> np.ndarray:
    """Rows of probabilities mixed with EPS of the uniform, as every prediction is scored."""
    return (1 - EPS) * probs + EPS / max(1, probs.shape[-1])


def log_likelihood(probs: np.ndarray, track: Track) -> float:
    idx = track.scored()
    if len(idx) == 0:
        return 0.0
    ti = track.target_index()
    p = np.where(ti >= 0, probs[idx, np.maximum(ti, 0)], EPS / max(1, probs.shape[1]))
    return float(np.log(p).sum())


class Frequent:
    name = "frequent"

    def __init__(self) -> None:
        self.prior: dict[str, dict[str, float]] = {}

    def fit(self, tracks: list[Track]) -> None:
        self.prior = fit_prior(tracks)

    def predict(self, track: Track) -> np.ndarray:
        pri = self.prior.get(track.layout, {})
        row = np.log(np.array([pri.get(k, 1e-6) for k in track.kinds]))
        return _normalise(np.repeat(row[None, :], len(track.ticks), axis=0))


def fit_prior(tracks: list[Track]) -> dict[str, dict[str, float]]:
    counts: dict[str, Counter[str]] = defaultdict(Counter)
    kinds: dict[str, set[str]] = defaultdict(set)
    for tr in tracks:
        kinds[tr.layout] |= set(tr.kinds)
        counts[tr.layout].update(g for g in tr.target if g is not None)
    out = {}
    for lay, c in counts.items():
        total = sum(c.values()) + len(kinds[lay])
        out[lay] = {k: (c[k] + 1) / total for k in kinds[lay]}
    return out


def _fit_beta(tracks: list[Track], scores: Callable[[Track, float], np.ndarray]) -> float:
    """The beta of a grid that maximises the log-likelihood of ``scores(track, beta)``."""
    best, best_ll = 0.0, -np.inf
    for beta in BETAS:
        ll = sum(log_likelihood(_normalise(scores(tr, beta)), tr) for tr in tracks)
        if ll > best_ll:
            best, best_ll = beta, ll
    return best


def _dist_matrix(track: Track, start: bool = False) -> np.ndarray:
    src = track.start_dist if start else track.dist
    return np.stack([src[k] for k in track.kinds], axis=1)


class Nearest:
    name = "nearest"

    def __init__(self) -> None:
        self.beta: dict[str, float] = {}

    @staticmethod
    def scores(track: Track, beta: float) -> np.ndarray:
        return -beta * _dist_matrix(track)

    def fit(self, tracks: list[Track]) -> None:
        for lay, group in by_layout(tracks).items():
            self.beta[lay] = _fit_beta(group, self.scores)

    def predict(self, track: Track) -> np.ndarray:
        # beta > 0 at least, so that the nearest station is the top guess as the name says
        return _normalise(self.scores(track, max(self.beta.get(track.layout, 1.0), 0.05)))


class Markov:
    name = "markov"

    def __init__(self, alpha: float = 0.5) -> None:
        self.alpha = alpha
        self.counts: dict[str, dict[tuple[str | None, str | None], Counter[str]]] = {}
        self.by_held: dict[str, dict[str | None, Counter[str]]] = {}
        self.prior: dict[str, dict[str, float]] = {}

    def fit(self, tracks: list[Track]) -> None:
        self.prior = fit_prior(tracks)
        for lay, group in by_layout(tracks).items():
            c: dict[tuple[str | None, str | None], Counter[str]] = defaultdict(Counter)
            h: dict[str | None, Counter[str]] = defaultdict(Counter)
            for tr in group:
                # one count per segment: the interaction that ended it, in the context it started in
                prev: str | None = None
                for i, _kind, station_kind in tr.events:
                    c[(tr.held[i], prev)][station_kind] += 1
                    h[tr.held[i]][station_kind] += 1
                    prev = station_kind
            self.counts[lay], self.by_held[lay] = dict(c), dict(h)

    def table(self, track: Track) -> np.ndarray:
        lay = track.layout
        pri = self.prior.get(lay, {})
        base = np.array([pri.get(k, 1e-6) for k in track.kinds])
        cache: dict[tuple[str | None, str | None], np.ndarray] = {}
        rows = np.empty((len(track.ticks), len(track.kinds)))
        for i, ctx in enumerate(zip(track.held, track.last, strict=True)):
            if ctx not in cache:
                back = self.by_held.get(lay, {}).get(ctx[0], Counter())
                nb = sum(back[k] for k in track.kinds)
                p_held = (np.array([back[k] for k in track.kinds]) + self.alpha * len(track.kinds) * base) / (
                    nb + self.alpha * len(track.kinds))
                cnt = self.counts.get(lay, {}).get(ctx, Counter())
                n = sum(cnt[k] for k in track.kinds)
                p = (np.array([cnt[k] for k in track.kinds]) + self.alpha * len(track.kinds) * p_held) / (
                    n + self.alpha * len(track.kinds))
                cache[ctx] = p / p.sum()
            rows[i] = cache[ctx]
        return rows

    def predict(self, track: Track) -> np.ndarray:
        return _normalise(np.log(self.table(track)))


class GoalRecogniser:
    """Masters & Sardina (2017): cost difference of the observed path against the optimal one."""

    name = "goal"

    def __init__(self) -> None:
        self.beta: dict[str, float] = {}
        self.prior: dict[str, dict[str, float]] = {}

    @staticmethod
    def cost_term(track: Track, beta: float) -> np.ndarray:
        return -beta * (_dist_matrix(track) - _dist_matrix(track, start=True))

    def _scores(self, track: Track, beta: float) -> np.ndarray:
        pri = self.prior.get(track.layout, {})
        return self.cost_term(track, beta) + np.log(np.array([pri.get(k, 1e-6) for k in track.kinds]))[None, :]

    def fit(self, tracks: list[Track]) -> None:
        self.prior = fit_prior(tracks)
        for lay, group in by_layout(tracks).items():
            self.beta[lay] = _fit_beta(group, self._scores)

    def predict(self, track: Track) -> np.ndarray:
        return _normalise(self._scores(track, self.beta.get(track.layout, 1.0)))


class Product:
    """The Markov model times the goal recogniser's likelihood term."""

    name = "product"

    def __init__(self) -> None:
        self.markov = Markov()
        self.beta: dict[str, float] = {}

    def _scores(self, track: Track, beta: float, table: np.ndarray | None = None) -> np.ndarray:
        tab = self.markov.table(track) if table is None else table
        return np.log(tab) + GoalRecogniser.cost_term(track, beta)

    def fit(self, tracks: list[Track]) -> None:
        self.markov.fit(tracks)
        tables = {id(tr): self.markov.table(tr) for tr in tracks}
        for lay, group in by_layout(tracks).items():
            self.beta[lay] = _fit_beta(group, lambda tr, b: self._scores(tr, b, tables[id(tr)]))

    def predict(self, track: Track) -> np.ndarray:
        return _normalise(self._scores(track, self.beta.get(track.layout, 1.0)))


def by_layout(tracks: list[Track]) -> dict[str, list[Track]]:
    out: dict[str, list[Track]] = defaultdict(list)
    for tr in tracks:
        out[tr.layout].append(tr)
    return dict(out)


BASELINES: dict[str, type] = {
    "frequent": Frequent, "nearest": Nearest, "markov": Markov, "goal": GoalRecogniser, "product": Product,
}
