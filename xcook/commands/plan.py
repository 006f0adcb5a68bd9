"""``xcook plan SPEC --solver dp|cpsat|both [--time-limit S] [--json] [-o FILE]``: the joint schedule."""

from __future__ import annotations

import argparse
import json
import sys

from xcook.compiler.pipeline import compile_paths
from xcook.fileio import emit
from xcook.solvers import SOLVERS, SolveOptions, problem_from_aog, solve, validate_schedule


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="+", metavar="SPEC", help="a spec, or an HDDL domain and problem")
    p.add_argument("--solver", choices=[*SOLVERS, "both"], default="dp",
                   help="which solver; 'both' runs all and exits 1 when their makespans differ")
    p.add_argument("--time-limit", type=float, default=10.0, metavar="S", help="seconds per solver (default 10)")
    p.add_argument("--seed", type=int, default=0, help="CP-SAT random seed (default 0)")
    p.add_argument("--workers", type=int, default=2, help="CP-SAT workers (default 2)")
    p.add_argument("--json", action="store_true", help="one JSON document on stdout")
    p.add_argument("-o", "--output", metavar="FILE", help="also write the JSON document here")


def run(args: argparse.Namespace) -> int:
    if args.time_limit <= 0:
        print("xcook plan: error: --time-limit must be positive", file=sys.stderr)
        return 2
    compiled = compile_paths(args.spec)
    for w in compiled.warnings:
        print(w.render(), file=sys.stderr)
    aog = compiled.aog
    problem = problem_from_aog(aog)
    names = list(SOLVERS) if args.solver == "both" else [args.solver]
    options = SolveOptions(time_limit=args.time_limit, seed=args.seed, workers=args.workers)
    doc: dict[str, object] = {}
    code = 0
    texts = []
    for name in names:
        print(f"planning {aog.name} with {name} ...", file=sys.stderr)
        schedule = solve(problem, name, options)
        violation = validate_schedule(problem, schedule, aog)
        if violation is not None:
            print(f"error: {name} schedule is invalid: {violation}", file=sys.stderr)
            code = 1
        doc[name] = {"makespan": schedule.makespan, "optimal": schedule.optimal, "bound": schedule.bound,
                     "seconds": schedule.seconds, "valid": violation is None,
                     "schedule": schedule.model_dump(mode="json")}
        texts.append(schedule.summary())
    if len(names) > 1:
        spans = {doc_entry["makespan"] for doc_entry in doc.values() if isinstance(doc_entry, dict)}
        doc["agree"] = len(spans) == 1
        if not doc["agree"]:
            print("error: the solvers disagree on the makespan: "
                  + ", ".join(f"{n} {doc[n]['makespan']:g} s" for n in names), file=sys.stderr)  # type: ignore[index]
            code = 1
    text = json.dumps(doc, indent=2)
    if args.output:
        emit(text, args.output)
    if args.json:
        emit(text, None)
    else:
        emit("\n".join(texts) + (f"\nagree: {str(doc['agree']).lower()}" if "agree" in doc else ""), None)
    return code
