"""Plan validation: PDDL plans are simulated; IPC HDDL plans are executed and their decomposition checked."""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.commands.validate import validate_plan_files
from xcook.diagnostics import Kind, XcookError

DATA = Path(__file__).parent / "data" / "pddl"
MOVE = (str(DATA / "move-domain.pddl"), str(DATA / "move-problem.pddl"))
ROUTE = (str(DATA / "route-domain.hddl"), str(DATA / "route-problem.hddl"))


def errors(domain: str, problem: str, plan: str) -> list[tuple[Kind, int, str]]:
    with pytest.raises(XcookError) as err:
        validate_plan_files(domain, problem, plan)
    return [(d.kind, d.span.line if d.span else 0, d.message) for d in err.value.diagnostics]


def test_valid_pddl_plan(capsys: pytest.CaptureFixture[str]) -> None:
    assert validate_plan_files(*MOVE, str(DATA / "move-good.plan")) == 0
    assert "3 steps executable, the goal holds" in capsys.readouterr().out


def test_first_failing_step_and_missing_fluent() -> None:
    (kind, line, message), = errors(*MOVE, str(DATA / "move-bad.plan"))
    assert kind == Kind.PLAN and line == 2
    assert message.startswith("step 2 (drop ball1 roomb)") and "(at-robot roomb)" in message
    assert "(holding ball1)" not in message  # that one holds after step 1


def test_goal_not_reached() -> None:
    (kind, line, message), = errors(*MOVE, str(DATA / "move-short.plan"))
    assert kind == Kind.PLAN and "goal does not hold" in message and "(at ball1 roomb)" in message
    assert line == 4  # the problem's (:goal ...)


def test_unknown_action_and_bad_arguments(tmp_path: Path) -> None:
    plan = tmp_path / "p.plan"
    plan.write_text("(pick ball1 rooma)\n(fly rooma)\n")
    assert errors(*MOVE, str(plan))[0][:2] == (Kind.UNKNOWN_ACTION, 2)
    plan.write_text("(pick rooma ball1)\n")
    assert errors(*MOVE, str(plan))[0][:2] == (Kind.ARG_TYPE, 1)


def test_valid_hddl_plan(capsys: pytest.CaptureFixture[str]) -> None:
    assert validate_plan_files(*ROUTE, str(DATA / "route-good.plan")) == 0
    assert "valid HDDL plan: 4 steps" in capsys.readouterr().out


def test_hddl_plan_with_an_inexecutable_step() -> None:
    (kind, line, message), = errors(*ROUTE, str(DATA / "route-bad-step.plan"))
    assert kind == Kind.PLAN and line == 4 and "step 3 (stay a)" in message and "(at a)" in message


def test_hddl_plan_with_a_wrong_decomposition() -> None:
    found = errors(*ROUTE, str(DATA / "route-bad-method.plan"))
    assert any(k == Kind.PLAN and line == 10 and "already-there" in m for k, line, m in found)


def test_hddl_plan_violating_an_ordering(tmp_path: Path) -> None:
    text = (DATA / "route-good.plan").read_text().replace("0 visit b c -> both 3 4", "0 visit b c -> both 4 3")
    plan = tmp_path / "p.plan"
    plan.write_text(text)
    assert validate_plan_files(*ROUTE, str(plan)) == 0  # children may be listed in any order
    bad = (DATA / "route-good.plan").read_text().replace("0 visit b c -> both 3 4", "0 visit b c -> both 4 3") \
        .replace("3 get-to b -> drive-last 5 1", "3 get-to b -> already-there 9") \
        .replace("5 get-to a -> already-there 6\n", "")
    bad = bad.replace("6 stay a\n1 drive a b\n8 stay b\n", "1 drive a b\n8 stay b\n9 stay b\n")
    plan.write_text(bad)
    assert any("before" in m for _, _, m in errors(*ROUTE, str(plan)))
