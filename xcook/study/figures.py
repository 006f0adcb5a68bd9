"""The study's figures, as PNG and SVG bytes (matplotlib, Agg, reproducible output):

* ``completion-times``: time taken to complete each order per condition, the paper's Fig. 7
  (bars: mean and standard error; dots: participants);
* ``explanations-over-time``: the mean cumulative number of explanations per participant over
  the episode, per condition, with each order's mean delivery time marked.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

import numpy as np

from xcook.study.participant import Participant
from xcook.study.results import LABELS, number_of_orders, order_conditions

COLOURS = {"control": "#9e9e9e", "heuristic": "#e6a23c", "mind": "#3a78c2"}
EXTRA = ("#6a9f58", "#b5566b", "#7d62b3", "#4fa3a5")


def _colour(cond: str, i: int) -> str:
    return COLOURS.get(cond, EXTRA[i % len(EXTRA)])


def _finish(plt: object, fig: object, ax: object) -> dict[str, bytes]:
    """The figures' common ending: a legend (when something is labelled), no top/right spines, saved
    as PNG and SVG, closed."""
    if ax.get_legend_handles_labels()[0]:  # type: ignore[attr-defined]
        ax.legend(fontsize=8, frameon=False)  # type: ignore[attr-defined]
    ax.spines[["top", "right"]].set_visible(False)  # type: ignore[attr-defined]
    out = _save(fig)
    plt.close(fig)  # type: ignore[attr-defined]
    return out


def _save(fig: object) -> dict[str, bytes]:
    out = {}
    for fmt in ("png", "svg"):
        buf = io.BytesIO()
        meta = {"Date": None} if fmt == "svg" else {"Software": None}
        fig.savefig(buf, format=fmt, dpi=150, bbox_inches="tight", metadata=meta)  # type: ignore[attr-defined]
        out[fmt] = buf.getvalue()
    return out


def _pyplot():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams["svg.hashsalt"] = "xcook-study"
    return plt


def completion_times(participants: Sequence[Participant]) -> dict[str, bytes]:
    plt = _pyplot()
    conds = order_conditions([p.condition for p in participants])
    orders = max(number_of_orders(participants), 1)
    fig, ax = plt.subplots(figsize=(2.2 + 1.6 * orders, 3.4))
    width = 0.8 / max(len(conds), 1)
    rng = np.random.default_rng(0)
    for i, c in enumerate(conds):
        for k in range(orders):
            vals = np.array([p.order_times[k] for p in participants if p.condition == c and k < len(p.order_times)])
            x = k + (i - (len(conds) - 1) / 2) * width
            if len(vals):
                se = vals.std(ddof=1) / np.sqrt(len(vals)) if len(vals) > 1 else 0.0
                ax.bar(x, vals.mean(), width * 0.9, yerr=se, capsize=3, color=_colour(c, i),
                       label=LABELS.get(c, c) if k == 0 else None, edgecolor="black", linewidth=0.5)
                ax.scatter(x + rng.uniform(-width * 0.25, width * 0.25, len(vals)), vals, s=6, color="black",
                           zorder=3, alpha=0.6, linewidths=0)
    ax.set_xticks(range(orders), [f"order {k + 1}" for k in range(orders)])
    ax.set_ylabel("completion time (s)")
    ax.set_title("Time to complete each order (mean ± SE)", fontsize=10)
    return _finish(plt, fig, ax)


def explanations_over_time(participants: Sequence[Participant]) -> dict[str, bytes]:
    plt = _pyplot()
    conds = order_conditions([p.condition for p in participants])
    horizon = max((p.total_time for p in participants), default=1.0) or 1.0
    grid = np.linspace(0.0, horizon, 400)
    fig, ax = plt.subplots(figsize=(5.6, 3.4))
    for i, c in enumerate(conds):
        ps = [p for p in participants if p.condition == c]
        if not ps:
            continue
        times = np.sort(np.array([e.time for p in ps for e in p.explanations], dtype=float))
        mean_cum = np.searchsorted(times, grid, side="right") / len(ps)
        ax.step(grid, mean_cum, where="post", color=_colour(c, i), label=f"{LABELS.get(c, c)} (n = {len(ps)})")
        for k in range(number_of_orders(ps)):
            ds = [p.delivered[k] for p in ps if k < len(p.delivered)]
            if ds:
                ax.axvline(float(np.mean(ds)), color=_colour(c, i), linestyle=":", linewidth=1)
    ax.set_xlabel("time (s); dotted: mean delivery time of each order")
    ax.set_ylabel("explanations per participant")
    ax.set_title("Explanations over time (cumulative mean)", fontsize=10)
    return _finish(plt, fig, ax)


FIGURES = {"completion-times": completion_times, "explanations-over-time": explanations_over_time}
