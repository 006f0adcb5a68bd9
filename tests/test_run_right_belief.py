"""Every shipped spec runs to its goal under every condition with a right-belief human (issue 13):
``xcook run SPEC --condition C --belief none`` exits 0."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from xcook.cli import main
from xcook.runtime.explain import CONDITIONS

SPECS = sorted((Path(__file__).parents[1] / "specs").glob("*.xcook"))


@pytest.mark.parametrize("spec", SPECS, ids=lambda p: p.stem)
@pytest.mark.parametrize("condition", CONDITIONS)
def test_a_right_belief_human_reaches_the_goal(spec: Path, condition: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["run", str(spec), "--condition", condition, "--belief", "none", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0, summary["reason"]
    assert summary["success"] and summary["outcome"] == "goal reached"
    assert summary["human"]["error"] == "none"


@pytest.mark.parametrize("seed", [0, 1, 2004486211])
def test_without_explanations_a_wrong_assignment_belief_is_worked_out(seed: int,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """Control never explains: a human who believes the robot does its sub-task (the robot cannot: the
    apple juice's workspaces are separate) waits, sees nobody working, and does it itself."""
    spec = Path(__file__).parents[1] / "specs" / "apple_juice.xcook"
    code = main(["run", str(spec), "--condition", "control", "--belief", "assignment", "--seed", str(seed),
                 "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0, summary["reason"]
    assert summary["outcome"] == "goal reached" and len(summary["order_times"]) == 2
