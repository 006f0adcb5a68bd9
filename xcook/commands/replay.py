"""``xcook replay SPEC LOG``: the human mind inference over a recorded log."""

from __future__ import annotations

import argparse
import json
import sys

from xcook.commands import args as A
from xcook.diagnostics import Kind, XcookError
from xcook.evaluation.baselines import tracks_of
from xcook.evaluation.model import load_model
from xcook.evaluation.replay import iter_json, load_aog, replay
from xcook.logs.match import check_log, with_spec_layout
from xcook.logs.schema import problems_summary, read_log
from xcook.runtime.params import load_params


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC", help="the spec the log was recorded on")
    p.add_argument("log", metavar="LOG", help="an xcook log (.jsonl)")
    p.add_argument("--policy", choices=["mind", "heuristic", "control"], default=None,
                   help="explanation timing policy whose decisions are reported (default: the log's "
                   "condition, else mind)")
    p.add_argument("--player", default=None, help="which agent of the log is the human to infer")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--model", default=None, metavar="M",
                     help="the mind model (xcook-model/2, from xcook fit): its parameters and this layout's tables")
    src.add_argument("--params", default=None, metavar="P",
                     help="parameters only (JSON; default: those the log's header records, else the defaults)")
    p.add_argument("--report", default=None, metavar="DIR", help="write an HTML report to DIR")
    p.add_argument("--json", action="store_true", help="JSON Lines on stdout: a header, then one record per tick")
    p.add_argument("--strict", action="store_true", help="stop at the first bad log line")
    p.add_argument("--seed", type=A.seed, default=None,
                   help=f"random seed, 0-{A.MAX_SEED} (default: the log's, else 0)")


def run(args: argparse.Namespace) -> int:
    model = load_model(args.model) if args.model else None
    params = model.params if model else (load_params(args.params) if args.params else None)
    log = read_log(args.log, strict=args.strict)
    for line in problems_summary(log):
        print(line, file=sys.stderr)
    aog = load_aog(args.spec)
    for line in check_log(log, aog, args.spec, args.player):
        print(line, file=sys.stderr)
    log = with_spec_layout(log, aog)
    who = args.player or log.header.default_player()
    if not any(who in tk.agents for tk in log.ticks):  # a log that matches its spec but has nothing to replay
        raise XcookError(f"{args.log}: no tick of the log records agent {who!r} ({len(log.ticks)} ticks): "
                         "nothing to replay", Kind.BAD_LOG)
    tables = model.tables(log.header.layout_key()) if model else None
    if model is not None and tables is None:
        print(f"{args.model}: warning: no tables for layout {log.header.layout_key()!r} (the model has "
              f"{', '.join(sorted(model.layouts)) or 'none'}); using its parameters only", file=sys.stderr)
    result = replay(aog, log, args.player, params, seed=args.seed, policy=args.policy, tables=tables)
    if args.report:
        from xcook.evaluation.report import write_report

        track = tracks_of(log, [result.player])[0]
        write_report(result, track, aog, args.report)
    if args.json:
        header = {"record": "header", "format": "xcook-replay/1", "spec": args.spec, "log": args.log,
                  "player": result.player, "policy": result.policy, "kinds": result.kinds,
                  "candidates_from": result.mode, "ticks": len(result.ticks), "skipped_lines": log.skipped,
                  "seconds": round(result.seconds, 3), "params": result.params.model_dump(),
                  "model": args.model}
        out = sys.stdout
        out.write(json.dumps(header) + "\n")
        for rec in iter_json(result):
            out.write(json.dumps({"record": "tick", **rec}) + "\n")
        return 0
    print(f"{args.log}: {len(result.ticks)} ticks of {result.player} replayed in {result.seconds:.2f} s "
          f"({len(result.ticks) / max(result.seconds, 1e-9):.0f} ticks/s); "
          f"{len(result.decisions)} explanation(s) under {result.policy}")
    for d in result.decisions[:20]:
        print(f"  t={d.t:7.2f}  {d.trigger}: {d.text}")
    if args.report:
        print(f"report: {args.report}/index.html")
    return 0
