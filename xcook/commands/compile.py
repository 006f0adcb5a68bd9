"""``xcook compile SPEC [-o aog.json] [--with-spans]`` or ``xcook compile DOMAIN.hddl PROBLEM.hddl``: the
AoG IR as JSON."""

from __future__ import annotations

import argparse
import sys

from xcook.compiler.emit import aog_json
from xcook.compiler.pipeline import compile_paths
from xcook.fileio import emit


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="+", metavar="SPEC", help="a spec, or an HDDL domain and problem")
    p.add_argument("-o", "--output", metavar="FILE", help="write here instead of stdout")
    p.add_argument("--with-spans", action="store_true", help="include each node's source position")


def run(args: argparse.Namespace) -> int:
    result = compile_paths(args.spec)
    for w in result.warnings:
        print(w.render(), file=sys.stderr)
    emit(aog_json(result.aog, args.with_spans), args.output)
    return 0
