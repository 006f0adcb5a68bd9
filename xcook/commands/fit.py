"""``xcook fit --specs DIR --logs DIR -o model.json``: fit the mind model (``xcook-model/2``) on train logs."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from xcook.commands import args as A
from xcook.commands.evaluate import complete_layouts, load_aogs
from xcook.diagnostics import located_at
from xcook.evaluation.evaluate import (
    all_tracks,
    baseline_predictors,
    check_player,
    check_train,
    cross_validate,
    load_logs,
    logs_by_key,
)
from xcook.evaluation.fit import fit_params, print_progress
from xcook.evaluation.model import Model, Scores, save_model, training_log
from xcook.evaluation.replay import MindPredictor
from xcook.runtime.params import Params, load_params


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--specs", required=True, metavar="DIR", help="the specs of the logs' layouts")
    p.add_argument("--logs", required=True, metavar="DIR", help="train logs (test trials are refused)")
    p.add_argument("-o", "--out", required=True, metavar="FILE", help="write the model (xcook-model/2 JSON) here")
    p.add_argument("--params", default=None, metavar="P", help="start the parameter search from these parameters")
    p.add_argument("--no-search", action="store_true", help="keep --params as they are; fit the tables only")
    p.add_argument("--folds", type=A.integer(0, 100), default=5, metavar="K",
                   help="cross-validate the fitted model by trial with K folds (tables refitted per fold; 0 = no)")
    p.add_argument("--per-layout", type=A.integer(0), default=0, metavar="N",
                   help="use only the first N logs of each layout (0 = all; faster)")
    p.add_argument("--rounds", type=A.integer(0, 100), default=2,
                   help="coordinate-search rounds, 0-100 (default 2)")
    p.add_argument("--player", default=None, help="fit on this agent only (default: every agent of each log)")
    p.add_argument("--strict", action="store_true", help="stop at the first bad log line")


def run(args: argparse.Namespace) -> int:
    if args.folds == 1 or args.folds < 0:
        print("xcook fit: error: --folds must be 0 or at least 2", file=sys.stderr)
        return 2
    start = load_params(args.params) if args.params else Params()
    logs = load_logs(args.logs, strict=args.strict)
    check_train(logs)
    if args.per_layout > 0:
        kept, count = [], dict[str | None, int]()
        for log in logs:
            lay = log.header.layout_key()
            if count.get(lay, 0) < args.per_layout:
                kept.append(log)
                count[lay] = count.get(lay, 0) + 1
        logs = kept
    check_player(logs, args.player)
    aogs = load_aogs(Path(args.specs), logs, args.player)
    logs = complete_layouts(logs, aogs)
    tracks = all_tracks(logs, args.player)
    by_name = logs_by_key(logs)
    progress = print_progress if sys.stderr.isatty() else None
    notes: list[str] = []
    if args.no_search:
        params = start
    else:
        with located_at(args.logs):
            result = fit_params(aogs, by_name, tracks, start, rounds=args.rounds, progress=progress)
        params, notes = result.params, result.notes
        print(f"parameters: {result.evaluations} evaluations on {result.ticks} ticks, in-sample mean "
              f"log-likelihood {result.mean_ll:.4f}, top-1 {result.top1:.4f}", file=sys.stderr)
        if result.unfitted:
            print(f"{args.logs}: warning: not fitted (no interaction to predict), the start's parameters kept: "
                  f"{', '.join(result.unfitted)}", file=sys.stderr)
    mind = MindPredictor(aogs, by_name, params)
    mind.fit(tracks)
    scores = None
    if args.folds >= 2:
        cv = MindPredictor(aogs, by_name, params)
        results = cross_validate(tracks, lambda: [*baseline_predictors(["markov", "product"]), cv], args.folds)
        scores = Scores(kind="cross-validated", folds=args.folds, refit=False, results=results)
        notes.append(f"scores: {args.folds}-fold cross-validation by trial, the tables and baselines fitted on "
                     "the other folds, the parameters fitted once on all these logs")
        overall = results["xcook"]["overall"]
        if overall["ticks"]:
            print(f"cross-validated ({args.folds} folds): top-1 {overall['top1']:.4f}, mean log-likelihood "
                  f"{overall['mean_ll']:.4f}", file=sys.stderr)
        else:
            print(f"cross-validated ({args.folds} folds): no tick to score (no player interacts)", file=sys.stderr)
    training = [training_log(log) for log in logs if log.path]
    model = Model(params=params, layouts=mind.tables, training=training, scores=scores, notes=notes)
    save_model(model, args.out)
    print(f"model: {args.out} ({len(mind.tables)} layouts, {len(training)} training logs)", file=sys.stderr)
    return 0
