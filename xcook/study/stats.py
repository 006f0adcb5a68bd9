"""The study's statistics: per measure, the groups' means and SDs, a one-way ANOVA
(``scipy.stats.f_oneway``) and Tukey's HSD for every pair of conditions (``scipy.stats.tukey_hsd``).

Values that are undefined (a group with fewer than two participants, no variance at all) are
``None`` with a ``note`` saying why, never NaN, so ``stats.json`` is strict JSON.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from itertools import combinations

import numpy as np
from scipy import stats as sps


def _num(x: float) -> float | None:
    x = float(x)
    return float(f"{x:.10g}") if math.isfinite(x) else None


def describe(values: Sequence[float]) -> dict[str, float | int | None]:
    """n, mean, SD (n - 1 in the denominator), standard error, min and max."""
    a = np.asarray(values, dtype=float)
    n = len(a)
    sd = float(a.std(ddof=1)) if n >= 2 else float("nan")
    return {"n": n, "mean": _num(a.mean()) if n else None, "sd": _num(sd),
            "se": _num(sd / math.sqrt(n)) if n >= 2 else None,
            "min": _num(a.min()) if n else None, "max": _num(a.max()) if n else None}


def anova(groups: Sequence[Sequence[float]]) -> dict[str, object]:
    """One-way ANOVA over the non-empty groups: F, its degrees of freedom, p."""
    gs = [np.asarray(g, dtype=float) for g in groups if len(g)]
    k, n = len(gs), sum(len(g) for g in gs)
    out: dict[str, object] = {"F": None, "df_between": k - 1, "df_within": n - k, "p": None}
    if k < 2 or n - k < 1:
        out["note"] = "needs at least two conditions with participants and more participants than conditions"
        return out
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = sps.f_oneway(*gs)
    out["F"], out["p"] = _num(r.statistic), _num(r.pvalue)
    if out["F"] is None:
        same = len({float(x) for g in gs for x in g}) == 1
        out["note"] = ("every participant has the same value" if same else
                       "no variance within the conditions (each participant of a condition has the same value)")
    return out


def tukey(names: Sequence[str], groups: Sequence[Sequence[float]], confidence: float = 0.95) -> list[dict[str, object]]:
    """Tukey's HSD for every pair (a, b), in the order of ``names``: ``diff`` = mean(a) - mean(b),
    its p and confidence interval. Empty when a group has fewer than two participants."""
    kept = [(nm, np.asarray(g, dtype=float)) for nm, g in zip(names, groups, strict=True) if len(g)]
    if len(kept) < 2 or any(len(g) < 2 for _, g in kept):
        return []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = sps.tukey_hsd(*[g for _, g in kept])
        ci = r.confidence_interval(confidence)
    out: list[dict[str, object]] = []
    for i, j in combinations(range(len(kept)), 2):
        out.append({"a": kept[i][0], "b": kept[j][0], "diff": _num(r.statistic[i, j]), "p": _num(r.pvalue[i, j]),
                    "ci_low": _num(ci.low[i, j]), "ci_high": _num(ci.high[i, j])})
    return out


def compare(groups: Mapping[str, Sequence[float]]) -> dict[str, object]:
    """Everything ``stats.json`` holds for one measure, for groups in the given order."""
    names = list(groups)
    values = [list(groups[nm]) for nm in names]
    out: dict[str, object] = {"groups": {nm: describe(v) for nm, v in zip(names, values, strict=True)},
                              "anova": anova(values), "tukey": tukey(names, values)}
    if not out["tukey"] and sum(1 for v in values if v) >= 2:
        out["tukey_note"] = "Tukey HSD needs at least two participants in every condition"
    return out


def fmt_p(p: float | None) -> str:
    """APA style: ``p = .044``, ``p < .001``; ``p = n/a`` when undefined."""
    if p is None:
        return "p = n/a"
    if p < 0.001:
        return "p < .001"
    return "p = " + f"{p:.3f}".removeprefix("0")
