"""The truth audit (issue 24): on every shipped spec and on recipes without phrases, every belief error,
mind and heuristic, level 3: no false statement, no bare "I am waiting.", no repeated sentence, no raw
notation; the mind explains to the humans whose error costs them and not to right-belief ones."""

from __future__ import annotations

from pathlib import Path

import pytest

from xcook.compiler.pipeline import compile_file
from xcook.evaluation.truth import Audit, audit, text_faults
from xcook.runtime.humans import sample_population

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = sorted((ROOT / "specs").glob("*.xcook"))
UNSEEN = [ROOT / "tests" / "data" / n for n in ("deli.xcook", "tea.xcook", "bakery.yaml")]  # no phrases


def test_text_faults_finds_what_an_explanation_must_not_say() -> None:
    assert text_faults("I am waiting. Meanwhile, you are expected to wait.", "none") == ["bare wait"]
    assert text_faults("My goal is X. My goal is X.", "none") == ["repeated"]
    assert text_faults("You can pick up the plate when (at plate1 plate-rack).", "none") == ["raw"]
    assert text_faults("Put lettuce2 down.", "none") == ["raw"]
    assert text_faults("This is arm1.", "none", frozenset({"arm1"})) == []
    assert text_faults("You may think the plate is at the rack, but it is not.", "order") == ["false belief"]
    assert text_faults("You may think the plate is at the rack, but it is not.", "fluent") == []


@pytest.fixture(scope="module")
def audited() -> Audit:
    return audit([compile_file(p).aog for p in [*SHIPPED, *UNSEEN]], sample_population(1, seed=41),
                 ("order", "precondition", "assignment", "fluent", "none"), level=3)


@pytest.mark.slow
@pytest.mark.parametrize("fault", ["repeated", "bare wait", "raw", "false belief", "waiting"])
def test_no_explanation_says_what_is_false_or_unreadable(audited: Audit, fault: str) -> None:
    assert audited.counts["explanations"] > 50
    assert audited.counts[fault] == 0


@pytest.mark.slow
def test_the_mind_explains_to_costly_errors_and_not_to_right_beliefs(audited: Audit) -> None:
    c = audited.counts
    assert c["costly episodes mind"] >= 10 and c["costly caught mind"] >= 0.9 * c["costly episodes mind"]
    assert c["right-belief episodes mind"] >= 8 and c["right-belief told mind"] == 0


@pytest.mark.slow
def test_a_cause_the_explanation_names_is_the_real_one(audited: Audit) -> None:
    """Where the evidence singles out a cause the robot names it, and it is the human's real one (Sec. V's
    three causes; the audit's target 85 %); where it does not, the explanation names none."""
    c = audited.counts
    for kind in ("order", "assignment", "fluent"):
        assert c[f"warranted {kind}"] > 0 and c[f"named {kind}"] > 0
        assert c[f"cause right {kind}"] >= 0.85 * c[f"named {kind}"], kind
    assert sum(c[f"named {k}"] for k in ("order", "assignment", "fluent")) >= 0.5 * sum(
        c[f"warranted {k}"] for k in ("order", "assignment", "fluent"))
