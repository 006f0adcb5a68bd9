"""``xcook fmt SPEC [-o FILE | --in-place]``: the spec in canonical text form, comments kept."""

from __future__ import annotations

import argparse
import sys

from xcook.compiler import load_spec
from xcook.compiler.fmt import fmt_spec
from xcook.compiler.pipeline import read_text
from xcook.fileio import emit


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", metavar="SPEC", help="an .xcook or .yaml spec")
    p.add_argument("-o", "--output", metavar="FILE", help="write here instead of stdout")
    p.add_argument("-i", "--in-place", action="store_true", help="rewrite SPEC itself (.xcook only)")


def run(args: argparse.Namespace) -> int:
    spec = load_spec(args.spec)
    text = fmt_spec(spec, read_text(args.spec) if args.spec.endswith(".xcook") else None)
    if args.in_place:
        if not args.spec.endswith(".xcook"):
            print(f"xcook fmt: error: --in-place rewrites .xcook files only, not {args.spec}", file=sys.stderr)
            return 2
        emit(text, args.spec)
    else:
        emit(text, args.output)
    return 0
