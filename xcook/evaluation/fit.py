"""Fitting the inference parameters to recorded human logs by maximum likelihood.

The objective is the log-likelihood of what each player did next (the station kind of the next
interaction, at every tick) under xcook's mind inference replayed over the logs: the same quantity
``xcook evaluate`` reports. The search is a coordinate search over grids of the window length,
the temperature T and the switching probability (DTW energies do not depend on T or switching and
are cached per window, so the inner sweeps are cheap), repeated until no coordinate improves.
lambda (the weight of explanations already given) only acts on ticks after an explanation; logs
without explanation messages (the Overcooked trials have none) do not identify it, and it is kept
at its current value, which the result says.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.evaluation.baselines import Track
from xcook.evaluation.evaluate import Score
from xcook.evaluation.replay import MindPredictor
from xcook.logs.schema import Log
from xcook.runtime.params import Params

GRIDS: dict[str, tuple[float, ...]] = {
    "window": (0.45, 0.75, 1.5, 2.5, 4.0),
    "temperature": (0.6, 1.0, 2.0, 3.5, 6.0),
    "switch_probability": (0.05, 0.2, 0.4, 0.6, 0.8, 0.9, 0.97),
}


# evidence "progress": fitted per layout (Params.by_layout)
PROGRESS_GRIDS: dict[str, tuple[float, ...]] = {
    "progress_beta": (0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0),
    "facing_likelihood": (1.0, 2.0, 4.0, 8.0, 16.0, 32.0),
    "off_task": (0.0, 0.02, 0.05, 0.1, 0.2, 0.35),
    "blocked_floor": (0.0, 0.1, 0.3, 1.0),
    "redecide_probability": (0.5, 0.8, 0.95, 1.0),
    "switch_probability": (0.0, 0.02, 0.05, 0.1, 0.2, 0.4),
}


@dataclass
class FitResult:
    params: Params
    mean_ll: float
    top1: float
    ticks: int
    evaluations: int
    trace: list[dict[str, float]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    unfitted: list[str] = field(default_factory=list)  # layouts with nothing to fit on (the start's parameters)


def score(mind: MindPredictor, tracks: list[Track]) -> Score:
    s = Score()
    for tr in tracks:
        s.add(mind.predict(tr), tr)
    return s


def fit_params(aogs: dict[str, ir.AoG], logs: dict[str, Log], tracks: list[Track], start: Params | None = None,
               *, rounds: int = 2, progress: Callable[[int, int, str], None] | None = None) -> FitResult:
    params = start or Params()
    if not any(len(tr.scored()) for tr in tracks):
        raise XcookError(f"no tick to fit the parameters on: no player of the {len(tracks)} track(s) has an "
                         "interaction to predict (give logs with interactions, or keep the parameters: --no-search)",
                         Kind.BAD_VALUE)
    if params.evidence == "progress":
        return _fit_per_layout(aogs, logs, tracks, params, rounds=rounds, progress=progress)
    mind = MindPredictor(aogs, logs, params)
    mind.fit(tracks)
    trace: list[dict[str, float]] = []
    seen: dict[tuple[float, float, float], Score] = {}
    budget = rounds * sum(len(g) for g in GRIDS.values())
    done = 0

    def value(p: Params) -> Score:
        nonlocal done
        key = (p.window, p.temperature, p.switch_probability)
        if key not in seen:
            mind.params = p
            seen[key] = score(mind, tracks)
            s = seen[key]
            trace.append({"window": p.window, "temperature": p.temperature,
                          "switch_probability": p.switch_probability,
                          "mean_ll": s.ll / max(s.n, 1), "top1": s.correct / max(s.n, 1)})
        done += 1
        if progress:
            progress(done, budget, f"T={p.temperature:g} sw={p.switch_probability:g} w={p.window:g}")
        return seen[key]

    best = value(params)
    for _ in range(rounds):
        improved = False
        for name, grid in GRIDS.items():
            for v in grid:
                cand = params.model_copy(update={name: v})
                s = value(cand)
                if s.ll > best.ll + 1e-9:
                    best, params, improved = s, cand, True
        if not improved:
            break
    notes = []
    if not any(log.messages for log in logs.values()):
        notes.append(f"lambda kept at {params.explanation_weight:g}: the logs have no explanation messages")
    return FitResult(params=params, mean_ll=best.ll / max(best.n, 1), top1=best.correct / max(best.n, 1),
                     ticks=best.n, evaluations=len(seen), trace=trace, notes=notes)


def _fit_per_layout(aogs: dict[str, ir.AoG], logs: dict[str, Log], tracks: list[Track], params: Params, *,
                    rounds: int, progress: Callable[[int, int, str], None] | None) -> FitResult:
    """Evidence "progress": a coordinate search per layout over ``PROGRESS_GRIDS`` (maximum
    likelihood of the next interactions of that layout's tracks); the result's ``by_layout``."""
    mind = MindPredictor(aogs, logs, params)
    mind.fit(tracks)
    groups: dict[str, list[Track]] = {}
    for tr in tracks:
        groups.setdefault(tr.layout, []).append(tr)
    budget = rounds * len(groups) * sum(len(g) for g in PROGRESS_GRIDS.values())
    done, evaluations = 0, 0
    trace: list[dict[str, float]] = []
    by_layout: dict[str, dict[str, float]] = {}
    total = Score()
    idle: list[str] = []  # layouts with nothing to fit on keep the start's parameters
    for lay, group in sorted(groups.items()):
        if not any(len(tr.scored()) for tr in group):
            idle.append(lay)
            continue
        cur = {k: float(getattr(params.for_layout(lay), k)) for k in PROGRESS_GRIDS}
        seen: dict[tuple[float, ...], Score] = {}

        def value(over: dict[str, float], lay: str = lay, group: list[Track] = group,
                  seen: dict[tuple[float, ...], Score] = seen) -> Score:
            nonlocal done, evaluations
            key = tuple(over[k] for k in PROGRESS_GRIDS)
            if key not in seen:
                mind.params = params.model_copy(update={"by_layout": {**params.by_layout, lay: dict(over)}})
                seen[key] = score(mind, group)
                evaluations += 1
                s = seen[key]
                trace.append({"layout": lay, **over, "mean_ll": s.ll / max(s.n, 1),  # type: ignore[dict-item]
                              "top1": s.correct / max(s.n, 1)})
            done += 1
            if progress:
                progress(done, budget, f"{lay} " + " ".join(f"{k[:8]}={v:g}" for k, v in over.items()))
            return seen[key]

        best = value(cur)
        for _ in range(rounds):
            improved = False
            for name, grid in PROGRESS_GRIDS.items():
                for v in grid:
                    cand = {**cur, name: v}
                    s = value(cand)
                    if s.ll > best.ll + 1e-9:
                        best, cur, improved = s, cand, True
            if not improved:
                break
        by_layout[lay] = cur
        total.merge(best)
    fitted = params.model_copy(update={"by_layout": {**params.by_layout, **by_layout}})
    notes = [f"fitted per layout (by_layout): {', '.join(PROGRESS_GRIDS)}"]
    if idle:
        notes.append(f"not fitted (no interaction to predict), the start's parameters kept: {', '.join(idle)}")
    if not any(log.messages for log in logs.values()):
        notes.append(f"lambda kept at {params.explanation_weight:g}: the logs have no explanation messages")
    return FitResult(params=fitted, mean_ll=total.ll / max(total.n, 1), top1=total.correct / max(total.n, 1),
                     ticks=total.n, evaluations=evaluations, trace=trace, notes=notes, unfitted=idle)


def print_progress(done: int, total: int, what: str) -> None:
    w = 24
    f = int(w * min(done, total) / max(total, 1))
    sys.stderr.write(f"\rfit [{'#' * f}{'.' * (w - f)}] {done}/{total} {what:<32}")
    if done >= total:
        sys.stderr.write("\n")
    sys.stderr.flush()
