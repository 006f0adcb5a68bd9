"""``xcook check FILE...``: parse and validate; print every diagnostic."""

from __future__ import annotations

import argparse
import sys

from xcook.compiler import compile_file
from xcook.diagnostics import XcookError


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE", help=".xcook or .yaml specs")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing when all is well")


def run(args: argparse.Namespace) -> int:
    failed = False
    for path in args.files:
        try:
            result = compile_file(path)
        except XcookError as err:
            print(err.render(), file=sys.stderr)
            failed = True
            continue
        for w in result.warnings:
            print(w.render(), file=sys.stderr)
        if not args.quiet:
            a = result.aog
            print(f"{path}: ok: {len(a.nodes)} nodes, {len(a.terminals())} actions, {len(a.fluents)} fluents")
    return 1 if failed else 0
