"""Start-up: a command imports its own module and the libraries it uses, nothing else; the parser tables are
cached on disk and a bad cache file is ignored. (The start-up times are measured by
benchmarks/bench_startup.py, not here.)"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from xcook.cli import COMMANDS

ROOT = Path(__file__).resolve().parent.parent
SALAD = str(ROOT / "specs" / "salad.xcook")
VISITALL = ROOT / "tests" / "corpus" / "pddl" / "classical" / "visitall-sat14-strips"
HEAVY = ("ortools", "scipy", "pandas", "numpy", "networkx", "matplotlib", "yaml")


def imported(args: list[str], cache: Path,
             out: Path | None = None) -> tuple[set[str], subprocess.CompletedProcess[str]]:
    """The modules loaded when ``xcook ARGS`` exits (``sys.modules``) and the finished process; the parser
    cache in ``cache``, the module list written to ``out`` (default: beside ``cache``)."""
    out = out or cache.parent / f"{cache.name}-modules.txt"
    code = ("import atexit, sys\n"
            f"atexit.register(lambda: open({str(out)!r}, 'w').write('\\n'.join(sorted(sys.modules))))\n"
            "from xcook.cli import main\n"
            "sys.exit(main(sys.argv[1:]))\n")
    env = {**os.environ, "XCOOK_CACHE": str(cache)}
    proc = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=env, cwd=ROOT,
                          timeout=120)
    return set(out.read_text().split()), proc


def heavy(names: set[str]) -> list[str]:
    return sorted(n for n in names if n.split(".")[0] in HEAVY)


def commands(names: set[str]) -> list[str]:
    """The command modules among ``names`` (helpers such as xcook.commands.args are not commands)."""
    modules = {f"xcook.commands.{module}" for module, _ in COMMANDS.values()}
    return sorted(n for n in names if n in modules)


@pytest.mark.parametrize("args", [["--version"], ["--help"]])
def test_version_and_help_import_no_command(args: list[str], tmp_path: Path) -> None:
    names, proc = imported(args, tmp_path)
    assert proc.returncode == 0 and proc.stdout.startswith(("xcook ", "usage: xcook"))
    assert not [n for n in names if n.startswith(("xcook.commands.", "xcook.compiler", "pydantic", "lark"))]
    assert heavy(names) == []


def test_check_imports_only_the_compiler(tmp_path: Path) -> None:
    names, proc = imported(["check", SALAD], tmp_path)
    assert proc.returncode == 0 and "ok" in proc.stdout
    assert heavy(names) == []
    assert commands(names) == ["xcook.commands.check"]
    assert not [n for n in names if n.startswith(("xcook.solvers", "xcook.runtime", "xcook.evaluation",
                                                   "xcook.logs", "xcook.render"))]


def test_check_of_a_pddl_problem_imports_no_heavy_library(tmp_path: Path) -> None:
    names, proc = imported(["check", str(VISITALL / "domain.pddl"), str(VISITALL / "pfile65.pddl")], tmp_path)
    assert proc.returncode == 0 and "ok: PDDL problem" in proc.stdout
    assert heavy(names) == []


def test_plan_with_dp_does_not_import_or_tools(tmp_path: Path) -> None:
    names, proc = imported(["plan", SALAD, "--solver", "dp"], tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "xcook.solvers.dp" in names
    assert not [n for n in names if n.startswith(("ortools", "xcook.solvers.cpsat", "scipy", "pandas"))]


def test_subcommand_help_is_complete(tmp_path: Path) -> None:
    """Only the chosen command is configured, and its --help lists its options."""
    names, proc = imported(["plan", "--help"], tmp_path)
    assert proc.returncode == 0 and "--solver {dp,cpsat,both,htn}" in proc.stdout
    assert commands(names) == ["xcook.commands.plan"]
    _, bad = imported(["nonsense"], tmp_path)
    assert bad.returncode == 2 and "invalid choice: 'nonsense'" in bad.stderr


def test_parser_tables_are_cached_and_a_bad_cache_is_ignored(tmp_path: Path) -> None:
    _, first = imported(["check", SALAD], tmp_path)
    assert first.returncode == 0
    (cache,) = tmp_path.glob("xcook-lark*.cache")
    assert cache.stat().st_size > 1000
    cache.write_bytes(b"garbage\n" + os.urandom(200))  # another version, a truncated write, ...
    _, again = imported(["check", SALAD], tmp_path)
    assert again.returncode == 0 and "ok" in again.stdout and "Traceback" not in again.stderr
    assert cache.read_bytes()[:7] != b"garbage"  # rebuilt and rewritten


def test_an_unwritable_cache_folder_does_not_stop_xcook(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    _, proc = imported(["check", SALAD], blocker / "cache", tmp_path / "modules.txt")
    assert proc.returncode == 0 and "ok" in proc.stdout and "Traceback" not in proc.stderr
