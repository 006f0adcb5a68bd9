"""``xcook fit --specs DIR --logs DIR -o params.json``: maximum-likelihood inference parameters."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from xcook.commands import args as A
from xcook.commands.evaluate import spec_for
from xcook.evaluation.evaluate import all_tracks, check_train, load_logs
from xcook.evaluation.fit import fit_params, print_progress
from xcook.evaluation.replay import load_aog
from xcook.fileio import emit
from xcook.logs.match import check_log
from xcook.runtime.params import Params, load_params


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("--specs", required=True, metavar="DIR")
    p.add_argument("--logs", required=True, metavar="DIR", help="train logs (test trials are refused)")
    p.add_argument("-o", "--out", default=None, metavar="FILE", help="write the parameters here (default stdout)")
    p.add_argument("--params", default=None, metavar="P", help="start from these parameters")
    p.add_argument("--per-layout", type=A.integer(0), default=0, metavar="N",
                   help="use only the first N logs of each layout (0 = all; faster)")
    p.add_argument("--rounds", type=A.integer(0, 100), default=2, help="coordinate-search rounds (0-100)")
    p.add_argument("--player", default=None)
    p.add_argument("--strict", action="store_true")


def run(args: argparse.Namespace) -> int:
    start = load_params(args.params) if args.params else Params()
    logs = load_logs(args.logs, strict=args.strict)
    check_train(logs)
    if args.per_layout > 0:
        kept, count = [], dict[str | None, int]()
        for log in logs:
            lay = log.header.layout.name
            if count.get(lay, 0) < args.per_layout:
                kept.append(log)
                count[lay] = count.get(lay, 0) + 1
        logs = kept
    aogs, spec_of = {}, {}
    for log in logs:
        lay = log.header.layout.name or "?"
        if lay not in aogs:
            spec_of[lay] = spec_for(Path(args.specs), log)
            aogs[lay] = load_aog(spec_of[lay])
        for line in check_log(log, aogs[lay], str(spec_of[lay]), args.player):  # the log belongs to it
            print(line, file=sys.stderr)
    tracks = all_tracks(logs, args.player)
    by_name = {Path(log.path or "?").name: log for log in logs}
    result = fit_params(aogs, by_name, tracks, start, rounds=args.rounds,
                        progress=print_progress if sys.stderr.isatty() else None)
    emit(json.dumps(result.params.model_dump(), indent=2), args.out)
    fitted = result.params
    if fitted.evidence == "progress":
        what = f"per-layout parameters for {', '.join(sorted(fitted.by_layout)) or 'no layout'}"
    else:
        what = f"T={fitted.temperature:g} switch={fitted.switch_probability:g} window={fitted.window:g} s"
    print(f"fitted on {len(logs)} logs, {result.ticks} ticks, {result.evaluations} evaluations: {what}; "
          f"mean log-likelihood {result.mean_ll:.4f}, top-1 {result.top1:.4f}", file=sys.stderr)
    for note in result.notes:
        print(f"note: {note}", file=sys.stderr)
    return 0
