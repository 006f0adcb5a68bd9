"""Scoring predictions of the human's next interaction against what the human did next.

For every tick of every player with a next effective interaction: top-1 accuracy (the most
probable station kind is the kind of the next interaction), mean log-likelihood of the true kind,
and top-1 accuracy by how far ahead (ticks) the interaction is. By layout and overall (pooled over
ticks). Predictors are fitted on the ``train`` tracks only: by default K-fold cross-validation by trial
(:func:`cross_validate`), or a separate train set, or in-sample (named so); a train log whose
provenance says it is a test trial is refused.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from xcook.diagnostics import Kind, XcookError
from xcook.evaluation.baselines import BASELINES, EPS, Predictor, Track, tracks_of
from xcook.logs.schema import Log, problems_summary, read_log

AHEAD_BINS: tuple[tuple[int, int], ...] = ((0, 0), (1, 2), (3, 5), (6, 10), (11, 20), (21, 40), (41, 10**9))


def bin_name(lo: int, hi: int) -> str:
    return f"{lo}" if lo == hi else (f">{lo - 1}" if hi >= 10**9 else f"{lo}-{hi}")


CAL_BINS = 10  # reliability diagram: equal-width bins of the top-1 probability
BOOTSTRAP = 1000  # resamples of the trials for every interval
LEVEL = 0.95  # the intervals' coverage


@dataclass
class Score:
    """The scores of one predictor on some tracks, with the sums per trial (log) that the bootstrap
    intervals resample: ticks, hits, log-likelihood, and per reliability bin the ticks, the summed
    top-1 probability and the hits."""

    n: int = 0
    correct: int = 0
    ll: float = 0.0
    by_ahead: dict[str, list[int]] = field(default_factory=dict)  # bin -> [correct, n]
    parts: dict[str, np.ndarray] = field(default_factory=dict)  # log -> [n, correct, ll, bins' n, conf, hits]

    def add(self, probs: np.ndarray, track: Track) -> None:
        idx = track.scored()
        if len(idx) == 0:
            return
        ti = track.target_index()
        p = probs[idx]
        hit = (p.argmax(axis=1) == ti) & (ti >= 0)
        pt = np.where(ti >= 0, p[np.arange(len(idx)), np.maximum(ti, 0)], EPS / max(1, p.shape[1]))
        self.n += len(idx)
        self.correct += int(hit.sum())
        self.ll += float(np.log(pt).sum())
        # ticks ahead: the tick numbers' difference (a log may skip tick numbers), not the records'
        ahead = np.array([track.ticks[i + track.ahead[i]] - track.ticks[i] for i in idx])
        for lo, hi in AHEAD_BINS:
            m = (ahead >= lo) & (ahead <= hi)
            cell = self.by_ahead.setdefault(bin_name(lo, hi), [0, 0])
            cell[0] += int(hit[m].sum())
            cell[1] += int(m.sum())
        conf = p.max(axis=1)
        b = np.minimum((conf * CAL_BINS).astype(int), CAL_BINS - 1)
        part = np.concatenate([[len(idx), hit.sum(), np.log(pt).sum()],
                               np.bincount(b, minlength=CAL_BINS), np.bincount(b, conf, CAL_BINS),
                               np.bincount(b, hit.astype(float), CAL_BINS)])
        _accumulate(self.parts, track.log, part)

    def merge(self, other: Score) -> None:
        self.n += other.n
        self.correct += other.correct
        self.ll += other.ll
        for k, (c, n) in other.by_ahead.items():
            cell = self.by_ahead.setdefault(k, [0, 0])
            cell[0] += c
            cell[1] += n
        for log, part in other.parts.items():
            _accumulate(self.parts, log, part)

    def summary(self) -> dict[str, object]:
        """The headline numbers (top-1, mean log-likelihood, expected calibration error), each with
        its bootstrap interval over trials (``*_ci``: ``lo``, ``hi``), the reliability diagram's
        bins (accuracy, mean top-1 probability and ticks per bin) and top-1 by ticks ahead."""
        out: dict[str, object] = {
            "ticks": self.n,
            "top1": self.correct / self.n if self.n else None,
            "mean_ll": self.ll / self.n if self.n else None,
            "by_ahead": {k: (c / n if n else None) for k, (c, n) in self.by_ahead.items()},
            "by_ahead_ticks": {k: n for k, (_c, n) in self.by_ahead.items()},
        }
        if not self.parts:
            return out
        total = np.sum(list(self.parts.values()), axis=0)
        cnt, conf, hits = np.split(total[3:], 3)
        out["ece"] = float(_metrics(total[None, :])[2][0])
        names = [f"{i / CAL_BINS:.1f}-{(i + 1) / CAL_BINS:.1f}" for i in range(CAL_BINS)]
        out["reliability"] = {k: (float(h / c) if c else None) for k, c, h in zip(names, cnt, hits, strict=True)}
        out["reliability_conf"] = {k: (float(f / c) if c else None) for k, c, f in zip(names, cnt, conf, strict=True)}
        out["reliability_ticks"] = {k: int(c) for k, c in zip(names, cnt, strict=True)}
        if len(self.parts) >= 2:  # one trial resampled is itself: no interval
            for name, (lo, hi) in bootstrap(np.stack(list(self.parts.values()))).items():
                out[f"{name}_ci"] = {"lo": lo, "hi": hi}
        return out


def _accumulate(parts: dict[str, np.ndarray], key: str, part: np.ndarray) -> None:
    parts[key] = parts[key] + part if key in parts else part


def _metrics(sums: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """top-1, mean log-likelihood and expected calibration error of rows of summed parts."""
    n = np.maximum(sums[:, 0], 1)
    cnt, conf, hits = np.split(sums[:, 3:], 3, axis=1)
    ece = np.abs(hits - conf).sum(axis=1) / n  # sum over bins of n_b/N |acc_b - conf_b|
    return sums[:, 1] / n, sums[:, 2] / n, ece


def bootstrap(parts: np.ndarray, resamples: int = BOOTSTRAP, level: float = LEVEL,
              seed: int = 0) -> dict[str, tuple[float, float]]:
    """Percentile intervals of top-1, mean log-likelihood and ECE when the trials (rows of summed
    parts) are resampled with replacement, ticks pooled within a resample."""
    rng = np.random.default_rng(seed)
    pick = rng.integers(0, len(parts), size=(resamples, len(parts)))
    sums = parts[pick].sum(axis=1)
    q = [(1 - level) / 2 * 100, (1 + level) / 2 * 100]
    return {name: (float(np.percentile(v, q[0])), float(np.percentile(v, q[1])))
            for name, v in zip(("top1", "mean_ll", "ece"), _metrics(sums), strict=True)}


def load_logs(folder: str | Path, *, strict: bool = False, quiet: bool = False) -> list[Log]:
    """Every ``*.jsonl`` log under ``folder`` (subfolders too, as ``xcook study analyze`` reads them), or
    the one log ``folder`` names."""
    d = Path(folder)
    if not d.exists():
        raise XcookError(f"{folder}: no such folder or log", Kind.IO)
    paths = sorted(d.rglob("*.jsonl")) if d.is_dir() else [d]
    if not paths or not all(p.is_file() for p in paths):
        raise XcookError(f"{folder}: no .jsonl logs", Kind.IO)
    logs = []
    for p in paths:
        log = read_log(p, strict=strict)
        if not quiet:
            for line in problems_summary(log):
                print(line, file=sys.stderr)
        logs.append(log)
    return logs


def check_train(logs: list[Log]) -> None:
    for log in logs:
        src = log.header.source.file or ""
        if "test_trials" in src:
            raise XcookError(f"{log.path}: a test trial ({src}); fit on the train trials only (give --train)",
                             Kind.BAD_VALUE)


def log_key(log: Log) -> str:
    """A log's identity in tracks and predictors (``Track.log``): its path, so that files of one name
    in two folders (``--logs`` and ``--train``) stay apart."""
    return log.path or "?"


def logs_by_key(logs: list[Log]) -> dict[str, Log]:
    return {log_key(log): log for log in logs}


def check_player(logs: list[Log], player: str | None) -> None:
    """Refuse a ``--player`` that is not an agent of every log."""
    for log in logs:
        if player and player not in log.header.agent_names():
            raise XcookError(f"{log.path}: no agent {player!r} (agents: {', '.join(log.header.agent_names())})",
                             Kind.BAD_VALUE)


def all_tracks(logs: list[Log], player: str | None = None) -> list[Track]:
    check_player(logs, player)
    return [tr for log in logs for tr in tracks_of(log, [player] if player else None, name=log_key(log))]


Progress = Callable[[str, int, int], None]


def evaluate(train: list[Track] | None, test: list[Track], predictors: list[Predictor],
             progress: Progress | None = None) -> Results:
    """predictor -> layout (and "overall") -> metrics; each predictor fitted on ``train`` first
    (None: used as it is, e.g. a model's tables)."""
    out: Results = {}
    for pred in predictors:
        if train is not None:
            pred.fit(train)
        per: dict[str, Score] = {}
        for i, tr in enumerate(test):
            per.setdefault(tr.layout, Score()).add(pred.predict(tr), tr)
            if progress:
                progress(pred.name, i + 1, len(test))
        out[pred.name] = _summaries(per)
    return out


Results = dict[str, dict[str, dict[str, object]]]


def folds_by_trial(tracks: list[Track], k: int) -> list[set[str]]:
    """``k`` folds of logs (trials), every layout's logs dealt round-robin in name order, so each
    fold holds about 1/k of each layout; a log's players stay in one fold."""
    by_layout: dict[str, list[str]] = {}
    for tr in tracks:
        logs = by_layout.setdefault(tr.layout, [])
        if tr.log not in logs:
            logs.append(tr.log)
    folds: list[set[str]] = [set() for _ in range(k)]
    i = 0
    for lay in sorted(by_layout):
        for log in sorted(by_layout[lay]):
            folds[i % k].add(log)
            i += 1
    return [f for f in folds if f]


def cross_validate(tracks: list[Track], make: Callable[[], list[Predictor]], k: int = 5,
                   refit: Callable[[Predictor, list[Track]], None] | None = None,
                   progress: Progress | None = None) -> Results:
    """K-fold cross-validation by trial: every predictor fitted on the other folds' tracks (``refit``,
    if given, is called first with them, e.g. to refit the parameters), scored on the fold's."""
    folds = folds_by_trial(tracks, k)
    if len(folds) < 2:
        raise XcookError("cross-validation needs at least 2 logs (give more logs, or --in-sample)", Kind.BAD_VALUE)
    scores: dict[str, dict[str, Score]] = {}
    order: list[str] = []
    for n, fold in enumerate(folds, start=1):
        train = [tr for tr in tracks if tr.log not in fold]
        test = [tr for tr in tracks if tr.log in fold]
        for pred in make():
            if refit is not None:
                refit(pred, train)
            pred.fit(train)
            if pred.name not in scores:
                order.append(pred.name)
            per = scores.setdefault(pred.name, {})
            for tr in test:
                per.setdefault(tr.layout, Score()).add(pred.predict(tr), tr)
            if progress:
                progress(f"fold {n}/{len(folds)}", n, len(folds))
    return {name: _summaries(scores[name]) for name in order}


def _summaries(per: dict[str, Score]) -> dict[str, dict[str, object]]:
    overall = Score()
    for s in per.values():
        overall.merge(s)
    out = {lay: s.summary() for lay, s in sorted(per.items())}
    out["overall"] = overall.summary()
    return out


def baseline_predictors(names: list[str] | None = None) -> list[Predictor]:
    return [BASELINES[n]() for n in (names or list(BASELINES))]


def table(results: dict[str, dict[str, dict[str, object]]], metric: str = "top1") -> str:
    """A text table: rows are layouts (and overall), columns the predictors; each number with its
    bootstrap interval over trials where the results have one."""
    preds = list(results)
    layouts = [lay for lay in next(iter(results.values())) if lay != "overall"] + ["overall"] if results else []
    cells = {(lay, p): _cell(results[p].get(lay, {}), metric) for lay in layouts for p in preds}
    width = max([len(lay) for lay in layouts] + [len(metric)])
    col = max([len(c) for c in cells.values()] + [len(p) for p in preds] + [9])
    head = f"{metric:<{width}}  " + "  ".join(f"{p:>{col}}" for p in preds)
    lines = [head, "-" * len(head)]
    for lay in layouts:
        lines.append(f"{lay:<{width}}  " + "  ".join(f"{cells[(lay, p)]:>{col}}" for p in preds))
    return "\n".join(lines)


def _cell(row: dict[str, object], metric: str) -> str:
    v, ci = row.get(metric), row.get(f"{metric}_ci")
    if not isinstance(v, float):
        return "-"
    if isinstance(ci, dict):
        return f"{v:.3f} [{ci['lo']:.3f}, {ci['hi']:.3f}]"
    return f"{v:.3f}"


def print_progress(name: str, done: int, total: int) -> None:
    w = 24
    f = int(w * done / max(total, 1))
    sys.stderr.write(f"\r{name:<10} [{'#' * f}{'.' * (w - f)}] {done}/{total}")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


