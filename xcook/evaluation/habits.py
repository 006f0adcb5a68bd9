"""Each player's own habits, online: P(next kind | context) from the population's tables, updated
by what this player chose in the same context earlier in the same trial.

The population's row is a Dirichlet prior of strength ``k`` (:data:`HABIT_STRENGTHS`, fitted), the
player's own choices so far its counts: after ``n`` own segments in a context the row is
``(k * P_population + counts) / (k + n)``, so the player's habits get the mixing weight
``n / (n + k)`` as the trial goes on. A segment (the ticks up to an interaction) is counted once the
interaction happened, every tick of it in its own context with weight 1 / (the segment's ticks), as
:func:`~xcook.evaluation.baselines.count_transitions` counts the population. Nothing from later in
the trial is used.
"""

from __future__ import annotations

import numpy as np

from xcook.evaluation.baselines import CONTEXT, Track, floored, log_likelihood

HABIT_STRENGTHS: tuple[float, ...] = (0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0)  # the grid k is fitted on


def with_habits(track: Track, rows: np.ndarray, names: list[str], strength: float) -> np.ndarray:
    """``rows`` (the population's P(kind | context) per tick of ``track``) mixed with the player's own
    earlier choices in the same context (``names``); ``strength`` <= 0: ``rows`` as they are."""
    if strength <= 0 or not track.events:
        return rows
    return mix(rows, own_counts(track, names), strength)


def mix(rows: np.ndarray, own: np.ndarray, strength: float) -> np.ndarray:
    """The population's rows as a Dirichlet prior of ``strength``, updated by the ``own`` counts."""
    return (strength * rows + own) / (strength + own.sum(axis=1, keepdims=True))


def own_counts(track: Track, names: list[str]) -> np.ndarray:
    """Per tick, over ``track.kinds``: the player's choices so far (segments whose interaction came
    before the tick) in the tick's context, each segment's ticks counted in their own contexts with
    weight 1 / (the segment's ticks)."""
    out = np.zeros((len(track.ticks), len(track.kinds)))
    counts: dict[tuple[str | None, ...], np.ndarray] = {}
    ctx = [tuple(CONTEXT[n](track, i) for n in names) for i in range(len(track.ticks))]
    index = {k: j for j, k in enumerate(track.kinds)}
    start = 0
    events = iter(track.events)
    nxt = next(events, None)
    for i in range(len(track.ticks)):
        while nxt is not None and nxt[0] < i:  # the segment up to this interaction is over: count it
            j = index.get(nxt[2])
            if j is not None and nxt[0] >= start:
                w = 1.0 / (nxt[0] - start + 1)
                for t in range(start, nxt[0] + 1):
                    counts.setdefault(ctx[t], np.zeros(len(track.kinds)))[j] += w
            start = nxt[0] + 1
            nxt = next(events, None)
        own = counts.get(ctx[i])
        if own is not None:
            out[i] = own
    return out


def fit_strength(tracks: list[Track], rows: dict[int, np.ndarray], names: list[str]) -> float:
    """The strength of :data:`HABIT_STRENGTHS` (or 0, no habits) under which the tracks' next
    interactions are likeliest, given each track's population rows (``rows`` by ``id(track)``: counted
    without the track's own trial, so the player is new to them, as a held-out one is)."""
    own = {id(tr): own_counts(tr, names) for tr in tracks}
    best, best_ll = 0.0, _ll(tracks, rows)
    for k in HABIT_STRENGTHS:
        ll = _ll(tracks, {id(tr): mix(rows[id(tr)], own[id(tr)], k) for tr in tracks})
        if ll > best_ll:
            best, best_ll = k, ll
    return best


def _ll(tracks: list[Track], rows: dict[int, np.ndarray]) -> float:
    return sum(log_likelihood(floored(rows[id(tr)]), tr) for tr in tracks)
