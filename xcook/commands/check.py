"""``xcook check FILE...``: parse and validate specs, or a PDDL/HDDL domain and its problems; print every
diagnostic."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from xcook.compiler import compile_file
from xcook.compiler.pipeline import PDDL_SUFFIXES
from xcook.diagnostics import XcookError


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE",
                   help=".xcook or .yaml specs; or a .pddl/.hddl domain followed by its problems")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing when all is well")


def run(args: argparse.Namespace) -> int:
    specs = [f for f in args.files if Path(f).suffix.lower() not in PDDL_SUFFIXES]
    pddl = [f for f in args.files if Path(f).suffix.lower() in PDDL_SUFFIXES]
    failed = False
    for path in specs:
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
    for domain, problems in _groups(pddl):
        failed = _check_pddl(domain, problems, args.quiet) or failed
    return 1 if failed else 0


_DEFINE = re.compile(r"\(\s*define\s*\(\s*(domain|problem)\b", re.I)


def _groups(paths: list[str]) -> list[tuple[str, list[str]]]:
    """Each domain file with the problem files that follow it on the command line."""
    groups: list[tuple[str, list[str]]] = []
    for path in paths:
        try:
            with open(path, "rb") as f:
                head = f.read(20000).decode("utf-8", errors="replace")
        except OSError:
            head = ""
        m = _DEFINE.search(_COMMENT.sub("", head))
        if groups and m is not None and m.group(1).lower() == "problem":
            groups[-1][1].append(path)
        else:
            groups.append((path, []))
    return groups


_COMMENT = re.compile(r";[^\n]*")


def _check_pddl(domain: str, problems: list[str], quiet: bool) -> bool:
    from xcook.compiler.pddl import load

    failed = False
    targets: list[str | None] = list(problems) or [None]
    for problem in targets:
        try:
            checked = load(domain, problem)
        except XcookError as err:
            print(err.render(), file=sys.stderr)
            failed = True
            continue
        for w in checked.warnings:
            print(w.render(), file=sys.stderr)
        if quiet:
            continue
        d, p = checked.domain, checked.problem
        kind = "HDDL" if d.hierarchical or (p is not None and p.htn is not None) else "PDDL"
        what = (f"{len(d.predicates)} predicates, {len(d.actions)} actions" +
                (f", {len(d.tasks)} tasks, {len(d.methods)} methods" if d.hierarchical else ""))
        if p is None:
            print(f"{domain}: ok: {kind} domain, {what}")
        else:
            print(f"{problem}: ok: {kind} problem of {domain}: {len(p.objects)} objects, {len(p.init)} init facts; "
                  f"{what}")
    return failed
