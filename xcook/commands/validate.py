"""``xcook validate DOMAIN PROBLEM PLAN`` (PDDL or IPC HDDL plans) or ``xcook validate SPEC SCHEDULE.json``."""

from __future__ import annotations

import argparse
import sys

from xcook.compiler.pipeline import read_text
from xcook.diagnostics import Diagnostic, Diagnostics, Kind, Span, XcookError


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="+", metavar="FILE",
                   help="DOMAIN PROBLEM PLAN (a PDDL or IPC HDDL plan), or SPEC SCHEDULE.json")


def run(args: argparse.Namespace) -> int:
    files: list[str] = args.files
    if len(files) == 2:
        from xcook.solvers.validate import validate_schedule_cli

        code: int = validate_schedule_cli(files[0], files[1])
        return code
    if len(files) != 3:
        print("xcook validate: expected DOMAIN PROBLEM PLAN or SPEC SCHEDULE.json", file=sys.stderr)
        return 2
    return validate_plan_files(*files)


def validate_plan_files(domain: str, problem: str, plan_path: str) -> int:
    from xcook.compiler.pddl import load
    from xcook.compiler.pddl.pipeline import initial_state
    from xcook.compiler.pddl.plan import (
        is_hddl_plan,
        parse_hddl_plan,
        parse_plan,
        validate_hddl_plan,
        validate_pddl_plan,
    )

    checked = load(domain, problem)
    for w in checked.warnings:
        print(w.render(), file=sys.stderr)
    assert checked.problem is not None
    text = read_text(plan_path, "plan")
    diags = Diagnostics()
    init = initial_state(checked.problem)
    htn = checked.problem.htn
    if htn is not None and not is_hddl_plan(text):
        raise XcookError(Diagnostic(
            Kind.PLAN, "the problem has an initial task network (:htn), so a plan must show how it decomposes: an "
            "IPC HDDL plan ('==>', its steps, 'root ...', one 'id task args -> method children' line per "
            "decomposition, '<==')" + ("; this plan is empty" if not text.strip() else ""), Span(plan_path, 1, 1)))
    if is_hddl_plan(text):
        hplan = parse_hddl_plan(text, plan_path, diags)
        diags.check()
        result = validate_hddl_plan(checked.symbols, checked.problem, init, hplan, diags)
        kind = "HDDL plan"
    else:
        steps = parse_plan(text, plan_path, diags)
        diags.check()
        result = validate_pddl_plan(checked.symbols, checked.problem, init, steps, diags)
        kind = "plan"
    if diags.errors:
        raise XcookError(diags.items)
    goal = {True: "the goal holds", False: "the goal does not hold", None: "no goal"}[result.goal_holds]
    print(f"{plan_path}: valid {kind}: {result.steps} steps executable, {goal}")
    return 0
