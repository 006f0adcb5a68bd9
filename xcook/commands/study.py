"""``xcook study``: between-subject studies, simulated or recorded.

    xcook study SPEC --participants N[,N,N] --seed S --out DIR [--design blocked|matched|random]
                     [--workers K] [--model M] [--json]
    xcook study analyze --logs DIR --out DIR [--spec SPEC] [--allow-duplicates] [--json]
    xcook study sweep SPEC --vary NAME=V1,V2,... --participants N --seed S --out DIR

One parser takes every option, grouped by the form that uses it (so options may come before or
after SPEC); an option given to a form that does not use it is a command-line error (exit 2).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from xcook.runtime.params import Params

FORMS = ("analyze", "sweep", "power")
SIMULATION = ("participants", "seed", "conditions", "workers", "executor", "scheduler", "model", "population",
              "level", "max_time", "matched", "design")
ONLY = {"logs": ("analyze",), "strict": ("analyze",), "surveys": ("analyze",), "allow_duplicates": ("analyze",),
        "spec": ("analyze",), "vary": ("sweep",),
        "from_dir": ("power",), "effect": ("power",), "sd": ("power",), "alpha": ("power",), "target": ("power",),
        "reps": ("power",), "max_n": ("power",), "at": ("power",), "pilot_resamples": ("power",)}


def configure(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.usage = ("xcook study SPEC --participants N[,N,N] --seed S --out DIR [options]\n"
               "       xcook study analyze --logs DIR --out DIR [--spec SPEC] [--allow-duplicates] [--json]\n"
               "       xcook study sweep SPEC --vary NAME=V1,V2,... --participants N --seed S --out DIR [options]")
    p.epilog = ("files written into --out: results.csv, explanations.csv, stats.json, report.md,\n"
                "completion-times.png/.svg, explanations-over-time.png/.svg (a sweep: results.csv, sweep.csv,\n"
                "sweep.md). See docs/studies.md.")
    p.add_argument("words", nargs="*", metavar="SPEC",
                   help="the spec (or an HDDL domain and problem); 'analyze' or 'sweep' first selects that form")
    p.add_argument("--out", metavar="DIR", help="write the study's files here (required)")
    p.add_argument("--json", action="store_true", help="print the statistics as one JSON document")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    sim = p.add_argument_group("simulated study and sweep")
    sim.add_argument("--participants", metavar="N[,N,...]",
                     help="participants per condition, or one number per condition (e.g. 7,10,10)")
    sim.add_argument("--seed", type=int, default=0, help="study seed (default: 0)")
    sim.add_argument("--conditions", default="control,heuristic,mind",
                     help="comma-separated conditions (default: control,heuristic,mind)")
    sim.add_argument("--workers", type=int, default=1, metavar="K", help="local worker processes (default: 1)")
    sim.add_argument("--executor", choices=("local", "dask"), default="local",
                     help="local processes, or a Dask cluster (needs --scheduler)")
    sim.add_argument("--scheduler", metavar="ADDRESS", help="the Dask scheduler, e.g. tcp://scheduler-host:8786")
    sim.add_argument("--model", metavar="M", help="a mind model (xcook-model/2, from xcook fit: its parameters for "
                     "this spec) or a runtime parameters JSON (docs/runtime.md)")
    sim.add_argument("--population", metavar="JSON", help="the participants' population (docs/studies.md)")
    sim.add_argument("--design", choices=("blocked", "matched", "random"),
                     help="how participants are assigned to conditions: blocked (default: every condition draws "
                     "the same mix of belief errors, the rest of each participant its own), matched (the same "
                     "participants in every condition, a counterfactual design), random (each condition draws "
                     "its own, errors included)")
    sim.add_argument("--matched", action="store_true", help="the same as --design matched")
    sim.add_argument("--level", type=int, choices=(1, 2, 3), help="explanation content level shown")
    sim.add_argument("--max-time", type=float, metavar="S", help="stop an episode after S seconds (default 600)")
    ana = p.add_argument_group("analyze")
    ana.add_argument("--logs", metavar="DIR", help="recorded logs (*.jsonl), the condition in each header")
    ana.add_argument("--strict", action="store_true", help="a bad log line is an error (default: skipped)")
    ana.add_argument("--surveys", metavar="CSV", help="the post-survey answers (xcook export's surveys.csv; "
                     "default: surveys.csv in or beside the --logs folder, if there is one)")
    ana.add_argument("--exclude-failed-checks", action=argparse.BooleanOptionalAction, default=True,
                     help="leave out the participants whose survey failed the attention or manipulation check "
                     "(surveys.csv's checks_passed is false; default: yes, and the report says how many)")
    ana.add_argument("--spec", action="append", metavar="SPEC",
                     help="the spec the logs ran on (matched by AoG hash; default: the one each header names, if "
                     "it is there): a log with more order times than it has orders is refused; repeatable")
    ana.add_argument("--allow-duplicates", action="store_true",
                     help="count duplicates (a log twice, a participant twice or in two conditions, two survey rows "
                     "of one participant) with a warning instead of refusing them")
    swp = p.add_argument_group("sweep")
    swp.add_argument("--vary", action="append", metavar="NAME=V1,V2,...",
                     help="tau, T, lambda, any runtime parameter or population.FIELD; repeatable")
    pw = p.add_argument_group("power (docs/studies.md, Power)")
    pw.add_argument("--from", dest="from_dir", metavar="DIR",
                    help="a finished study's --out folder: its first-order times are the pilot")
    pw.add_argument("--effect", metavar="D|COND=D,...",
                    help="assumed first-order effects, seconds shorter than control (a number: mind's); with "
                    "SPEC, added to its simulated control participants, else a normal model with --sd")
    pw.add_argument("--sd", type=float, metavar="S", help="the normal model's SD (default 1: --effect is Cohen's d)")
    pw.add_argument("--alpha", type=float, metavar="A", help="significance level (default .05)")
    pw.add_argument("--target", type=float, metavar="P", help="the power wanted (default .8)")
    pw.add_argument("--reps", type=int, metavar="R", help="simulated studies per size (default 5000)")
    pw.add_argument("--max-n", type=int, metavar="N", help="the largest size per condition tried (default 500)")
    pw.add_argument("--at", metavar="N,N,...", help="a design whose power to report, one size per condition "
                    "(default: the paper's 7,10,10 for control, heuristic, mind)")
    pw.add_argument("--pilot-resamples", type=int, metavar="B",
                    help="pilot resamples for the design's interval with the pilot's uncertainty (default 200)")
    p.set_defaults(_parser=p)


def _form(args: argparse.Namespace) -> tuple[str, list[str]]:
    words = list(args.words)
    if words and words[0] in FORMS:
        return words[0], words[1:]
    return "study", words


def _check(args: argparse.Namespace, form: str, spec: list[str]) -> None:
    p: argparse.ArgumentParser = args._parser
    for dest, forms in ONLY.items():
        if getattr(args, dest) not in (None, False) and form not in forms:
            p.error(f"{_flag(dest)} belongs to 'xcook study {forms[0]}', not to 'xcook study{_name(form)}'")
    if form == "power":
        _check_power(args, spec)
    elif form == "analyze":
        if spec:
            p.error("xcook study analyze takes no SPEC (the logs say which spec they ran on; --spec SPEC gives it)")
        for dest in SIMULATION:
            if getattr(args, dest) != p.get_default(dest):
                p.error(f"--{dest.replace('_', '-')} is for simulated studies, not for 'xcook study analyze'")
        if not args.logs:
            p.error("xcook study analyze needs --logs DIR")
    else:
        if not spec:
            p.error(f"xcook study{_name(form)} needs a SPEC")
        if not args.participants:
            p.error(f"xcook study{_name(form)} needs --participants N (per condition) or N,N,... (one per condition)")
        if form == "sweep" and not args.vary:
            p.error("xcook study sweep needs at least one --vary NAME=V1,V2,...")
        if args.executor == "dask" and not args.scheduler:
            p.error("--executor dask needs --scheduler ADDRESS")
        if args.scheduler and args.executor != "dask":
            p.error("--scheduler is for --executor dask")
        if args.workers < 1:
            p.error("--workers must be at least 1")
    if not args.out:
        p.error(f"xcook study{_name(form)} needs --out DIR")


def _flag(dest: str) -> str:
    return "--from" if dest == "from_dir" else f"--{dest.replace('_', '-')}"


def _check_power(args: argparse.Namespace, spec: list[str]) -> None:
    """``xcook study power``: a pilot from SPEC (simulated here) or --from DIR, or a normal model
    (--effect without SPEC); options of the other sources are command-line errors."""
    p: argparse.ArgumentParser = args._parser
    if spec and args.from_dir:
        p.error("xcook study power takes SPEC (a pilot simulated here) or --from DIR (a finished study), not both")
    if args.from_dir and args.effect:
        p.error("--effect is for a pilot simulated from SPEC or for a normal model, not for --from")
    if not spec and not args.from_dir and not args.effect:
        p.error("xcook study power needs SPEC, --from DIR or --effect D")
    if args.sd is not None and (spec or not args.effect):
        p.error("--sd is the normal model's (--effect without SPEC)")
    if not spec:
        allowed = ("seed", "conditions") if args.effect else ("seed",)
        for dest in SIMULATION:
            if dest not in allowed and getattr(args, dest) != p.get_default(dest):
                p.error(f"{_flag(dest)} is for simulating a pilot from SPEC, not for 'xcook study power "
                        f"{'--effect' if args.effect else '--from'}'")
    elif args.executor == "dask" and not args.scheduler:
        p.error("--executor dask needs --scheduler ADDRESS")
    checks = [("alpha", lambda v: 0 < v < 1, "between 0 and 1"), ("target", lambda v: 0 < v < 1, "between 0 and 1"),
              ("sd", lambda v: v > 0, "positive"), ("reps", lambda v: v >= 10, "at least 10"),
              ("max_n", lambda v: 3 <= v <= 100_000, "from 3 to 100000"),
              ("pilot_resamples", lambda v: v >= 0, "0 or more")]
    for dest, ok, what in checks:
        value = getattr(args, dest)
        if value is not None and not ok(value):
            p.error(f"{_flag(dest)} must be {what} (got {value:g})")
    if args.workers < 1:
        p.error("--workers must be at least 1")
    if not args.out:
        p.error("xcook study power needs --out DIR")


def _name(form: str) -> str:
    return "" if form == "study" else f" {form}"


def _conditions(args: argparse.Namespace) -> dict[str, int]:
    from xcook.runtime.explain import CONDITIONS

    p: argparse.ArgumentParser = args._parser
    conds = [c.strip() for c in args.conditions.split(",") if c.strip()]
    unknown = [c for c in conds if c not in CONDITIONS]
    if unknown or not conds or len(set(conds)) != len(conds):
        p.error(f"--conditions: expected distinct names among {', '.join(CONDITIONS)} (got {args.conditions!r})")
    try:
        counts = [int(x) for x in args.participants.split(",")]
    except ValueError:
        p.error(f"--participants: expected N or N,N,... (got {args.participants!r})")
    if len(counts) == 1:
        counts = counts * len(conds)
    if len(counts) != len(conds):
        p.error(f"--participants: {len(counts)} numbers for {len(conds)} conditions ({', '.join(conds)})")
    if any(n < 1 for n in counts):
        p.error("--participants: every condition needs at least one participant")
    return dict(zip(conds, counts, strict=True))


def _params(path: str, layout: str) -> Params:
    """``--model``: a mind model's parameters for ``layout`` (what ``xcook fit`` writes), or a parameters file."""
    from xcook.evaluation.model import FORMAT, load_model
    from xcook.inputs import read_json_object
    from xcook.runtime.params import load_params

    _, data = read_json_object(path, "model", "a model or parameters file")
    return load_model(path).params.for_layout(layout) if data.get("format") == FORMAT else load_params(path)


