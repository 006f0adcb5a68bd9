"""``xcook run SPEC --condition control|heuristic|mind --human simulated --seed N [--log OUT.jsonl]
[--json] [--report DIR]``: one simulated episode. Exit 0 when the goal was reached, 1 when the
episode failed (time limit, stuck, goal not reached: the summary says why) or the input is bad."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

from xcook.commands import args as A
from xcook.compiler.pipeline import compile_paths
from xcook.diagnostics import located_at
from xcook.runtime.explain import CONDITIONS
from xcook.runtime.humans import ERRORS, HumanTraits, sample_population
from xcook.solvers import SOLVERS

if TYPE_CHECKING:
    from xcook.runtime.episode import Episode


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="+", metavar="SPEC", help="a spec, or an HDDL domain and problem")
    p.add_argument("--condition", choices=CONDITIONS, default="mind", help="explanation policy (default: mind)")
    p.add_argument("--human", choices=("simulated",), default="simulated", help="who plays the human")
    p.add_argument("--seed", type=A.seed, default=0, help=f"random seed, 0-{A.MAX_SEED} (default: 0)")
    p.add_argument("--belief", choices=(*ERRORS, "sampled"), default="sampled",
                   help="the simulated human's belief error; 'sampled' draws a participant from the "
                   "population with the seed (default)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--params", metavar="JSON", help="runtime parameters (see docs/runtime.md)")
    src.add_argument("--model", metavar="M", help="a mind model (xcook-model/2): its parameters for this spec")
    p.add_argument("--level", type=int, choices=(1, 2, 3), help="explanation content level shown")
    p.add_argument("--solver", choices=list(SOLVERS), default="dp", help="planner (default: dp)")
    p.add_argument("--log", metavar="OUT.jsonl", help="write the episode log here")
    p.add_argument("--report", metavar="DIR", help="write each explanation's pictures here")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")


def run(args: argparse.Namespace) -> int:
    from xcook.runtime.episode import Episode, EpisodeConfig, play
    from xcook.runtime.mind import default_planner

    compiled = compile_paths(args.spec)
    for w in compiled.warnings:
        print(w.render(), file=sys.stderr)
    from xcook.evaluation.model import runtime_params

    params = runtime_params(args.model, args.params, compiled.aog.name)
    if args.level is not None:
        params = params.model_copy(update={"level": args.level})
    if args.belief == "sampled":
        traits = sample_population(1, args.seed)[0]
    else:
        traits = HumanTraits(error=args.belief)
    planner = default_planner(args.solver, seed=args.seed)
    config = EpisodeConfig(condition=args.condition, seed=args.seed, params=params, traits=traits)
    with located_at(args.spec[-1], compiled.aog.span):  # a solver's error about a node: where the spec defines it
        ep = Episode(compiled.aog, config, planner, spec=args.spec[0])
        summary = play(ep, log=args.log, progress=None if args.json else _progress)
    if args.report is not None:
        from xcook.render.diff import write_report

        write_report(compiled.aog, ep.pictures(), args.report,
                     {"spec": ep.spec, "condition": config.condition, "seed": config.seed})
    code = 0 if summary.success else 1
    if args.json:
        print(json.dumps(summary.model_dump(mode="json"), indent=2))
        return code
    status = "done" if summary.success else f"FAILED ({summary.reason})"
    people = "human" in summary.agents.values()
    who = f"human belief '{traits.error}'" if people else "no human"
    print(f"{summary.spec}: {args.condition}, seed {args.seed}, {who}: {status} "
          f"in {summary.total_time:.1f} s (planned {summary.planned_makespan:g} s)")
    print(f"  orders delivered at: {', '.join(f'{t:.1f} s' for t in summary.order_times) or 'none'}")
    idle = ", ".join(f"{a} {summary.idle_by_agent.get(a, 0.0):.1f} s" for a in summary.agents)
    print(f"  replans: {summary.replans}, idle (each agent): {idle}, inference {summary.inference_ms:.2f} ms/update")
    for e in summary.explanations:
        print(f"  {e.time:6.1f} s  to {e.receiver} [level {e.level}] {e.text}  ({e.trigger})")
    if not summary.success:
        print(f"{summary.spec}: error: the episode failed: {summary.reason}", file=sys.stderr)
    return code


def _progress(ep: Episode) -> None:
    print(f"  t = {ep.world.t:.0f} s, {len(ep.order_times)} order(s) done", file=sys.stderr)
