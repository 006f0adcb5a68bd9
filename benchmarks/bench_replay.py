"""Replay throughput on an imported Overcooked trial, and the evaluation table on the train split.

    .venv/bin/python benchmarks/bench_replay.py [--params P] [--per-layout N] [--skip-table]

Needs the trials (``xcook data fetch overcooked``); imports the train split into a temporary
folder. Part 1: replay of one ~1,200-tick trial (both players) against the target of 5 s per
trial. Part 2: top-1 accuracy and mean log-likelihood of the next interaction's station kind,
xcook's mind inference beside the five baselines (fitted per layout on the train trials), by layout,
with xcook's ratio to the best baseline. Only train trials are used.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from xcook.evaluation.evaluate import (  # noqa: E402
    all_tracks,
    baseline_predictors,  # noqa: E402
    evaluate,
    load_logs,
)
from xcook.evaluation.replay import MindPredictor, load_aog, replay  # noqa: E402
from xcook.logs.overcooked import fetch  # noqa: E402
from xcook.logs.overcooked.importer import import_overcooked  # noqa: E402
from xcook.logs.schema import read_log  # noqa: E402
from xcook.runtime.params import Params, load_params  # noqa: E402

TARGET_SECONDS = 5.0


def main() -> int:
    ap = argparse.ArgumentParser()
    fitted = Path(__file__).resolve().parent.parent / "params" / "overcooked-2019-train.json"
    ap.add_argument("--params", default=str(fitted) if fitted.is_file() else None,
                    help="inference parameters (default: the committed fit, params/overcooked-2019-train.json)")
    ap.add_argument("--per-layout", type=int, default=0, help="only N train trials per layout in the table (0 = all)")
    ap.add_argument("--skip-table", action="store_true")
    args = ap.parse_args()
    params = load_params(args.params) if args.params else Params()
    where, _ = fetch.fetch()
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        imp = import_overcooked(where / "clean_train_trials.pickle", tmp)
        print(f"import: {len(imp.logs)} train trials, {imp.ticks} rows in {time.perf_counter() - t0:.1f} s")
        log_path = next(p for p in sorted(imp.logs) if "cramped_room" in p.name)
        log = read_log(log_path)
        aog = load_aog(Path(tmp) / "specs" / "cramped_room.xcook")
        print(f"\n== replay throughput: {log_path.name}, {len(log.ticks)} ticks ==")
        print(f"{'player':<8}{'seconds':>10}{'ticks/s':>10}{'target s':>10}{'ratio':>8}")
        for player in ("p0", "p1"):
            t1 = time.perf_counter()
            res = replay(aog, log, player, params)
            sec = time.perf_counter() - t1
            print(f"{player:<8}{sec:>10.2f}{len(res.ticks) / sec:>10.0f}{TARGET_SECONDS:>10.1f}"
                  f"{sec / TARGET_SECONDS:>8.2f}")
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
        mind = MindPredictor(aogs, {Path(lg.path or "?").name: lg for lg in logs}, params)
        t2 = time.perf_counter()
        results = evaluate(tracks, tracks, [*baseline_predictors(), mind])
        print(f"\n== next-interaction prediction on {len(logs)} train trials ({len(tracks)} players), "
              f"{time.perf_counter() - t2:.0f} s; mind replay {mind.ticks / max(mind.seconds, 1e-9):.0f} ticks/s ==")
        preds = list(results)
        layouts = [k for k in results["xcook"] if k != "overall"] + ["overall"]
        for metric in ("top1", "mean_ll"):
            print(f"\n{metric:<22}" + "".join(f"{p:>10}" for p in preds) + f"{'xcook-best':>12}")
            for lay in layouts:
                vals = {p: results[p][lay][metric] for p in preds}
                best = max(v for p, v in vals.items() if p != "xcook")  # type: ignore[type-var]
                diff = vals["xcook"] - best  # type: ignore[operator]
                print(f"{lay:<22}" + "".join(f"{vals[p]:>10.3f}" for p in preds) + f"{diff:>+12.3f}")
        print("\ntop-1 by ticks ahead (overall)")
        bins = list(results["xcook"]["overall"]["by_ahead"])  # type: ignore[arg-type]
        print(f"{'ahead':<10}" + "".join(f"{p:>10}" for p in preds))
        for b in bins:
            row = [results[p]["overall"]["by_ahead"][b] for p in preds]  # type: ignore[index]
            print(f"{b:<10}" + "".join(f"{v:>10.3f}" if v is not None else f"{'-':>10}" for v in row))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