def _design(args: argparse.Namespace, spec: list[str]):  # type: ignore[no-untyped-def]
    from xcook.compiler.pipeline import compile_paths
    from xcook.runtime.params import DEFAULT
    from xcook.study.population import DEFAULT_POPULATION, load_population
    from xcook.study.study import Design

    conditions = _conditions(args)
    if args.matched and args.design not in (None, "matched"):
        args._parser.error(f"--matched contradicts --design {args.design}")
    assignment = args.design or ("matched" if args.matched else "blocked")
    update: dict[str, object] = {}
    if args.level is not None:
        update["level"] = args.level
    if args.max_time is not None:
        if args.max_time <= 0:
            args._parser.error("--max-time must be positive")
        update["max_time"] = args.max_time
    population = load_population(args.population) if args.population else DEFAULT_POPULATION
    compiled = compile_paths(spec)
    params = _params(args.model, compiled.aog.name) if args.model else DEFAULT
    params = params.model_copy(update=update) if update else params
    for w in compiled.warnings:
        print(w.render(), file=sys.stderr)
    return compiled.aog, Design(spec=spec[0], conditions=conditions, seed=args.seed, population=population,
                                params=params, assignment=assignment)


def run(args: argparse.Namespace) -> int:
    form, spec = _form(args)
    _check(args, form, spec)
    if form == "analyze":
        return _analyze(args)
    if form == "sweep":
        return _sweep(args, spec)
    if form == "power":
        return _power(args, spec)
    return _study(args, spec)


