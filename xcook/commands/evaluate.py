"""``xcook evaluate --specs DIR --logs DIR``: predicting real humans' next interaction, beside baselines."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from xcook.diagnostics import Kind, XcookError
from xcook.evaluation.baselines import BASELINES, Track
from xcook.evaluation.evaluate import (
    all_tracks,
    baseline_predictors,
    check_train,
    evaluate,
    load_logs,
    print_progress,
    table,
)
from xcook.evaluation.replay import MindPredictor, load_aog
from xcook.logs.match import check_log
from xcook.logs.schema import Log
from xcook.runtime.params import Params, load_params


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--specs", required=True, metavar="DIR", help="the specs of the logs' layouts")
    p.add_argument("--logs", required=True, metavar="DIR", help="logs to score")
    p.add_argument("--train", default=None, metavar="DIR",
                   help="logs to fit the baselines and the AoG branch weights on (default: --logs; never test trials)")
    p.add_argument("--params", default=None, metavar="P", help="inference parameters (JSON, from xcook fit)")
    p.add_argument("--baselines", default=",".join(BASELINES), help=f"comma-separated subset of {','.join(BASELINES)}")
    p.add_argument("--no-mind", action="store_true", help="baselines only")
    p.add_argument("--player", default=None, help="score only this agent (default: every agent of each log)")
    p.add_argument("--json", action="store_true", help="the results as one JSON document")
    p.add_argument("--strict", action="store_true", help="stop at the first bad log line")


def spec_for(specs: Path, log: Log) -> Path:
    if not specs.is_dir():
        raise XcookError(f"{specs}: --specs names no directory", Kind.IO)
    layouts = [log.header.layout.name, log.header.source.layout]
    names = [Path(n).name for n in [log.header.spec, *(f"{x}.xcook" for x in layouts if x)] if n]
    names = list(dict.fromkeys(names))  # each once, in order
    for n in names:
        if (specs / n).is_file():
            return specs / n
    looked = f"looked for {', '.join(names)}" if names else "its header names no spec and no layout"
    raise XcookError(f"{log.path}: no spec for it in {specs} ({looked})", Kind.IO)


def run(args: argparse.Namespace) -> int:
    params = load_params(args.params) if args.params else Params()
    names = [n for n in args.baselines.split(",") if n]
    bad = [n for n in names if n not in BASELINES]
    if bad:
        print(f"xcook evaluate: error: unknown baseline(s) {', '.join(bad)}", file=sys.stderr)
        return 2
    logs = load_logs(args.logs, strict=args.strict)
    train_logs = load_logs(args.train, strict=args.strict) if args.train else logs
    check_train(train_logs)
    test: list[Track] = all_tracks(logs, args.player)
    train: list[Track] = all_tracks(train_logs, args.player)
    predictors = baseline_predictors(names)
    mind = None
    if not args.no_mind:
        specs = Path(args.specs)
        aogs, spec_of = {}, {}
        for log in [*logs, *train_logs]:
            lay = log.header.layout.name or "?"
            if lay not in aogs:
                spec_of[lay] = spec_for(specs, log)
                aogs[lay] = load_aog(spec_of[lay])
            for line in check_log(log, aogs[lay], str(spec_of[lay]), args.player):  # the log belongs to it
                print(line, file=sys.stderr)
        by_name = {Path(log.path or "?").name: log for log in [*train_logs, *logs]}
        mind = MindPredictor(aogs, by_name, params)
        predictors.append(mind)
    progress = print_progress if sys.stderr.isatty() else None
    results = evaluate(train, test, predictors, progress)
    if args.json:
        doc = {"logs": len(logs), "train_logs": len(train_logs), "tracks": len(test),
               "params": params.model_dump(), "results": results}
        if mind is not None:
            doc["mind_ticks_per_second"] = round(mind.ticks / max(mind.seconds, 1e-9), 1)
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{len(test)} tracks of {len(logs)} logs; baselines fitted on {len(train_logs)} logs")
    print(table(results, "top1"))
    print()
    print(table(results, "mean_ll"))
    return 0
