"""The command line: thin, it parses arguments and calls library functions.

Exit codes: 0 success; 1 the input is wrong (diagnostics printed); 2 the command line is wrong.
Each command is a module in ``xcook.commands`` with ``configure(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from xcook.diagnostics import XcookError

# command name -> (module in xcook.commands, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("check", "parse and validate specs, PDDL or HDDL files; print diagnostics"),
    "compile": ("compile", "compile a spec to the AoG IR as JSON"),
    "plan": ("plan", "the optimal joint schedule: dp, cpsat, or both cross-checked"),
    "validate": ("validate", "check a schedule, or a PDDL/HDDL plan, against the spec or domain and problem"),
    "fmt": ("fmt", "print a spec in canonical form"),
    "schema": ("schema", "print the JSON Schema of the YAML spec format"),
    "render": ("render", "draw the AoG, the layout, a parse graph or a schedule"),
    "data": ("data", "obtain public data sets (xcook data fetch overcooked)"),
    "import": ("importer", "convert Overcooked-AI human trials into xcook specs and logs"),
    "replay": ("replay", "run the human mind inference over a recorded log"),
    "evaluate": ("evaluate", "score next-interaction predictions on human logs beside baselines"),
    "fit": ("fit", "fit inference parameters (T, switching, window) to logs by maximum likelihood"),
    "run": ("run", "run one simulated episode: robot mind, human mind inference, explanations"),
    "study": ("study", "between-subject studies: simulated participants or recorded logs, ANOVA and Tukey HSD"),
}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("xcook")
    except PackageNotFoundError:
        return "unknown"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="xcook",
        description="xcook: compile recipe specs into And-Or graphs, plan who does what, run the robot's mind.",
        epilog="exit codes: 0 success, 1 bad input (diagnostics on stderr), 2 bad command line",
    )
    parser.add_argument("--version", action="version", version=f"xcook {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        mod = importlib.import_module(f"xcook.commands.{module}")
        mod.configure(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        code: int = args._run(args)
        return code
    except XcookError as err:
        print(err.render(), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
