"""``xcook serve SPEC --port P --db study.sqlite [--admin-token T] [--model M]``: the online user study
(the collaborative cooking game in the browser); see docs/server.md."""

from __future__ import annotations

import argparse
import secrets
import sys

from xcook.commands import args as A
from xcook.compiler.pipeline import compile_paths
from xcook.diagnostics import Kind, XcookError
from xcook.runtime.explain import CONDITIONS


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="+", metavar="SPEC", help="the spec to play (a spec, or an HDDL domain and problem)")
    p.add_argument("--port", type=A.integer(1, 65535), default=8000, help="TCP port (default 8000)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1; 0.0.0.0: all)")
    p.add_argument("--db", required=True, metavar="FILE", help="the study database (SQLite; created if missing)")
    p.add_argument("--admin-token", metavar="T", help="the admin token (default: a random one, printed)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--model", metavar="M", help="a mind model (xcook-model/1, from xcook fit)")
    src.add_argument("--params", metavar="JSON", help="runtime parameters (see docs/runtime.md)")
    p.add_argument("--conditions", default=",".join(CONDITIONS),
                   help=f"conditions to assign, comma-separated (default {','.join(CONDITIONS)})")
    p.add_argument("--tries", type=A.integer(0, 100), default=3,
                   help="training tries (default 3; 0: no training, the main task follows the instructions)")
    p.add_argument("--training-time", type=A.seconds, default=60.0, help="seconds per training try (default 60)")
    p.add_argument("--speed", type=float, default=1.0, metavar="X",
                   help="game seconds per wall second (default 1: real time; faster for tests and demos)")


def run(args: argparse.Namespace) -> int:
    import uvicorn

    from xcook.server.app import Study, create_app
    from xcook.server.db import Store
    from xcook.server.game import Game

    compiled = compile_paths(args.spec)
    for w in compiled.warnings:
        print(w.render(), file=sys.stderr)
    from xcook.evaluation.model import runtime_params

    params = runtime_params(args.model, args.params, compiled.aog.name)
    conditions = tuple(c.strip() for c in args.conditions.split(",") if c.strip())
    bad = [c for c in conditions if c not in CONDITIONS]
    if bad or not conditions:
        raise XcookError(f"--conditions: unknown condition(s) {', '.join(bad) or '(none given)'}; "
                         f"known: {', '.join(CONDITIONS)}", Kind.BAD_VALUE)
    if not 0.1 <= args.speed <= 100:
        raise XcookError(f"--speed: {args.speed:g} is outside 0.1-100", Kind.BAD_VALUE)
    for kind in ("main", "training") if args.tries else ("main",):  # the spec can be played
        Game(compiled.aog, args.spec[0], kind, conditions[0], 0, params, "-", training_time=args.training_time)
    token = args.admin_token or secrets.token_urlsafe(24)
    if not args.admin_token:
        print(f"admin token: {token}", file=sys.stderr)
    store = Store(args.db)
    study = Study(compiled.aog, args.spec[0], store, token, params=params, conditions=conditions,
                  tries=args.tries, training_time=args.training_time, speed=args.speed)
    for note in study.recover():
        print(note, file=sys.stderr)
    print(f"serving {args.spec[0]} on http://{args.host}:{args.port}/ (database {args.db})", file=sys.stderr)
    try:
        uvicorn.run(create_app(study), host=args.host, port=args.port, log_level="warning", ws_max_size=4096)
    finally:
        store.close()
    return 0
