"""HDDL problems dp and cpsat cannot plan (shared, recursive AoGs) get a plan from the htn search, checked
by the independent IPC plan validator."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.test_pddl_compile import ROUTE
from xcook.cli import main
from xcook.commands.validate import validate_plan_files
from xcook.compiler.pddl.pipeline import ground_hddl
from xcook.solvers.htn import search

IPC = Path(__file__).parent / "corpus" / "hddl" / "ipc2020"


def test_route_plan_is_valid_and_written_in_the_ipc_format(tmp_path: Path,
                                                          capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", *ROUTE]) == 0  # the default: dp, which cannot plan this AoG, so htn
    captured = capsys.readouterr()
    assert "shares task instances or recurses" in captured.err and "searching with htn" in captured.err
    assert captured.out.startswith("htn: 4 actions") and "valid" in captured.out
    out = tmp_path / "route.plan"
    assert main(["plan", *ROUTE, "--ipc-plan", str(out)]) == 0
    text = out.read_text()
    assert text.startswith("==>\n") and text.endswith("<==\n") and "root " in text
    steps = [line.split(" ", 1)[1] for line in text.splitlines()[1:5]]
    assert steps == ["stay a", "drive a b", "stay b", "drive b c"]  # visit b c: get-to b, then get-to c
    assert validate_plan_files(*ROUTE, str(out)) == 0


def test_json_document(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", *ROUTE, "--solver", "htn", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)["htn"]
    assert doc["valid"] and doc["actions"] == 4 and doc["makespan"] == 4.0 and doc["plan"].startswith("==>")


def test_no_plan_is_reported(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Roads a->b and b->c only: after (get-to b) nothing leads back to a, although (at a) is reachable
    (it holds initially), so the grounding keeps the decomposition and the search must exhaust it."""
    problem = tmp_path / "p.hddl"
    problem.write_text(Path(ROUTE[1]).read_text().replace("(visit b c)", "(visit b a)").replace("(road b a)", ""))
    g = ground_hddl(ROUTE[0], str(problem))
    assert search(g.checked.symbols, g.grounding, g.init) is None
    assert main(["plan", ROUTE[0], str(problem), "--solver", "htn"]) == 1
    assert "has no plan" in capsys.readouterr().err


def test_htn_needs_hddl(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", "specs/salad.xcook", "--solver", "htn"]) == 2
    assert "need an HDDL domain and problem" in capsys.readouterr().err


def test_an_explicit_joint_solver_says_what_to_use(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", *ROUTE, "--solver", "dp"]) == 1
    assert "--solver htn" in capsys.readouterr().err


CASES = [("total-order/Depots", f"p{n:02d}") for n in (1, 5, 10, 15, 20, 24)] + \
    [("total-order/Transport", f"pfile{n:02d}") for n in (1, 5, 10)] + \
    [("partial-order/Transport", f"pfile{n:02d}") for n in (1, 10)]


@pytest.mark.corpus
@pytest.mark.parametrize("folder,name", CASES, ids=[f"{f}/{n}" for f, n in CASES])
def test_ipc_plans_validate(folder: str, name: str, tmp_path: Path) -> None:
    domain, problem = str(IPC / folder / "domain.hddl"), str(IPC / folder / f"{name}.hddl")
    out = tmp_path / "p.plan"
    assert main(["plan", domain, problem, "--ipc-plan", str(out), "--time-limit", "60"]) == 0
    assert validate_plan_files(domain, problem, str(out)) == 0