def _study(args: argparse.Namespace, spec: list[str]) -> int:
    from xcook.study.study import simulate, write_outputs

    aog, design = _design(args, spec)
    total = sum(design.conditions.values())
    if not args.quiet:
        print(f"simulating {total} participants ({', '.join(f'{n} {c}' for c, n in design.conditions.items())}) "
              f"with {args.workers if args.executor == 'local' else 'dask'} worker(s)", file=sys.stderr)
    participants = simulate(aog, design, workers=args.workers, executor=args.executor, scheduler=args.scheduler,
                            progress=not args.quiet)
    stats = write_outputs(args.out, participants, design.describe())
    return _finish(args, stats)


def _analyze(args: argparse.Namespace) -> int:
    from pathlib import Path

    from xcook.study.logs import participants_from_logs, with_surveys
    from xcook.study.study import write_outputs

    participants = participants_from_logs(args.logs, strict=args.strict, allow_duplicates=args.allow_duplicates,
                                          specs=args.spec or ())
    design: dict[str, object] = {"source": "logs", "logs": str(args.logs), "files": len(participants)}
    logs = Path(args.logs)
    surveys = args.surveys or next((str(f) for f in (logs / "surveys.csv", logs.parent / "surveys.csv")
                                    if f.is_file()), None)
    if surveys is not None:  # the questionnaire xcook export wrote beside the logs
        if not args.quiet:
            print(f"the questionnaire: {surveys}", file=sys.stderr)
        participants, failed = with_surveys(participants, surveys, allow_duplicates=args.allow_duplicates,
                                            exclude_failed_checks=args.exclude_failed_checks)
        design["surveys"] = surveys
        design["failed_checks"] = {"excluded": args.exclude_failed_checks, "participants": failed}
        if failed and not args.quiet:
            print(f"left out {len(failed)} participant(s) who failed the survey's attention or manipulation check "
                  "(--no-exclude-failed-checks keeps them)", file=sys.stderr)
    stats = write_outputs(args.out, participants, design)
    return _finish(args, stats)


