"""The ``--report DIR`` pages of ``xcook replay`` and ``xcook evaluate``.

Replay's: a posterior timeline with the player's actual interactions marked, the explanation
decisions with their parse-graph diffs, and summary figures. Writes ``DIR/index.html`` with the
figures as PNG files beside it (matplotlib, Agg backend) and, for logs with a plan, one parse-graph
diff per explanation (``diff-NN.svg`` when Graphviz is installed, ``.dot`` always).

Evaluate's: the tables of top-1, mean log-likelihood and expected calibration error with their
bootstrap intervals over trials, and the reliability diagram (``reliability.png``: per bin of the
top-1 probability, how often the top-1 kind was right, every predictor; the diagonal is perfect
calibration).
"""

from __future__ import annotations

import html
import io
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from xcook.compiler import ir
from xcook.diagnostics import XcookError
from xcook.evaluation.baselines import Track
from xcook.evaluation.evaluate import CAL_BINS, Results, Score, table
from xcook.evaluation.replay import ReplayResult, next_target_matrix
from xcook.fileio import write_atomic

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def _png(fig: Figure) -> bytes:
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    plt.close(fig)
    return buf.getvalue()


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def timeline_png(result: ReplayResult, track: Track, top: int = 6) -> bytes:
    return _png(timeline_figure(result, track, top))


def timeline_figure(result: ReplayResult, track: Track, top: int = 6) -> Figure:
    """The next-target posterior (a triangle above it at each actual interaction, in the colour of its
    station's kind) and the sub-task posterior (dashed red: explanations)."""
    plt = _pyplot()
    t = np.array([r.t for r in result.ticks])
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(12, 6.5), sharex=True)
    colours = {k: plt.cm.tab10(i % 10) for i, k in enumerate(result.kinds)}
    for k in result.kinds:
        ax1.plot(t, [r.next_target.get(k, 0.0) for r in result.ticks], lw=1.2, label=k, color=colours[k])
    shown = [(t[i], colours.get(station_kind, "k")) for i, _kind, station_kind in track.events if i < len(t)]
    for x, colour in shown:
        ax1.plot([x], [1.04], marker="v", ms=7, color=colour, clip_on=False, linestyle="none")
    ax1.set_ylim(0, 1.08)
    ax1.set_ylabel("P(next interaction's station)")
    marks = "triangles: actual interactions" if shown else "the log records no interactions"
    ax1.set_title(f"{track.log} - player {result.player}: next-target posterior ({marks})")
    ax1.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    labels: dict[str, float] = {}
    for r in result.ticks:
        for lab, p in r.posterior.items():
            labels[lab] = labels.get(lab, 0.0) + p
    for lab in sorted(labels, key=lambda x: -labels[x])[:top]:
        ax2.plot(t, [r.posterior.get(lab, 0.0) for r in result.ticks], lw=1.0, label=lab[:48])
    for d in result.decisions:
        ax2.axvline(d.t, color="red", lw=0.8, ls="--")
    ax2.set_ylim(0, 1.02)
    ax2.set_ylabel("P(sub-task)")
    ax2.set_xlabel("time (s)  -  dashed red: explanations")
    ax2.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    return fig


def summary_png(score: Score) -> bytes:
    return _png(summary_figure(score))


