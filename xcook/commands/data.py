"""``xcook data fetch overcooked``: obtain the public Overcooked-AI human trials."""

from __future__ import annotations

import argparse
from pathlib import Path

from xcook.diagnostics import Kind, XcookError
from xcook.logs.overcooked import fetch as F


def configure(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    f = sub.add_parser("fetch", help="download a public data set into the cache")
    f.add_argument("dataset", choices=["overcooked"], help="overcooked: the 2019 human-human trials")
    f.add_argument("--dir", type=Path, default=None, help=f"where to put it (default {F.data_dir()}; $XCOOK_CACHE)")
    f.add_argument("--sdist", type=Path, default=None, help="use this local overcooked_ai-1.1.0.tar.gz")
    f.add_argument("--force", action="store_true", help="download again even when present")


def run(args: argparse.Namespace) -> int:
    if args.sdist is not None and not args.sdist.is_file():
        raise XcookError(f"{args.sdist}: --sdist: no such file", Kind.IO)
    where, fetched = F.fetch(args.dir, sdist=args.sdist, force=args.force)
    state = "fetched into" if fetched else "already present in"
    print(f"overcooked human trials {state} {where}")
    for name in F.MEMBERS:
        print(f"  {where / name}")
    return 0