def _finish(args: argparse.Namespace, stats: dict[str, object]) -> int:
    from xcook.study.stats import fmt_p

    if args.json:
        print(json.dumps(stats, indent=2))
        return 0
    print(f"wrote {args.out}/: results.csv, stats.json, report.md, figures")
    for block in stats["orders"]:  # type: ignore[attr-defined]
        a = block["anova"]
        means = ", ".join(f"{c} {g['mean']:.1f} s" if g["mean"] is not None else f"{c} n/a"
                          for c, g in block["groups"].items())
        f = "n/a" if a["F"] is None else f"{a['F']:.2f}"
        print(f"  order {block['order']}: {means}; F({a['df_between']}, {a['df_within']}) = {f}, {fmt_p(a['p'])}")
    return 0


def _sweep(args: argparse.Namespace, spec: list[str]) -> int:
    from pathlib import Path

    from xcook.fileio import write_atomic
    from xcook.study import sweep
    from xcook.study.results import results_csv

    aog, design = _design(args, spec)
    points = [pt for text in args.vary for pt in sweep.parse_vary(text, design)]
    participants = sweep.sweep(aog, design, points, workers=args.workers, executor=args.executor,
                               scheduler=args.scheduler, progress=not args.quiet)
    rows = sweep.table(points, participants)
    out = Path(args.out)
    write_atomic(out / "results.csv", results_csv(participants))
    write_atomic(out / "sweep.csv", sweep.csv_text(rows))
    table = sweep.markdown(rows)
    write_atomic(out / "sweep.md", f"# Sweep: first-order completion time\n\n{table}")
    if args.json:
        print(json.dumps({"design": design.describe(), "points": rows}, indent=2))
    else:
        print(table, end="")
    return 0


def _effects(args: argparse.Namespace, conditions: list[str]) -> dict[str, float]:
    """``--effect D`` (mind's) or ``COND=D,...``: seconds shorter than control."""
    p: argparse.ArgumentParser = args._parser
    text = args.effect.strip()
    try:
        if "=" not in text:
            return {"mind": float(text)}
        out = {}
        for part in text.split(","):
            name, _, value = part.partition("=")
            out[name.strip()] = float(value)
    except ValueError:
        p.error(f"--effect: expected D or COND=D,... with numbers (got {args.effect!r})")
    unknown = [c for c in out if c not in conditions or c == "control"]
    if unknown:
        p.error(f"--effect: {', '.join(unknown)} is not a condition compared with control "
                f"(conditions: {', '.join(conditions)})")
    return out


