"""Corpus tests: every IPC 2020 HDDL and classical PDDL file parses and checks; the feature tests' plans
validate as the corpus says; HDDL problems compile to AoGs whose Or probabilities sum to 1.

Compiling the largest Transport/Depots problems takes 1-23 s each (see docs/pddl.md), so by default only
problems up to SMALL bytes are compiled, plus Depots p24 (the smallest of those the previous grounder
could not ground); XCOOK_CORPUS_FULL=1 compiles all of them.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from xcook.commands.validate import validate_plan_files
from xcook.compiler import ir
from xcook.compiler.pddl import compile_hddl, load

DATA = Path(__file__).parent / "corpus"
HDDL = DATA / "hddl" / "ipc2020"
CLASSICAL = DATA / "pddl" / "classical"
FEATURES = HDDL / "tests" / "ipc2020-feature-tests"
SMALL = 8000  # 92 of the 119 problems, about 6 s in all
FULL = os.environ.get("XCOOK_CORPUS_FULL") == "1"

pytestmark = pytest.mark.corpus


def _pairs() -> list[tuple[Path, Path | None]]:
    pairs: list[tuple[Path, Path | None]] = []
    for domain in sorted(HDDL.glob("*/*/domain.hddl")) + sorted(CLASSICAL.glob("*/domain.pddl")):
        problems = [p for p in sorted(domain.parent.glob("*.*ddl")) if p.name != domain.name]
        if domain.parent.name == "logistics00" and not FULL:
            problems = problems[::5]  # 200 look-alike problems: a fifth of them (all with XCOOK_CORPUS_FULL=1)
        pairs += [(domain, p) for p in problems]
    for domain in sorted(FEATURES.glob("*-domain.hddl")):
        problem = domain.with_name(domain.name.replace("-domain", ""))
        pairs.append((domain, problem if problem.exists() else None))
    return pairs


PAIRS = _pairs()
HDDL_PAIRS = [(d, p) for d, p in PAIRS if p is not None and p.suffix == ".hddl"]


def test_corpus_is_there() -> None:
    assert len(PAIRS) > 150 and len(HDDL_PAIRS) >= 119


@pytest.mark.parametrize("domain,problem", PAIRS, ids=[str((p or d).relative_to(DATA)) for d, p in PAIRS])
def test_parses_and_checks(domain: Path, problem: Path | None) -> None:
    checked = load(str(domain), str(problem) if problem else None)
    assert not [w for w in checked.warnings if w.severity == "error"]
    if problem is not None:
        assert checked.problem is not None and checked.symbols.objects is not None


PLANS = [("empty-methods-empty-plan", "empty-methods-empty-plan.plan"), ("forall", "forall.plan"),
         ("only-primitive", "only-primitive.plan"), ("sortof", "sortof.hddl")]


@pytest.mark.parametrize("name,plan", PLANS)
def test_feature_plans_validate(name: str, plan: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert validate_plan_files(str(FEATURES / f"{name}-domain.hddl"), str(FEATURES / f"{name}.hddl"),
                               str(FEATURES / "plans" / plan)) == 0
    assert "valid HDDL plan" in capsys.readouterr().out


def test_classical_solutions_validate() -> None:
    for soln in sorted(CLASSICAL.glob("*/*.soln")):
        problem = soln.with_suffix("")
        assert validate_plan_files(str(soln.parent / "domain.pddl"), str(problem), str(soln)) == 0


COMPILE = [(d, p) for d, p in HDDL_PAIRS if FULL or p.stat().st_size <= SMALL or p.name == "p24.hddl"]


@pytest.mark.parametrize("domain,problem", COMPILE, ids=[str(p.relative_to(HDDL)) for _, p in COMPILE])
def test_hddl_problem_compiles(domain: Path, problem: Path) -> None:
    aog = compile_hddl(str(domain), str(problem)).aog
    assert aog.root == "n0" and isinstance(aog.node("n0"), ir.AndNode)
    for n in aog.nodes:
        if isinstance(n, ir.OrNode):
            assert abs(sum(n.probabilities) - 1.0) < 1e-9
    index = aog.index
    assert all(c in index for n in aog.nodes if not isinstance(n, ir.Terminal) for c in n.children)
