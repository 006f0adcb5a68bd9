"""``make demo``: the main job on the bundled specs, written into build/demo/ with a short summary.

Usage: python -m xcook.demo SPECS_DIR OUT_DIR
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

from xcook.compiler import compile_file
from xcook.compiler.emit import aog_json
from xcook.compiler.ir import AndNode, AoG
from xcook.diagnostics import XcookError
from xcook.fileio import write_atomic
from xcook.render.aog import aog_dot
from xcook.render.dot import write_picture
from xcook.render.layout import layout_dot

Step = Callable[[Path, AoG, Path], list[str]]


def compile_and_render(spec: Path, aog: AoG, out: Path) -> list[str]:
    write_atomic(out / f"{spec.stem}.aog.json", aog_json(aog))
    write_picture(aog_dot(aog, title=aog.name), str(out / f"{spec.stem}.aog.svg"))
    write_picture(layout_dot(aog), str(out / f"{spec.stem}.layout.svg"))
    subtasks = sum(1 for n in aog.nodes if isinstance(n, AndNode) and n.subtask)
    return [f"AoG: {len(aog.nodes)} nodes, {subtasks} sub-tasks, {len(aog.terminals())} actions "
            f"-> {spec.stem}.aog.json, {spec.stem}.aog.svg, {spec.stem}.layout.svg"]


def plan_both(spec: Path, aog: AoG, out: Path) -> list[str]:
    """Plan with every solver, validate each schedule, draw the DP's Gantt chart and pg^r."""
    from xcook.render.gantt import gantt_dot
    from xcook.solvers import SOLVERS, SolveOptions, problem_from_aog, solve, validate_schedule

    problem = problem_from_aog(aog)
    schedules = {name: solve(problem, name, SolveOptions(time_limit=30.0)) for name in SOLVERS}
    lines = []
    for name, sch in schedules.items():
        violation = validate_schedule(problem, sch, aog)
        if violation is not None:
            raise XcookError(f"{spec}: the {name} schedule is invalid: {violation}")
        write_atomic(out / f"{spec.stem}.{name}.schedule.json", sch.model_dump_json(indent=2))
        lines.append(f"plan ({name}): makespan {sch.makespan:g} s, {'optimal' if sch.optimal else 'feasible'}, "
                     f"{sch.seconds:.2f} s -> {spec.stem}.{name}.schedule.json")
    makespans = {s.makespan for s in schedules.values()}
    if len(makespans) != 1:
        raise XcookError(f"{spec}: the solvers disagree: " + ", ".join(f"{n} {s.makespan:g}" for n, s in
                                                                       schedules.items()))
    best = schedules["dp"]
    write_picture(gantt_dot(best, aog), str(out / f"{spec.stem}.gantt.svg"))
    title = f"{aog.name}: the robot's parse graph pg^r"
    write_picture(aog_dot(aog, parse_graph=set(best.parse_graph), title=title),
                  str(out / f"{spec.stem}.parse-graph.svg"))
    lines.append(f"solvers agree; -> {spec.stem}.gantt.svg, {spec.stem}.parse-graph.svg")
    return lines


def mind_episode(spec: Path, aog: AoG, out: Path) -> list[str]:
    """One simulated mind-modelling episode (apple juice only: it is the paper's experiment task)."""
    if spec.stem != "apple_juice":
        return []
    from xcook.render.diff import write_report
    from xcook.runtime.episode import Episode, EpisodeConfig, play
    from xcook.runtime.humans import HumanTraits
    from xcook.runtime.mind import default_planner

    config = EpisodeConfig(condition="mind", seed=1, traits=HumanTraits(error="assignment"))
    log, report = out / f"{spec.stem}.mind.log.jsonl", out / f"{spec.stem}.mind.report"
    ep = Episode(aog, config, default_planner(seed=config.seed), spec=str(spec))
    summary = play(ep, log=str(log))
    write_report(aog, ep.pictures(), report, {"spec": ep.spec, "condition": config.condition, "seed": config.seed})
    write_atomic(out / f"{spec.stem}.mind.summary.json", summary.model_dump_json(indent=2))
    orders = ", ".join(f"{t:.1f} s" for t in summary.order_times)
    return [f"run (mind, simulated human with a wrong belief): orders at {orders}, "
            f"{len(summary.explanations)} explanations, {summary.replans} replans",
            *[f"  at {e.time:.1f} s: {e.text}" for e in summary.explanations[:3]],
            f"-> {log.name}, {spec.stem}.mind.summary.json, {report.name}/"]


STEPS: list[Step] = [compile_and_render, plan_both, mind_episode]


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    specs_dir, out = Path(args[0] if args else "specs"), Path(args[1] if len(args) > 1 else "build/demo")
    specs = sorted(p for p in specs_dir.iterdir() if p.suffix == ".xcook")
    out.mkdir(parents=True, exist_ok=True)
    print(f"xcook demo: {len(specs)} specs from {specs_dir}/ into {out}/")
    failed = False
    for spec in specs:
        t0 = time.perf_counter()
        try:
            aog = compile_file(spec).aog
            lines = [line for step in STEPS for line in step(spec, aog, out)]
        except XcookError as err:
            print(err.render(), file=sys.stderr)
            failed = True
            continue
        print(f"  {spec.name} ({time.perf_counter() - t0:.1f} s)")
        for line in lines:
            print(f"    {line}")
    if not failed:
        print(f"done: {len(list(out.iterdir()))} files in {out}/ (pictures: {out}/*.svg)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
