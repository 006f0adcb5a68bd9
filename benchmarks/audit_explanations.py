"""The truth audit of explanations: every statement of every explanation, over simulated participants on
every spec, checked against the simulation's ground truth (issue 24).

For each spec, belief error (order, precondition, assignment, fluent, none) and condition (mind,
heuristic), ``--n`` participants from :func:`xcook.runtime.humans.sample_population` run an episode at
explanation level ``--level`` (default 3, the fullest). At each explanation the audit records what
was true at that moment - the simulated human's error, the wrong atom it believes, the sub-task it
really pursues, whether its belief misleads it, the speaking robot's running action - and checks:

text, on every explanation (also of the baseline's code, ``--baseline REF``, in the same run):
* ``repeated``: a sentence said twice; ``bare wait``: the sentence "I am waiting." with no what for;
* ``raw``: predicate notation ``(at plate1 serve)``, a name with its number (``lettuce1``, ``onion-1``),
  or a hyphenated spec name (``plate-rack``);
* ``false belief``: a belief claimed ("you may think", "you seem to believe") of a human whose error
  is not that belief.

statements, on this code's explanations (their data, which the text says):
* ``waiting``: "I am waiting ..." while the speaking robot is acting;
* ``nothing new`` (mind only): "your expected goal is X" to a human already pursuing X, with no next
  step or the step it was about to take anyway;
* ``cause right``: where the explanation names a cause (its posterior at least ``Params.cause_name``), it is
  the human's real one (order for order and precondition errors), per cause, over the explanations given
  while the belief misled the human; beside it how many named one, and how many answered the real cause
  (named it, or, naming none, said what corrects it among the two likeliest);
* ``costly caught``: episodes whose belief misled the human for >= 2 s that got an explanation while
  it erred; ``right-belief told``: explanations to right-belief humans.

Targets: 0 false statements; at most 5 % of mind explanations tell nothing new; the cause right in at
least 85 % for every cause. Run: ``.venv/bin/python benchmarks/audit_explanations.py [--baseline 7dfd75b]``
(a few minutes; ``--n 3`` for a quick look).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from collections import Counter
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPECS = ["specs/salad.xcook", "specs/salad_plated.xcook", "specs/apple_juice.xcook", "specs/burger.xcook",
         "specs/soup.xcook", "tests/data/deli.xcook", "tests/data/tea.xcook", "tests/data/bakery.yaml"]
ERRORS = ("order", "precondition", "assignment", "fluent", "none")
TEXT = ["repeated", "bare wait", "raw", "false belief"]


def text_audit(specs: list[str], n: int, level: int, population: int, root: str = str(ROOT)) -> dict[str, int]:
    """The text checks over run_episode's explanations: this function runs on old checkouts too."""
    from xcook.compiler.pipeline import compile_file
    from xcook.runtime.episode import EpisodeConfig, run_episode
    from xcook.runtime.humans import sample_population
    from xcook.runtime.params import Params

    counts: Counter[str] = Counter()
    for spec in specs:
        aog = compile_file(Path(root) / spec).aog
        names = frozenset(a.name for a in aog.agents)
        for error in ERRORS:
            for condition in ("mind", "heuristic"):
                for i, traits in enumerate(sample_population(n, seed=population)):
                    s = run_episode(aog, EpisodeConfig(condition=condition, seed=i, params=Params(level=level),
                                                       traits=replace(traits, error=error)))
                    for e in s.explanations:
                        faults = _text_faults(e.text, error, names)
                        counts["explanations"] += 1
                        counts.update(faults)
                        counts["faulty"] += bool(faults)
    return dict(counts)


