"""``xcook render SPEC [PROBLEM] --view aog|layout|parse-graph|schedule -o OUT.svg|.png|.pdf|.dot``."""

from __future__ import annotations

import argparse
import sys

from xcook.commands import args as A
from xcook.compiler import ir
from xcook.compiler.pipeline import compile_paths
from xcook.diagnostics import Kind, XcookError
from xcook.render.aog import aog_dot
from xcook.render.dot import write_picture
from xcook.render.layout import layout_dot
from xcook.render.summary import DEFAULT_MAX_NODES, subtree, summarise, summary_dot
from xcook.solvers import SOLVERS

VIEWS = ("aog", "layout", "parse-graph", "schedule")


def configure(p: argparse.ArgumentParser) -> None:
    p.add_argument("spec", nargs="+", metavar="SPEC", help="a spec, or an HDDL domain and problem")
    p.add_argument("--view", choices=VIEWS, default="aog", help="what to draw (default: aog)")
    p.add_argument("-o", "--output", metavar="OUT", required=True, help="OUT.svg, .png, .pdf or .dot")
    p.add_argument("--no-fluents", action="store_true", help="aog: leave the fluent changes out")
    p.add_argument("--solver", choices=list(SOLVERS), default="dp",
                   help="parse-graph/schedule: the solver that plans (default: dp)")
    p.add_argument("--schedule", metavar="JSON", help="schedule: draw this schedule instead of planning")
    p.add_argument("--max-nodes", type=A.integer(0), default=DEFAULT_MAX_NODES, metavar="N",
                   help=f"aog: above N nodes draw a summary, one node per task/method/action (default: "
                   f"{DEFAULT_MAX_NODES}; 0: never)")
    p.add_argument("--root", metavar="NODE_ID", help="aog: draw only the sub-tree below this node (e.g. n12)")
    p.add_argument("--depth", type=A.integer(0), metavar="K",
                   help="aog: draw only K child levels (below --root or the root)")


def run(args: argparse.Namespace) -> int:
    aog = compile_paths(args.spec).aog
    if args.view == "aog":
        write_picture(_aog_picture(aog, args), args.output)
    elif args.view == "layout":
        if not aog.layout.rows:
            raise XcookError(f"{args.spec[0]}: this spec has no layout to draw", Kind.BAD_VALUE)
        write_picture(layout_dot(aog), args.output)
    elif args.root is not None or args.depth is not None:
        raise XcookError("--root and --depth apply to --view aog only", Kind.BAD_VALUE)
    else:
        from xcook.render.plans import render_plan_view

        render_plan_view(aog, args.view, args.output, solver=args.solver, schedule_path=args.schedule,
                         spec_path=args.spec[-1])
    return 0


def _aog_picture(aog: ir.AoG, args: argparse.Namespace) -> str:
    title = aog.name
    if args.root is not None or args.depth is not None:
        aog = subtree(aog, args.root, args.depth)
        title = f"{aog.name}: {len(aog.nodes)} nodes below {aog.root}" + (f", depth {args.depth}" if args.depth
                                                                            is not None else "")
    if 0 < args.max_nodes < len(aog.nodes):
        summary = summarise(aog)
        print(f"xcook render: {len(aog.nodes)} nodes > --max-nodes {args.max_nodes}: drawing a summary of "
              f"{len(summary.groups)} groups (--root ID --depth K draws a sub-tree in full)", file=sys.stderr)
        return summary_dot(summary, title=title)
    return aog_dot(aog, fluents=not args.no_fluents, title=title)
