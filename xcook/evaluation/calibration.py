"""The calibration step of the next-interaction prediction: ``P'(kind) ∝ P(kind) ** a``.

One exponent ``a`` per layout (``LayoutTables.sharpness``; a < 1 softens an over-confident
prediction, a > 1 sharpens an under-confident one; the most probable kind stays the most probable,
so top-1 accuracy does not change). It is fitted on predictions the tables did not see: inside the
train tracks, by cross-validation by trial (:meth:`~xcook.evaluation.replay.MindPredictor.fit`),
as the maximum likelihood exponent of :data:`SHARPNESS`.
"""

from __future__ import annotations

import numpy as np

from xcook.evaluation.baselines import Track, floored, log_likelihood

SHARPNESS: tuple[float, ...] = tuple(float(a) for a in np.round(np.arange(0.5, 2.01, 0.05), 2))


def sharpen(probs: np.ndarray, a: float) -> np.ndarray:
    """Rows of probabilities raised to the power ``a`` and normalised (``a`` = 1: unchanged)."""
    if a == 1.0:
        return probs
    p = np.power(np.maximum(probs, 0.0), a)
    z = p.sum(axis=-1, keepdims=True)
    return np.where(z > 0, p / np.where(z > 0, z, 1.0), probs)


def sharpen_row(values: list[float], a: float) -> list[float]:
    """One row of :func:`sharpen` in plain floats (replay calls it every tick, for a handful of kinds)."""
    p = [max(v, 0.0) ** a for v in values]
    z = sum(p)
    return [v / z for v in p] if z > 0 else values


def fit_sharpness(predictions: list[tuple[np.ndarray, Track]]) -> float:
    """The exponent of :data:`SHARPNESS` under which the tracks' next interactions are likeliest
    (each prediction a track's rows of raw ``next_target`` probabilities, mixed with ``EPS`` of the
    uniform as ``evaluate`` scores them); 1 when there is nothing to score."""
    picked = [(probs, tr) for probs, tr in predictions if len(tr.scored())]
    if not picked:
        return 1.0

    def ll(a: float) -> float:
        return sum(log_likelihood(floored(sharpen(probs, a)), tr) for probs, tr in picked)

    return max(SHARPNESS, key=lambda a: (ll(a), -abs(a - 1.0)))