def _sizes(args: argparse.Namespace, conditions: list[str]) -> dict[str, int] | None:
    """``--at``: one size per condition; default the paper's 7/10/10 when the conditions are its three."""
    from xcook.study.power import PAPER_DESIGN

    p: argparse.ArgumentParser = args._parser
    if args.at is None:
        return dict(PAPER_DESIGN) if sorted(conditions) == sorted(PAPER_DESIGN) else None
    try:
        counts = [int(x) for x in args.at.split(",")]
    except ValueError:
        p.error(f"--at: expected N,N,... (got {args.at!r})")
    if len(counts) != len(conditions) or any(n < 2 for n in counts):
        p.error(f"--at: one size of at least 2 per condition ({', '.join(conditions)}), got {args.at!r}")
    return dict(zip(conditions, counts, strict=True))


def _power(args: argparse.Namespace, spec: list[str]) -> int:
    from pathlib import Path

    import numpy as np

    from xcook.fileio import write_atomic
    from xcook.study import power
    from xcook.study.results import order_conditions

    out = Path(args.out)
    if args.from_dir:
        pilot = power.read_pilot(args.from_dir)
        source = power.Source("pilot", tuple(order_conditions(list(pilot))), pilot=pilot)
    elif spec:
        from xcook.study.participant import Participant
        from xcook.study.study import simulate, write_outputs

        if not args.participants:
            args.participants = "30"
        aog, design = _design(args, spec)
        effect = _effects(args, list(design.conditions)) if args.effect else {}
        conditions = tuple(design.conditions)
        if effect:  # only control is simulated: the others are control shifted by their effects
            from dataclasses import replace

            design = replace(design, conditions={"control": design.conditions.get("control", 30)})
        if not args.quiet:
            print(f"simulating the pilot: {sum(design.conditions.values())} participants", file=sys.stderr)
        participants: list[Participant] = simulate(aog, design, workers=args.workers, executor=args.executor,
                                                   scheduler=args.scheduler, progress=not args.quiet)
        write_outputs(out / "pilot", participants, design.describe())
        pilot = {}
        for c in design.conditions:
            times = [p.order_times[0] for p in participants if p.condition == c and p.order_times]
            pilot[c] = np.asarray(times, dtype=float)
        source = (power.Source("shift", conditions, pilot=pilot, effect=effect) if effect
                  else power.Source("pilot", conditions, pilot=pilot))
    else:
        conditions = tuple(_conditions_only(args))
        source = power.Source("normal", conditions, effect=_effects(args, list(conditions)),
                              sd=args.sd if args.sd is not None else 1.0)
    result = power.analyse(source, alpha=args.alpha or 0.05, target=args.target or 0.8, reps=args.reps or 5000,
                           seed=args.seed, max_n=args.max_n or 500, design=_sizes(args, list(source.conditions)),
                           pilot_resamples=200 if args.pilot_resamples is None else args.pilot_resamples)
    doc = result.document()
    write_atomic(out / "power.json", json.dumps(doc, indent=2) + "\n")
    write_atomic(out / "power.md", power.markdown(result))
    for fmt, data in power.figure(result).items():
        write_atomic(out / f"power.{fmt}", data)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"wrote {args.out}/: power.json, power.md, power.png/.svg" + (", pilot/" if spec else ""))
    near = result.needed_range()
    needed = (f"{result.needed} per condition" + (f" (Monte Carlo: {near[0]}-{near[1]})" if near else "")
              if result.needed is not None else
              f"not reached up to {result.curve[-1].sizes['mind']} per condition")
    print(f"  {result.target:.0%} power (Tukey mind faster than control, alpha {result.alpha:g}): {needed}")
    if result.design is not None:
        d = result.design
        extra = (f"; with the pilot's uncertainty {result.design_pilot_ci[0]:.2f}-{result.design_pilot_ci[1]:.2f}"
                 if result.design_pilot_ci else "")
        print(f"  design {'/'.join(str(n) for n in d.sizes.values())}: power {d.power:.2f} "
              f"(95% {d.ci[0]:.2f}-{d.ci[1]:.2f}{extra})")
    return 0


def _conditions_only(args: argparse.Namespace) -> list[str]:
    """``--conditions`` for the normal model (no participants to count)."""
    from xcook.runtime.explain import CONDITIONS

    conds = [c.strip() for c in args.conditions.split(",") if c.strip()]
    if any(c not in CONDITIONS for c in conds) or not conds or len(set(conds)) != len(conds):
        args._parser.error(f"--conditions: expected distinct names among {', '.join(CONDITIONS)} "
                           f"(got {args.conditions!r})")
    return conds
