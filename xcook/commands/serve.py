"""``xcook serve SPEC --port P --db study.sqlite [--study study.yaml] [--admin-token T] [--model M]
[--workers K]``: the online user study (the collaborative cooking game in the browser); see docs/server.md."""

from __future__ import annotations

import argparse
import secrets
import socket
import sys

from xcook.commands import args as A
from xcook.compiler.pipeline import compile_paths
from xcook.diagnostics import Diagnostic, Kind, Span, XcookError
from xcook.runtime.explain import CONDITIONS
from xcook.runtime.replanning import BUDGET


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="+", metavar="SPEC", help="the spec to play (a spec, or an HDDL domain and problem)")
    p.add_argument("--port", type=A.integer(1, 65535), default=8000, help="TCP port (default 8000)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1; 0.0.0.0: all)")
    p.add_argument("--db", required=True, metavar="FILE", help="the study database (SQLite; created if missing)")
    p.add_argument("--admin-token", metavar="T", help="the admin token (default: a random one, printed)")
    p.add_argument("--study", metavar="FILE", help="the study file (YAML: consent, conditions, quiz, survey, checks, "
                   "platform codes; see studies/example.yaml); default: the built-in protocol")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--model", metavar="M", help="a mind model (xcook-model/2, from xcook fit)")
    src.add_argument("--params", metavar="JSON", help="runtime parameters (see docs/runtime.md)")
    p.add_argument("--conditions", type=_conditions,
                   help="conditions to assign, comma-separated (default: the study file's, else "
                   f"{','.join(CONDITIONS)})")
    p.add_argument("--tries", type=A.integer(0, 100),
                   help="training tries (default: the study file's, else 3; 0: no training, the main task follows "
                   "the instructions)")
    p.add_argument("--training-time", type=A.seconds,
                   help="seconds per training try (default: the study file's, else 60)")
    p.add_argument("--speed", type=_speed, default=1.0, metavar="X",
                   help=f"game seconds per wall second, in [{MIN_SPEED:g}, {MAX_SPEED:g}] (default 1: real time; "
                   "faster for tests and demos)")
    p.add_argument("--replan-budget", type=_budget, default=BUDGET, metavar="S",
                   help=f"seconds a replan may take during a game (default {BUDGET:g}: the best plan found by then, "
                   "improved in the background; 0: exact replans, which may hold a game up)")
    p.add_argument("--workers", type=A.integer(0, 64), default=0, metavar="K",
                   help="processes computing the games' ticks (default 0: threads of the server's process; "
                   "K: K worker processes, to use K cores; the database stays in the server's process)")


MIN_SPEED, MAX_SPEED = 0.1, 100.0


def _speed(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, not {text[:40]!r}") from None
    if not MIN_SPEED <= value <= MAX_SPEED:  # NaN too
        raise argparse.ArgumentTypeError(f"must be in [{MIN_SPEED:g}, {MAX_SPEED:g}], not {text[:40]}")
    return value


def _budget(text: str) -> float | None:
    """A replan budget in seconds; 0 for none (exact replans)."""
    if text.strip() in ("0", "0.0"):
        return None
    return A.seconds(text)


def _conditions(text: str) -> tuple[str, ...]:
    names = tuple(c.strip() for c in text.split(",") if c.strip())
    bad = [c for c in names if c not in CONDITIONS]
    if bad or not names or len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"expected distinct names among {', '.join(CONDITIONS)}, not {text[:80]!r}")
    return names


def _listen(host: str, port: int) -> socket.socket:
    """The server's socket, bound before anything says it serves (a port in use is an error, exit 1)."""
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)  # as uvicorn does
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        sock.bind((host, port))
        sock.listen(2048)
    except OSError as err:
        sock.close()
        raise XcookError(Diagnostic(Kind.IO, f"cannot listen there (--host, --port): {err.strerror or err}",
                                    Span(f"{host}:{port}", 0, 0))) from None
    return sock


def run(args: argparse.Namespace) -> int:
    import uvicorn

    from xcook.server.app import Study, create_app
    from xcook.server.db import Store
    from xcook.server.game import Game

    compiled = compile_paths(args.spec)
    for w in compiled.warnings:
        print(w.render(), file=sys.stderr)
    from xcook.evaluation.model import runtime_params
    from xcook.server.studyfile import DEFAULT_STUDY, read_study

    file = read_study(args.study) if args.study else DEFAULT_STUDY
    params = runtime_params(args.model, args.params, compiled.aog.name)
    if file.time_limit is not None:
        params = params.model_copy(update={"max_time": file.time_limit})
    conditions: tuple[str, ...] = args.conditions or tuple(file.conditions)
    tries: int = file.tries if args.tries is None else args.tries
    training_time: float = file.training_time if args.training_time is None else args.training_time
    for kind in ("main", "training") if tries else ("main",):  # the spec can be played
        Game(compiled.aog, args.spec[0], kind, conditions[0], 0, params, "-", training_time=training_time)
    sock = _listen(args.host, args.port)
    try:
        store = Store(args.db)
        try:
            study = Study(compiled.aog, args.spec[0], store, args.admin_token or secrets.token_urlsafe(24),
                          params=params, conditions=conditions, tries=tries, training_time=training_time,
                          speed=args.speed, file=file, workers=args.workers, replan_budget=args.replan_budget)
            try:
                for note in study.recover():
                    print(note, file=sys.stderr)
                if not args.admin_token:
                    print(f"admin token: {study.admin_token}", file=sys.stderr)
                print(f"serving {args.spec[0]} on http://{args.host}:{args.port}/ (database {args.db}"
                      f"{f', {args.workers} worker processes' if args.workers else ''})", file=sys.stderr)
                config = uvicorn.Config(create_app(study), log_level="warning", ws_max_size=4096)
                uvicorn.Server(config).run(sockets=[sock])
            finally:
                study.runner.close()
        finally:
            store.close()
    finally:
        sock.close()
    return 0
