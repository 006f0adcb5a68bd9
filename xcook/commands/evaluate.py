"""``xcook evaluate --specs DIR --logs DIR``: predicting real humans' next interaction, beside baselines:
K-fold cross-validation by trial (default), a separate train set, or in-sample (named so)."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable
from pathlib import Path

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.evaluation.baselines import BASELINES, Predictor, Track
from xcook.evaluation.evaluate import (
    all_tracks,
    baseline_predictors,
    check_player,
    check_train,
    cross_validate,
    evaluate,
    load_logs,
    logs_by_key,
    print_progress,
    table,
)
from xcook.evaluation.fit import fit_params
from xcook.evaluation.model import load_model, seen_in_training
from xcook.evaluation.replay import MindPredictor, load_aog, model_predictor
from xcook.logs.match import aog_digest, check_log, with_spec_layout
from xcook.logs.schema import Log
from xcook.runtime.params import Params, load_params


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--specs", required=True, metavar="DIR", help="the specs of the logs' layouts")
    p.add_argument("--logs", required=True, metavar="DIR", help="logs to score")
    how = p.add_mutually_exclusive_group()
    how.add_argument("--folds", type=int, default=5, metavar="K",
                     help="K-fold cross-validation by trial over --logs (default 5)")
    how.add_argument("--train", default=None, metavar="DIR",
                     help="fit on these logs instead and score --logs held out (never test trials)")
    how.add_argument("--in-sample", action="store_true",
                     help="fit on --logs and score them (in-sample; with --model: its tables as they are)")
    p.add_argument("--refit", action="store_true", help="cross-validation: refit the parameters in every fold too")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--model", default=None, metavar="M", help="the mind model (xcook-model/2, from xcook fit)")
    src.add_argument("--params", default=None, metavar="P", help="inference parameters (JSON)")
    p.add_argument("--baselines", default=",".join(BASELINES), help=f"comma-separated subset of {','.join(BASELINES)}")
    p.add_argument("--no-mind", action="store_true", help="baselines only")
    p.add_argument("--player", default=None, help="score only this agent (default: every agent of each log)")
    p.add_argument("--json", action="store_true", help="the results as one JSON document")
    p.add_argument("--report", default=None, metavar="DIR",
                   help="write DIR/index.html (the tables with intervals) and DIR/reliability.png")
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


def load_aogs(specs: Path, logs: list[Log], player: str | None = None) -> dict[str, ir.AoG]:
    """The AoG of each log's layout (one spec per layout); each log is checked against its spec (what
    differs is printed)."""
    aogs: dict[str, ir.AoG] = {}
    spec_of: dict[str, Path] = {}
    compiled: dict[Path, ir.AoG] = {}
    for log in logs:
        lay = log.header.layout_key()
        spec = spec_for(specs, log)
        if spec not in compiled:
            compiled[spec] = load_aog(spec)
        if lay not in aogs:
            spec_of[lay], aogs[lay] = spec, compiled[spec]
        elif compiled[spec] is not aogs[lay] and aog_digest(compiled[spec]) != aog_digest(aogs[lay]):
            raise XcookError(f"{log.path}: its spec {spec} and {spec_of[lay]} (of the logs before it) are two "
                             f"different specs of one layout {lay!r}; logs are grouped by layout name, so give "
                             "each spec's logs in their own run (or name the layouts apart)", Kind.BAD_LOG)
        for line in check_log(log, aogs[lay], str(spec_of[lay]), player):
            print(line, file=sys.stderr)
    return aogs


def complete_layouts(logs: list[Log], aogs: dict[str, ir.AoG]) -> list[Log]:
    """Each log with its spec's grid and stations where its header has none (``with_spec_layout``)."""
    return [with_spec_layout(log, aogs[log.header.layout_key()]) for log in logs]