def summary_figure(score: Score) -> Figure:
    """Next-target top-1 accuracy per how-far-ahead bin (the number of scored ticks above each bar)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6, 3))
    bins = [b for b, (_c, n) in score.by_ahead.items() if n]
    vals = [score.by_ahead[b][0] / score.by_ahead[b][1] for b in bins]
    bars = ax.bar(bins, vals, color="#1f6fd1")
    for bar, b in zip(bars, bins, strict=True):
        ax.annotate(f"n={score.by_ahead[b][1]}", (bar.get_x() + bar.get_width() / 2, bar.get_height()),
                    ha="center", va="bottom", fontsize=8)
    if not bins:
        ax.text(0.5, 0.5, "no interactions to score: the log records none", ha="center", va="center",
                transform=ax.transAxes)
    ax.set_ylim(0, 1.1)
    ax.set_xlabel("ticks until the interaction")
    ax.set_ylabel("top-1 accuracy")
    ax.set_title("next-target accuracy by how far ahead")
    return fig


def write_report(result: ReplayResult, track: Track, aog: ir.AoG, directory: str | Path) -> list[str]:
    out = Path(directory)
    files = []
    write_atomic(out / "timeline.png", timeline_png(result, track))
    files.append(str(out / "timeline.png"))
    score = Score()  # scored as `xcook evaluate` scores it (mixed with EPS of the uniform: no log 0)
    score.add(next_target_matrix(result, track), track)
    write_atomic(out / "summary.png", summary_png(score))
    files.append(str(out / "summary.png"))
    rows = []
    for i, d in enumerate(result.decisions, start=1):
        picture = ""
        if d.pg_robot:
            from xcook.render.diff import parse_graph_diff_dot
            from xcook.render.dot import write_picture

            dot = parse_graph_diff_dot(aog, set(d.pg_robot), set(d.pg_human))
            write_atomic(out / f"diff-{i:02d}.dot", dot)
            files.append(str(out / f"diff-{i:02d}.dot"))
            try:
                write_picture(dot, str(out / f"diff-{i:02d}.svg"))
                files.append(str(out / f"diff-{i:02d}.svg"))
                picture = f'<img src="diff-{i:02d}.svg" style="max-width:100%">'
            except XcookError:
                picture = f'<a href="diff-{i:02d}.dot">diff-{i:02d}.dot</a>'
        rows.append(f"<tr><td>{d.t:.2f}</td><td>{html.escape(d.trigger)}</td><td>{html.escape(d.text)}</td>"
                    f"<td>{html.escape(str(d.expected))}</td><td>{html.escape(str(d.inferred))}</td>"
                    f"<td>{picture}</td></tr>")
    s = score.summary()
    top1 = s["top1"]
    ll = s["mean_ll"]
    stats = (f"{len(result.ticks)} ticks, {len(track.events)} interactions, replayed in {result.seconds:.2f} s; "
             f"next-target top-1 {top1:.3f}, mean log-likelihood {ll:.3f}" if isinstance(top1, float)
             and isinstance(ll, float) else f"{len(result.ticks)} ticks")
    table = ("<table border=1 cellpadding=4><tr><th>t (s)</th><th>trigger</th><th>text</th><th>expected</th>"
             "<th>inferred</th><th>parse-graph diff</th></tr>" + "".join(rows) + "</table>"
             if rows else f"<p>No explanations under the <b>{html.escape(result.policy)}</b> policy.</p>")
    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>xcook replay: {html.escape(track.log)}</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:1400px}}</style></head><body>
<h1>Replay of {html.escape(track.log)} (player {html.escape(result.player)}, policy {html.escape(result.policy)})</h1>
<p>{html.escape(stats)}. Candidates from {html.escape(result.mode)}.</p>
<h2>Posterior timeline</h2><img src="timeline.png" style="max-width:100%">
<h2>Explanations</h2>{table}
<h2>Summary</h2><img src="summary.png">
</body></html>
"""
    write_atomic(out / "index.html", page)
    files.append(str(out / "index.html"))
    return files


def reliability_figure(results: Results, layout: str = "overall") -> Figure:
    """The reliability diagram of every predictor on ``layout``: accuracy against the mean top-1
    probability per bin (markers sized by the bin's ticks), with the ECE in the legend."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    ax.plot([0, 1], [0, 1], color="0.6", lw=1, ls="--", label="perfectly calibrated")
    for name, per in results.items():
        row = per.get(layout, {})
        acc, conf, ticks = row.get("reliability"), row.get("reliability_conf"), row.get("reliability_ticks")
        if not (isinstance(acc, dict) and isinstance(conf, dict) and isinstance(ticks, dict)):
            continue
        keys = [k for k in acc if acc[k] is not None]
        total = max(sum(ticks.values()), 1)
        xs, ys = [conf[k] for k in keys], [acc[k] for k in keys]
        line = ax.plot(xs, ys, lw=1.2, label=f"{name} (ECE {row.get('ece', 0.0):.3f})")[0]
        ax.scatter(xs, ys, s=[8 + 400 * ticks[k] / total for k in keys], color=line.get_color(), alpha=0.7)
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_xlabel("predicted probability of the top-1 kind (bin mean)")
    ax.set_ylabel("how often the top-1 kind was right")
    ax.set_title(f"reliability, {layout} (marker area: share of the ticks)")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def write_evaluation_report(results: Results, what: str, directory: str | Path) -> list[str]:
    """``DIR/index.html`` (the tables with their intervals) and ``DIR/reliability.png``."""
    out = Path(directory)
    write_atomic(out / "reliability.png", _png(reliability_figure(results)))
    tables = "".join(f"<h2>{html.escape(title)}</h2><pre>{html.escape(table(results, metric))}</pre>"
                     for metric, title in (("top1", "Top-1 accuracy"), ("mean_ll", "Mean log-likelihood"),
                                           ("ece", "Expected calibration error")))
    page = f"""<!doctype html>
<html><head><meta charset="utf-8"><title>xcook evaluate</title>
<style>body{{font-family:sans-serif;margin:2em;max-width:1400px}}</style></head><body>
<h1>Predicting the next interaction's station kind</h1>
<p>{html.escape(what)}. In brackets: 95% bootstrap intervals, the trials resampled with replacement.
Expected calibration error: over {CAL_BINS} equal bins of the top-1 probability, the ticks' share times the
gap between the bin's accuracy and its mean top-1 probability.</p>
{tables}
<h2>Reliability diagram (overall)</h2><img src="reliability.png">
</body></html>
"""
    write_atomic(out / "index.html", page)
    return [str(out / "reliability.png"), str(out / "index.html")]
