"""Plans the world can follow: every schedule both solvers plan for the shipped specs and for random
variants of them (durations, speeds, capacities) is executed by the world (xcook/runtime/world.py)
with the planned durations and travel; no step is refused and the goal holds at the planned makespan,
within a tick."""

from __future__ import annotations

import random
import re
from pathlib import Path

import pytest

from xcook.compiler.parse import parse_spec
from xcook.compiler.pipeline import compile_file, compile_spec
from xcook.runtime.follow import follow
from xcook.solvers import SOLVERS, SolveOptions, problem_from_aog, solve, validate_schedule

ROOT = Path(__file__).parent.parent
SPECS = sorted((ROOT / "specs").glob("*.xcook")) + sorted((ROOT / "specs").glob("*.yaml"))
OPTS = SolveOptions(time_limit=30)


def _check(aog: object) -> dict[str, float]:
    problem = problem_from_aog(aog)  # type: ignore[arg-type]
    spans = {}
    for name in SOLVERS:
        s = solve(problem, name, OPTS)
        assert s.optimal and validate_schedule(problem, s, aog) is None  # type: ignore[arg-type]
        run = follow(problem, s, aog)  # type: ignore[arg-type]
        assert run.refused == [], (name, run.refused)
        assert run.finished and run.end is not None
        assert abs(run.end - s.makespan) <= 1 / s.ticks_per_second + 1e-9, (name, run.end, s.makespan)
        spans[name] = s.makespan
    assert len(set(spans.values())) == 1
    return spans


@pytest.mark.parametrize("spec", SPECS, ids=lambda p: p.name)
def test_the_world_follows_every_shipped_plan(spec: Path) -> None:
    _check(compile_file(spec).aog)


def test_salad_plan_beats_45_s() -> None:
    assert _check(compile_file(ROOT / "specs/salad.xcook").aog)["dp"] < 45.0


def _variant(text: str, seed: int) -> str:
    """Random durations (0.25 s steps), speeds (also ones whose cell time is no whole number of ticks:
    the planner rounds travel up, as the world walks) and capacities."""
    rng = random.Random(seed)
    text = re.sub(r":duration [0-9.]+", lambda m: f":duration {rng.randint(2, 16) / 4:g}", text)
    text = re.sub(r"\((human|robot) ([0-9.]+)\)", lambda m: f"({m.group(1)} {rng.randint(2, 16) / 4:g})", text)
    speeds = [0.5, 0.7, 0.8, 0.9, 1.0, 1.2, 1.25, 2.0]
    text = re.sub(r":speed [0-9.]+", lambda m: f":speed {rng.choice(speeds):g}", text)
    return re.sub(r":capacity [0-9]+", lambda m: f":capacity {rng.choice([1, 2])}", text)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("spec", ["salad.xcook", "burger.xcook", "apple_juice.xcook"])
def test_the_world_follows_plans_of_random_variants(spec: str, seed: int) -> None:
    text = _variant((ROOT / "specs" / spec).read_text(), seed)
    _check(compile_spec(parse_spec(text, spec)).aog)


def test_a_passive_process_frees_its_agent_and_the_grill_runs_one_at_a_time() -> None:
    aog = compile_file(ROOT / "specs/burger.xcook").aog
    problem = problem_from_aog(aog)
    grills = [t for t in problem.tasks if t.process]
    assert len(grills) == 2 and all(t.station_use == "grill" and t.process == 800 for t in grills)
    assert all(set(t.duration.values()) == {0} for t in grills)  # the cook only starts it
    s = solve(problem, "dp", OPTS)
    runs = sorted((st.start, st.ready) for sl in s.agents.values() for x in sl for st in x.steps
                  if st.id in {t.id for t in grills})
    assert runs[0][1] <= runs[1][0]  # capacity 1: the second patty grills after the first
    # the cook does something else while the patty grills
    cook, slot = next((a, x) for a, row in s.agents.items() for x in row if x.steps and x.steps[-1].id == grills[0].id)
    busy = [x for x in s.agents[cook] if x.start < slot.steps[-1].ready and x.start > slot.steps[-1].start]
    other = [x for row in s.agents.values() for x in row if slot.steps[-1].start < x.start < slot.steps[-1].ready]
    assert busy or other
