"""Mind-modelling explanations on simulated participants: precision and recall per cause of
disparity (order, assignment, fluent), how often the robot names the right cause, and false
alarms for right-belief humans.

For each spec and each belief error, ``--n`` participants are drawn from
:func:`xcook.runtime.humans.sample_population` (their rationality, retention, patience and speed;
the error replaced by the one measured) and run with the ``mind`` condition, seed = participant.

* precision: explanations given while the human's belief misled it (``erring``: what it pursues
  is not what it would pursue without the error) / explanations given;
* recall: misled episodes (the belief made the human act otherwise for at least ``--misled``
  seconds: ``Summary.misled_time``, the erring ticks on which it was not walking closer to where it
  would go without the error) with an explanation while it erred / misled episodes; beside it the
  same for the episodes misled at least ``--misled-long`` seconds (2 s: the robot explains only
  after a disparity of ``mind_patience`` = 1 s, and the evidence needs a few ticks before that - a
  human who works its mistake out within about a second cannot be explained to, see
  docs/runtime.md);
* cause right: explanations given while misled whose diagnosed cause is the error's (order for
  ``order`` and ``precondition``, assignment, fluent);
* false alarms: explanations to right-belief humans, over ``--right`` episodes.

A spec whose first plan does not take the first alternative of every Or node is also run with those
alternatives forced (``first Or alternatives``: on the salad, the paper's setting where the human
fetches the plate).

Targets (issue 13): precision and recall >= 0.85, at most one false alarm in 20 right-belief
episodes. Run: ``.venv/bin/python benchmarks/bench_explanations.py`` (about 5 minutes).
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from xcook.compiler import ir
from xcook.compiler.pipeline import compile_file
from xcook.diagnostics import XcookError
from xcook.runtime.episode import EpisodeConfig, run_episode
from xcook.runtime.humans import CAUSE, sample_population
from xcook.runtime.mind import default_planner
from xcook.runtime.params import DEFAULT, load_params

SPECS = Path(__file__).resolve().parent.parent / "specs"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10, help="participants per belief error (default 10)")
    ap.add_argument("--right", type=int, default=20, help="right-belief episodes per spec (default 20)")
    ap.add_argument("--misled", type=float, default=1.0, help="seconds misled for an episode to count")
    ap.add_argument("--misled-long", type=float, default=2.0,
                    help="seconds misled for the second recall column (default 2)")
    ap.add_argument("--specs", nargs="*", help="spec files, or names in specs/ (default: the four shipped recipes)",
                    default=["salad.xcook", "salad_plated.xcook", "apple_juice.xcook", "burger.xcook"])
    ap.add_argument("--population", type=int, default=100,
                    help="seed of the sampled participants (default 100; right-belief ones: this + 100); "
                    "report another one as held out when the runtime was changed after looking at these")
    ap.add_argument("--errors", nargs="*", default=["order", "precondition", "assignment", "fluent"],
                    help="belief errors to measure (default all four)")
    ap.add_argument("--no-right", action="store_true", help="skip the right-belief (false alarm) episodes")
    ap.add_argument("--params", default=None, metavar="JSON", help="runtime parameters (default: the defaults)")
    args = ap.parse_args()
    try:  # every input is read before the first episode: a bad one is an error, not a traceback
        args.runtime = load_params(args.params) if args.params else DEFAULT
        aogs = [(spec, compile_file(Path(spec) if Path(spec).is_file() else SPECS / spec).aog) for spec in args.specs]
    except XcookError as err:
        print(err, file=sys.stderr)
        return 1
    print(f"| spec | belief (cause) | episodes misled | explanations | precision | recall "
          f"| recall, misled >= {args.misled_long:g} s | cause right |")
    print("|---|---|---|---|---|---|---|---|")
    for spec, aog in aogs:
        first = {n.id: n.children[0] for n in aog.nodes if isinstance(n, ir.OrNode)}
        planned = default_planner()(aog, None, []).choices
        variants: list[tuple[str, dict[str, str]]] = [(spec, {})]
        if any(planned.get(o) != c for o, c in first.items()):
            variants.append((f"{spec} (first Or alternatives)", first))
        for name, choices in variants:
            measure(aog, name, choices, args)
    return 0


def measure(aog: ir.AoG, name: str, choices: dict[str, str], args: argparse.Namespace) -> None:
    """One table block: every belief error on ``aog`` with these Or choices forced, then right beliefs."""
    for error in args.errors:
        given = warranted = misled = caught = right_cause = long = caught_long = 0
        for i, traits in enumerate(sample_population(args.n, seed=args.population)):
            s = run_episode(aog, EpisodeConfig(condition="mind", seed=i, traits=replace(traits, error=error),
                                               choices=choices, params=args.runtime))
            given += len(s.explanations)
            good = [e for e in s.explanations if e.human_erring]
            warranted += len(good)
            causes = [e.data.get("cause") for e in good]
            right_cause += sum(isinstance(c, dict) and c.get("kind") == CAUSE[error] for c in causes)
            if s.misled_time >= args.misled:
                misled += 1
                caught += bool(good)
            if s.misled_time >= args.misled_long:
                long += 1
                caught_long += bool(good)
        prec = f"{warranted / given:.2f}" if given else "-"
        cause = f"{right_cause / warranted:.2f}" if warranted else "-"
        print(f"| {name} | {error} ({CAUSE[error]}) | {misled}/{args.n} | {given} | {prec} | "
              f"{_ratio(caught, misled)} | {_ratio(caught_long, long)} | {cause} |")
    if args.no_right:
        return
    alarms = 0
    for i, traits in enumerate(sample_population(args.right, seed=args.population + 100)):
        s = run_episode(aog, EpisodeConfig(condition="mind", seed=i, traits=replace(traits, error="none"),
                                           choices=choices, params=args.runtime))
        alarms += len(s.explanations)
    print(f"| {name} | none | - | {alarms} false alarm(s) in {args.right} episodes | | | | |")


def _ratio(k: int, n: int) -> str:
    return f"{k / n:.2f} ({k}/{n})" if n else "-"


if __name__ == "__main__":
    sys.exit(main())