def _text_faults(text: str, error: str, names: frozenset[str]) -> list[str]:
    """This checkout's text checks (loaded from its file, so an old checkout is judged the same way)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("_truth", ROOT / "xcook" / "evaluation" / "truth.py")
    assert spec is not None and spec.loader is not None
    if "_truth" not in sys.modules:
        module = importlib.util.module_from_spec(spec)
        sys.modules["_truth"] = module
        spec.loader.exec_module(module)
    return list(sys.modules["_truth"].text_faults(text, error, names))


def baseline_audit(ref: str, args: argparse.Namespace) -> dict[str, int]:
    """The text audit of another commit's code, in a temporary checkout, on its own copies of the specs
    (the same recipes; phrases, which older code cannot read, aside)."""
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", tmp, ref], check=True)
        try:
            code = (f"import json, sys; sys.path.insert(0, {tmp!r}); sys.path.insert(1, {str(ROOT / 'benchmarks')!r})\n"
                    "from audit_explanations import text_audit\n"
                    f"print(json.dumps(text_audit({args.specs!r}, {args.n}, {args.level}, {args.population}, "
                    f"{tmp!r})))")
            out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False, cwd=tmp)
            if out.returncode != 0:
                raise SystemExit(f"the baseline's audit failed:\n{out.stderr[-3000:]}")
            return dict(json.loads(out.stdout.splitlines()[-1]))
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", tmp], check=False)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=6, help="participants per spec, error and condition (default 6)")
    ap.add_argument("--level", type=int, default=3, choices=(1, 2, 3), help="explanation level (default 3)")
    ap.add_argument("--population", type=int, default=300, help="seed of the sampled participants (default 300)")
    ap.add_argument("--specs", nargs="*", default=SPECS, help="spec files, relative to the repository")
    ap.add_argument("--baseline", metavar="REF", help="also audit the text of this commit's explanations")
    args = ap.parse_args()
    from xcook.compiler.pipeline import compile_file
    from xcook.evaluation.truth import audit
    from xcook.runtime.humans import sample_population

    print(f"Text audit, level {args.level}, {args.n} participants per spec x error x condition (mind, "
          f"heuristic), {len(args.specs)} specs")
    print("| code | explanations | with a fault | " + " | ".join(TEXT) + " |")
    print("|---|---|---|" + "---|" * len(TEXT))
    versions = [(f"baseline {args.baseline}", baseline_audit(args.baseline, args))] if args.baseline else []
    versions.append(("this checkout", text_audit(args.specs, args.n, args.level, args.population)))
    for name, got in versions:
        print(f"| {name} | {got.get('explanations', 0)} | {got.get('faulty', 0)} | "
              + " | ".join(str(got.get(k, 0)) for k in TEXT) + " |")
    print()
    print("Statement audit (this checkout) against the simulation's ground truth")
    cols = ["explanations", "faulty", "waiting", "false belief", "nothing new (mind)", "cause order",
            "cause assignment", "cause fluent", "costly caught (mind)", "right-belief told (mind)"]
    print("| spec | " + " | ".join(cols) + " |")
    print("|---|" + "---|" * len(cols))
    total: Counter[str] = Counter()
    population = sample_population(args.n, seed=args.population)
    for spec in args.specs:
        got = audit([compile_file(ROOT / spec).aog], population, ERRORS, args.level).counts
        total.update(got)
        print(f"| {spec} | " + " | ".join(_cell(got, k) for k in cols) + " |")
    print("| all | " + " | ".join(_cell(total, k) for k in cols) + " |")
    return 0


def _cell(c: Counter[str], k: str) -> str:
    if k.startswith("cause "):
        kind = k.removeprefix("cause ")
        n, named, right = c[f"warranted {kind}"], c[f"named {kind}"], c[f"cause right {kind}"]
        if not n:
            return "-"
        precision = f"{right / named:.2f}" if named else "-"
        return f"{precision} ({right}/{named}; named in {named}/{n}, answered {c[f'answered {kind}']}/{n})"
    if k == "nothing new (mind)":
        n = c["explanations mind"]
        return f"{c['nothing new']} of {n} ({c['nothing new'] / n:.0%})" if n else "-"
    if k == "costly caught (mind)":
        return f"{c['costly caught mind']}/{c['costly episodes mind']}"
    if k == "right-belief told (mind)":
        return f"{c['right-belief told mind']} in {c['right-belief episodes mind']}"
    return str(c[k])


if __name__ == "__main__":
    sys.exit(main())