def run(args: argparse.Namespace) -> int:
    names = [n for n in args.baselines.split(",") if n]
    bad = [n for n in names if n not in BASELINES]
    if bad:
        print(f"xcook evaluate: error: unknown baseline(s) {', '.join(bad)}", file=sys.stderr)
        return 2
    if args.folds < 2:
        print("xcook evaluate: error: --folds must be at least 2", file=sys.stderr)
        return 2
    if args.refit and (args.train or args.in_sample):
        print("xcook evaluate: error: --refit is for cross-validation", file=sys.stderr)
        return 2
    model = load_model(args.model) if args.model else None
    params = model.params if model else (load_params(args.params) if args.params else Params())
    logs = load_logs(args.logs, strict=args.strict)
    train_logs = load_logs(args.train, strict=args.strict) if args.train else logs
    check_train(train_logs)
    check_player([*logs, *train_logs], args.player)
    aogs = load_aogs(Path(args.specs), [*logs, *train_logs] if args.train else logs, args.player)
    logs = complete_layouts(logs, aogs)
    train_logs = complete_layouts(train_logs, aogs) if args.train else logs
    test: list[Track] = all_tracks(logs, args.player)
    train: list[Track] = all_tracks(train_logs, args.player)
    by_name = logs_by_key([*logs, *train_logs] if args.train else logs)
    as_is = model is not None and args.in_sample
    mind = None
    if not args.no_mind:
        mind = model_predictor(model, aogs, by_name) if model else MindPredictor(aogs, by_name, params)
    progress = print_progress if sys.stderr.isatty() else None
    scored = sorted({tr.layout for tr in test})
    if args.train:
        untrained = [lay for lay in scored if lay not in {tr.layout for tr in train}]
        if untrained:
            print(f"{args.train}: warning: no train log of layout(s) {', '.join(untrained)}: the predictors "
                  "are untrained there (uniform or priors only)", file=sys.stderr)
    if as_is and mind is not None and model is not None:
        untabled = [lay for lay in scored if lay not in model.layouts]
        if untabled:
            print(f"{args.model}: warning: no tables for layout(s) {', '.join(untabled)} (the model has "
                  f"{', '.join(sorted(model.layouts)) or 'none'}); xcook uses its parameters only there",
                  file=sys.stderr)
    if args.train or args.in_sample:
        kind = "held-out" if args.train else "in-sample"
        if model is not None and as_is:
            kind = "in-sample" if any(seen_in_training(model, log) for log in logs) else "held-out"
        results = evaluate(train, test, baseline_predictors(names), progress)
        if mind is not None:
            results.update(evaluate(None if as_is else train, test, [mind], progress))
        folds = None
    else:
        def make() -> list[Predictor]:
            return [*baseline_predictors(names), *([mind] if mind is not None else [])]

        refit = _refitter(aogs, by_name, params) if args.refit else None
        results = cross_validate(test, make, args.folds, refit, progress)
        kind, folds = "cross-validated", args.folds
    what = {"cross-validated": f"{folds}-fold cross-validation by trial (fitted on the other folds"
                               + (", parameters refitted" if args.refit else "") + ")",
            "held-out": f"fitted on {len(train_logs)} other logs" if not as_is else
                        "the model's tables, held out; the baselines IN-SAMPLE (fitted on the logs they score)",
            "in-sample": "IN-SAMPLE: fitted on the logs it scores" if not as_is else
                         "IN-SAMPLE: the model's tables on logs it was fitted on"}[kind]
    if args.report:
        from xcook.evaluation.report import write_evaluation_report

        for f in write_evaluation_report(results, f"{len(test)} tracks of {len(logs)} logs; {what}", args.report):
            print(f"wrote {f}", file=sys.stderr)
    if args.json:
        doc = {"logs": len(logs), "train_logs": len(train_logs), "tracks": len(test), "evaluation": kind,
               "baselines_evaluation": "in-sample" if as_is else kind, "folds": folds, "refit": bool(args.refit),
               "params": params.model_dump(), "results": results}
        if mind is not None:
            doc["mind_ticks_per_second"] = round(mind.ticks / max(mind.seconds, 1e-9), 1)
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{len(test)} tracks of {len(logs)} logs; {what}")
    print(table(results, "top1"))
    print()
    print(table(results, "mean_ll"))
    print()
    print(table(results, "ece"))
    return 0


def _refitter(aogs: dict[str, ir.AoG], logs: dict[str, Log], start: Params) -> Callable[[Predictor, list[Track]], None]:
    """--refit: the mind's parameters fitted on each fold's train tracks (as ``xcook fit`` does)."""
    def refit(pred: Predictor, train: list[Track]) -> None:
        if isinstance(pred, MindPredictor):
            pred.params = fit_params(aogs, logs, train, start, rounds=1).params
    return refit
