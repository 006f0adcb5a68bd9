"""The PDDL/HDDL commands through xcook.cli.main: check, compile, validate; exit codes and diagnostics."""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.cli import main

DATA = Path(__file__).parent / "data" / "pddl"
MOVE = [str(DATA / "move-domain.pddl"), str(DATA / "move-problem.pddl")]
ROUTE = [str(DATA / "route-domain.hddl"), str(DATA / "route-problem.hddl")]


def test_check_ok(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", *MOVE, *ROUTE]) == 0
    out = capsys.readouterr().out
    assert "move-problem.pddl: ok: PDDL problem" in out and "route-problem.hddl: ok: HDDL problem" in out


def test_check_reports_every_error_with_position(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "p.pddl"
    bad.write_text("(define (problem q) (:domain move)\n (:objects a - room)\n (:init (at-robot b) (fre))\n"
                   " (:goal (at-robot a)))\n")
    assert main(["check", MOVE[0], str(bad)]) == 1
    err = capsys.readouterr().err
    assert f"{bad}:3:19: error: 'b' is not a declared object" in err
    assert f"{bad}:3:23: error: predicate 'fre' is not declared" in err
    assert "Traceback" not in err


def test_check_warns_on_domain_name_mismatch(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    prob = tmp_path / "p.pddl"
    prob.write_text(Path(MOVE[1]).read_text().replace("(:domain move)", "(:domain moves)"))
    assert main(["check", MOVE[0], str(prob)]) == 0
    assert "warning: problem 'move-1' names domain 'moves'" in capsys.readouterr().err


def test_validate_exit_codes(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["validate", *MOVE, str(DATA / "move-good.plan")]) == 0
    assert main(["validate", *MOVE, str(DATA / "move-bad.plan")]) == 1
    assert "move-bad.plan:2:2: error: step 2 (drop ball1 roomb)" in capsys.readouterr().err
    assert main(["validate", *ROUTE, str(DATA / "route-good.plan")]) == 0
    assert main(["validate", MOVE[0]]) == 2


def test_syntax_error_is_a_diagnostic(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    dom = tmp_path / "d.pddl"
    dom.write_text("(define (domain x)\n  (:predicates (p)\n")
    assert main(["check", str(dom)]) == 1
    assert f"{dom}:2:19: error: unexpected end of the file" in capsys.readouterr().err
