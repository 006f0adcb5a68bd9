"""Dynamic time warping between two 2-D trajectories: dtaidistance's C implementation, with a
numpy fallback (used only when the C extension is missing; about 45x slower)."""

from __future__ import annotations

import numpy as np

try:
    from dtaidistance import dtw_cc, innerdistance
    from dtaidistance.dtw import DTWSettings

    # what dtw_ndim.distance_fast hands its C function, computed once (the settings are the same on
    # every call; building them each time cost ten times the distance itself)
    _C_KWARGS = DTWSettings(use_pruning=False, use_ndim=True, inner_dist=innerdistance.default).c_kwargs()
except ImportError:  # pragma: no cover - dtaidistance is a dependency
    dtw_cc = None


def dtw_numpy(a: np.ndarray, b: np.ndarray) -> float:
    """sqrt of the smallest sum of squared point distances over monotone alignments."""
    n, m = len(a), len(b)
    cost = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)
    acc = np.full((n + 1, m + 1), np.inf)
    acc[0, 0] = 0.0
    for i in range(1, n + 1):
        row = cost[i - 1]
        prev = acc[i - 1]
        cur = acc[i]
        for j in range(1, m + 1):
            cur[j] = row[j - 1] + min(prev[j], cur[j - 1], prev[j - 1])
    return float(np.sqrt(acc[n, m]))


def dtw_distance(a: np.ndarray, b: np.ndarray) -> float:
    """DTW distance of two (n, 2) float arrays (same definition as :func:`dtw_numpy`)."""
    if dtw_cc is not None:
        try:
            return float(dtw_cc.distance_ndim(np.ascontiguousarray(a, dtype=float),
                                              np.ascontiguousarray(b, dtype=float), **_C_KWARGS))
        except Exception:  # noqa: BLE001 - the C library is missing on this platform
            return dtw_numpy(a, b)
    return dtw_numpy(a, b)


def dtw_energy(a: np.ndarray, b: np.ndarray) -> float:
    """The DTW distance scaled to cells: divided by sqrt(len(a)), a root-mean-square distance."""
    return dtw_distance(a, b) / float(np.sqrt(max(1, len(a))))
