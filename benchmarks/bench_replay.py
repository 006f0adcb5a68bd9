"""Replay throughput on an imported Overcooked trial, and the cross-validated evaluation table.

    .venv/bin/python benchmarks/bench_replay.py [--model M] [--folds K] [--per-layout N] [--skip-table]

Needs the trials (``xcook data fetch overcooked``); imports the train split into a temporary
folder. Part 1: replay throughput of one ~1,200-tick trial (both players) with the model (target
10,000 ticks/s; wall and CPU time, the CPU figure is the one that does not depend on how busy a
shared machine is), beside the same engine with the paper's window update (DTW of the last window
every tick: the old engine's evidence). Part 2: K-fold cross-validation by trial on the train
trials (the model's tables and the baselines fitted on the other folds; its parameters as given):
top-1, mean log-likelihood and expected calibration error of the next interaction's station kind,
each with its 95% bootstrap interval over trials, xcook beside the baselines and beside ``today``
(the tables as ``xcook-model/1`` counted them: no dish demand, no player habits; the same
parameters, in the same run), by layout, with xcook minus the best baseline. Only train trials are
used.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from xcook.evaluation.evaluate import (  # noqa: E402
    all_tracks,
    baseline_predictors,
    cross_validate,
    load_logs,
    logs_by_key,
    table,
)
from xcook.evaluation.model import load_model  # noqa: E402
from xcook.evaluation.replay import MindPredictor, load_aog, replay  # noqa: E402
from xcook.logs.overcooked import fetch  # noqa: E402
from xcook.logs.overcooked.importer import import_overcooked  # noqa: E402
from xcook.logs.schema import read_log  # noqa: E402

TARGET_TICKS_PER_SECOND = 10_000.0
TODAY_CONTEXT = ("held", "last", "pot", "partner")  # the transition context of xcook-model/1


def main() -> int:
    ap = argparse.ArgumentParser()
    shipped = Path(__file__).resolve().parent.parent / "models" / "overcooked-2019-train.json"
    ap.add_argument("--model", default=str(shipped), help="the mind model (default: models/overcooked-2019-train.json)")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--per-layout", type=int, default=0, help="only N train trials per layout in the table (0 = all)")
    ap.add_argument("--skip-table", action="store_true")
    args = ap.parse_args()
    model = load_model(args.model)
    where, _ = fetch.fetch()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        imp = import_overcooked(where / "clean_train_trials.pickle", tmp)
        print(f"import: {len(imp.logs)} train trials, {imp.ticks} rows in {time.perf_counter() - t0:.1f} s")
        log_path = next(p for p in sorted(imp.logs) if "cramped_room" in p.name)
        log = read_log(log_path)
        aog = load_aog(Path(tmp) / "specs" / "cramped_room.xcook")
        tables = model.tables("cramped_room")
        print(f"\n== replay throughput: {log_path.name}, {len(log.ticks)} ticks ==")
        print(f"{'engine':<28}{'player':<8}{'wall s':>9}{'ticks/s':>10}{'CPU s':>8}{'CPU ticks/s':>12}"
              f"{'target':>9}{'ratio':>7}")
        old = model.params.model_copy(update={"evidence": "window", "by_layout": {}})
        for name, params in ((f"model ({model.params.evidence})", model.params), ("paper's window update", old)):
            for player in ("p0", "p1"):
                t1, c1 = time.perf_counter(), time.process_time()
                res = replay(aog, log, player, params, tables=tables, policy="control")
                sec, cpu = time.perf_counter() - t1, time.process_time() - c1
                rate = len(res.ticks) / sec
                print(f"{name:<28}{player:<8}{sec:>9.2f}{rate:>10.0f}{cpu:>8.2f}{len(res.ticks) / cpu:>12.0f}"
                      f"{TARGET_TICKS_PER_SECOND:>9.0f}{rate / TARGET_TICKS_PER_SECOND:>7.2f}")
        if args.skip_table:
            return 0
        logs = load_logs(Path(tmp) / "logs", quiet=True)
        if args.per_layout:
            seen: dict[str, int] = {}
            keep = []
            for lg in logs:
                lay = lg.header.layout.name or "?"
                if seen.get(lay, 0) < args.per_layout:
                    keep.append(lg)
                    seen[lay] = seen.get(lay, 0) + 1
            logs = keep
        tracks = all_tracks(logs)
        aogs = {lay: load_aog(Path(tmp) / "specs" / f"{lay}.xcook") for lay in {t.layout for t in tracks}}
        by_key = logs_by_key(logs)
        mind = MindPredictor(aogs, by_key, model.params)
        today = MindPredictor(aogs, by_key, model.params, context=list(TODAY_CONTEXT), habits=False,
                              calibrate=False)
        today.name = "today"
        t2 = time.perf_counter()
        results = cross_validate(tracks, lambda: [*baseline_predictors(), today, mind], args.folds)
        print(f"\n== next-interaction prediction, {args.folds}-fold cross-validation by trial on {len(logs)} train "
              f"trials ({len(tracks)} players), {time.perf_counter() - t2:.0f} s; "
              f"mind replay {mind.ticks / max(mind.seconds, 1e-9):.0f} ticks/s; load average "
              f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs ==")
        print("today: the tables of xcook-model/1 (context held, last, pot, partner; no habits, no calibration "
              "step), the same parameters; [lo, hi]: 95% bootstrap intervals over trials")
        for metric in ("top1", "mean_ll", "ece"):
            print()
            print(table(results, metric))
        layouts = [k for k in results["xcook"] if k != "overall"] + ["overall"]
        print(f"\n{'xcook minus the best baseline':<22}{'top1':>10}{'mean_ll':>10}")
        for lay in layouts:
            diffs = [float(results["xcook"][lay][m]) - max(float(results[p][lay][m])  # type: ignore[arg-type]
                                                           for p in results if p not in ("xcook", "today"))
                     for m in ("top1", "mean_ll")]
            print(f"{lay:<22}" + "".join(f"{d:>+10.3f}" for d in diffs))
        print("\ntop-1 by ticks ahead (overall)")
        preds = list(results)
        bins = list(results["xcook"]["overall"]["by_ahead"])  # type: ignore[arg-type]
        print(f"{'ahead':<10}" + "".join(f"{p:>10}" for p in preds))
        for b in bins:
            row = [results[p]["overall"]["by_ahead"][b] for p in preds]  # type: ignore[index]
            print(f"{b:<10}" + "".join(f"{v:>10.3f}" if v is not None else f"{'-':>10}" for v in row))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
