"""``xcook import overcooked FILE --out DIR``: Overcooked-AI trials -> xcook specs and logs."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from xcook.diagnostics import Kind, XcookError, located_at
from xcook.logs.overcooked.importer import import_overcooked, print_progress


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("source", choices=["overcooked"], help="the kind of data")
    p.add_argument("file", metavar="FILE", help="a trials pickle (2019 schema) or CSV (2020 schema)")
    p.add_argument("--out", required=True, metavar="DIR", help="writes DIR/specs/*.xcook and DIR/logs/*.jsonl")
    p.add_argument("--json", action="store_true", help="print what was written as JSON")


def run(args: argparse.Namespace) -> int:
    source = Path(args.file)
    if source.is_dir():
        raise XcookError(f"{source}: is a directory; give one trials file (.pickle or .csv)", Kind.IO)
    if not source.exists():
        raise XcookError(f"{source}: no such file", Kind.IO)
    with located_at(args.file):  # e.g. a layout error of the importer names the trials file
        result = import_overcooked(args.file, args.out, print_progress if sys.stderr.isatty() else None)
    for line in result.warnings:
        print(line, file=sys.stderr)
    if args.json:
        print(json.dumps({"specs": [str(p) for p in result.specs], "logs": [str(p) for p in result.logs],
                          "ticks": result.ticks}, indent=2))
    else:
        print(f"{len(result.specs)} specs, {len(result.logs)} logs ({result.ticks} ticks) written to {args.out}")
    return 0
