"""The command line: thin, it parses arguments and calls library functions.

Exit codes: 0 success; 1 the input is wrong (diagnostics printed); 2 the command line is wrong.
Each command is a module in ``xcook.commands`` with ``configure(parser)`` and ``run(args) -> int``. Only the
module of the command that runs is imported (``xcook --version`` and ``xcook --help`` import none), and the
command modules import heavy libraries (OR-Tools, SciPy, pandas) only inside the functions that use them,
so start-up costs what the command needs.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import io
import math
import os
import sys
from collections.abc import Sequence

from xcook.diagnostics import XcookError
from xcook.fileio import remove_on_signals
from xcook.inputs import ENV_LIMIT, set_limit_override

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
    "fit": ("fit", "fit the mind model to recorded logs: parameters by maximum likelihood, tables counted"),
    "run": ("run", "run one simulated episode: robot mind, human mind inference, explanations"),
    "serve": ("serve", "the online user study: the cooking game in the browser, with a study database"),
    "export": ("export", "a study database as xcook logs (one per session) and survey CSV"),
    "study": ("study", "between-subject studies: simulated participants or recorded logs, ANOVA and Tukey HSD"),
}


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("xcook")
    except PackageNotFoundError:
        return "unknown"


class _Version(argparse.Action):
    """``--version``: like argparse's, but looks the version up only when asked (importlib.metadata is slow)."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object,
                 option_string: str | None = None) -> None:
        print(f"xcook {_version()}")
        parser.exit()


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; only ``command``'s own options are configured (None: every command's)."""
    parser = argparse.ArgumentParser(
        prog="xcook",
        description="xcook: compile recipe specs into And-Or graphs, plan who does what, run the robot's mind.",
        epilog="exit codes: 0 success, 1 bad input (diagnostics on stderr), 2 bad command line",
    )
    parser.add_argument("--version", action=_Version, nargs=0, help="show program's version number and exit")
    parser.add_argument("--max-input-mb", type=_megabytes, default=None, metavar="MB",
                        help=f"raise the size limit of every input file to MB megabytes (also ${ENV_LIMIT}; the "
                        "defaults are in docs/reliability.md)")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        if command is None or command == name:
            mod = importlib.import_module(f"xcook.commands.{module}")
            mod.configure(p)
            p.set_defaults(_run=mod.run)
    return parser


def _command(argv: Sequence[str]) -> str:
    """The command named on the command line: its first argument that is neither an option nor the value of
    ``--max-input-mb`` ('' if none)."""
    args = iter(argv)
    for a in args:
        if a == "--max-input-mb":
            next(args, None)
        elif not a.startswith("-"):
            return a
    return ""


def _megabytes(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"expected a positive number of megabytes, not {text[:40]!r}")
    return value


class _ClosedStream(io.TextIOBase):
    """Stands in for a standard output that was closed before xcook started (``>&-``)."""

    def write(self, s: str) -> int:
        raise OSError(errno.EBADF, "standard output is closed")


def _detach_stdout() -> None:
    """Point standard output at /dev/null so that the interpreter's final flush cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, 1)
        os.close(devnull)
    except OSError:
        pass
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives until exit


def main(argv: Sequence[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command(argv))
    args = parser.parse_args(argv)
    set_limit_override(args.max_input_mb)
    remove_on_signals()
    if sys.stdout is None:
        sys.stdout = _ClosedStream()
    try:
        code: int = args._run(args)
        sys.stdout.flush()
        return code
    except XcookError as err:
        print(err.render(), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except RecursionError:  # a reader without its own bound met deeper nesting than Python's stack allows
        print("xcook: error: the input is nested too deeply to process", file=sys.stderr)
        return 1
    except BrokenPipeError:
        _detach_stdout()
        return 0
    except OSError as err:
        if err.filename is not None:  # a file no boundary turned into a diagnostic
            print(f"{err.filename}: error: {err.strerror or err}", file=sys.stderr)
            return 1
        # writing to standard output failed: closed, or a full device
        print(f"xcook: error: cannot write to standard output: {err.strerror or err}", file=sys.stderr)
        _detach_stdout()
        return 1


if __name__ == "__main__":
    sys.exit(main())
