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


@dataclass
class Score:
    n: int = 0
    correct: int = 0
    ll: float = 0.0
    by_ahead: dict[str, list[int]] = field(default_factory=dict)  # bin -> [correct, n]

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

    def merge(self, other: Score) -> None:
        self.n += other.n
        self.correct += other.correct
        self.ll += other.ll
        for k, (c, n) in other.by_ahead.items():
            cell = self.by_ahead.setdefault(k, [0, 0])
            cell[0] += c
            cell[1] += n

    def summary(self) -> dict[str, object]:
        return {
            "ticks": self.n,
            "top1": self.correct / self.n if self.n else None,
            "mean_ll": self.ll / self.n if self.n else None,
            "by_ahead": {k: (c / n if n else None) for k, (c, n) in self.by_ahead.items()},
            "by_ahead_ticks": {k: n for k, (_c, n) in self.by_ahead.items()},
        }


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
    """A text table: rows are layouts (and overall), columns the predictors."""
    preds = list(results)
    layouts = [lay for lay in next(iter(results.values())) if lay != "overall"] + ["overall"] if results else []
    width = max([len(lay) for lay in layouts] + [8])
    head = f"{metric:<{width}}  " + "  ".join(f"{p:>9}" for p in preds)
    lines = [head, "-" * len(head)]
    for lay in layouts:
        cells = []
        for p in preds:
            v = results[p].get(lay, {}).get(metric)
            cells.append(f"{v:>9.3f}" if isinstance(v, float) else f"{'-':>9}")
        lines.append(f"{lay:<{width}}  " + "  ".join(cells))
    return "\n".join(lines)


def print_progress(name: str, done: int, total: int) -> None:
    w = 24
    f = int(w * done / max(total, 1))
    sys.stderr.write(f"\r{name:<10} [{'#' * f}{'.' * (w - f)}] {done}/{total}")
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


