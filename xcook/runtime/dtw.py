"""Dynamic time warping between two 2-D trajectories: dtaidistance's C implementation. Without it
(dtaidistance installed without its compiled library) inference would be about 45x slower, so the
first distance asked for is an error that says how to repair the installation, not a silent
fallback. :func:`dtw_numpy` is the definition, for tests and the benchmark."""

from __future__ import annotations

from typing import Any

import numpy as np

from xcook.diagnostics import Kind, XcookError

MISSING = ("dtaidistance's compiled C library is missing ({why}): xcook's DTW inference needs it (the pure-Python "
           "DTW would be about 45x slower). Reinstall it: `make setup`, or `pip install --force-reinstall "
           "dtaidistance` with a C compiler present")


def _c_library() -> tuple[Any, dict[str, Any]] | str:
    """dtaidistance's C module and the settings dtw_ndim.distance_fast hands it, computed once (the
    settings are the same on every call; building them each time cost ten times the distance itself);
    or why it cannot be used."""
    try:
        from dtaidistance import dtw_cc, innerdistance
        from dtaidistance.dtw import DTWSettings

        kwargs = DTWSettings(use_pruning=False, use_ndim=True, inner_dist=innerdistance.default).c_kwargs()
        probe = np.zeros((2, 2))
        dtw_cc.distance_ndim(probe, probe, **kwargs)
    except Exception as err:  # noqa: BLE001 - any failure to load or call the C code says the same
        return f"{type(err).__name__}: {err}"[:200]
    return dtw_cc, kwargs


_C = _c_library()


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
    if isinstance(_C, str):
        raise XcookError(MISSING.format(why=_C), Kind.IO)
    module, kwargs = _C
    return float(module.distance_ndim(np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float),
                                      **kwargs))


def dtw_energy(a: np.ndarray, b: np.ndarray) -> float:
    """The DTW distance scaled to cells: divided by sqrt(len(a)), a root-mean-square distance."""
    return dtw_distance(a, b) / float(np.sqrt(max(1, len(a))))
