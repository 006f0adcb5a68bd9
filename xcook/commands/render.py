"""``xcook render SPEC [PROBLEM] --view aog|layout|parse-graph|schedule -o OUT.svg|.png|.pdf|.dot``."""

from __future__ import annotations

import argparse

from xcook.compiler.pipeline import compile_paths
from xcook.diagnostics import Kind, XcookError
from xcook.render.aog import aog_dot
from xcook.render.dot import write_picture
from xcook.render.layout import layout_dot

VIEWS = ("aog", "layout", "parse-graph", "schedule")


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="+", metavar="SPEC", help="a spec, or an HDDL domain and problem")
    p.add_argument("--view", choices=VIEWS, default="aog", help="what to draw (default: aog)")
    p.add_argument("-o", "--output", metavar="OUT", required=True, help="OUT.svg, .png, .pdf or .dot")
    p.add_argument("--no-fluents", action="store_true", help="aog: leave the fluent changes out")
    p.add_argument("--solver", default="dp", help="parse-graph/schedule: the solver that plans (default: dp)")
    p.add_argument("--schedule", metavar="JSON", help="schedule: draw this schedule instead of planning")


def run(args: argparse.Namespace) -> int:
    aog = compile_paths(args.spec).aog
    if args.view == "aog":
        write_picture(aog_dot(aog, fluents=not args.no_fluents, title=aog.name), args.output)
    elif args.view == "layout":
        if not aog.layout.rows:
            raise XcookError(f"{args.spec[0]}: this spec has no layout to draw", Kind.BAD_VALUE)
        write_picture(layout_dot(aog), args.output)
    else:
        from xcook.render.plans import render_plan_view

        render_plan_view(aog, args.view, args.output, solver=args.solver, schedule_path=args.schedule)
    return 0
