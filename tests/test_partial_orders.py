"""Identical, partially ordered orders with Or nodes (benchmarks/bench_solvers.py's partial-order family
and tests/data/burger_plates.xcook): the joint model over all branches, the symmetry between whole orders
found through the AoG, a capacity-1 station in CP-SAT's redundant constraints - each cross-checked
against the plain models."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.test_cpsat import OPTS, _bench
from xcook.compiler.parse import parse_spec
from xcook.compiler.pipeline import compile_file, compile_spec
from xcook.runtime.follow import follow
from xcook.solvers import Problem, SolveOptions, problem_from_aog, random_problem, validate_schedule
from xcook.solvers.cpsat import solve_cpsat
from xcook.solvers.dp import _models, solve_dp
from xcook.solvers.symmetry import block_chains, swaps_map, symmetry_chains

ROOT = Path(__file__).parent.parent


def _orders(k: int, seed: int, parts: int) -> tuple[object, Problem]:
    text = _bench().partial_order_orders(k, seed, parts)  # type: ignore[attr-defined]
    aog = compile_spec(parse_spec(text, "orders.xcook")).aog
    return aog, problem_from_aog(aog)


def _by_label(problem: Problem, label: str) -> str:
    (tid,) = [t.id for t in problem.tasks if t.label == label and t.step == 0]
    return tid


def test_exclusive_branches_carry_no_precedence() -> None:
    """Fetching plate1 by the human and by the robot never both happen: no precedence between them, so
    the DP plans every branch in one model (one per parse graph before: 2^4 models here)."""
    problem = problem_from_aog(compile_file(ROOT / "tests" / "data" / "burger_plates.xcook").aog)
    option = {t.id: t.option for t in problem.tasks}
    node = {o.id: o.or_node for o in problem.options}
    for a, b in problem.precedences:
        oa, ob = option[a], option[b]
        assert not (oa and ob and oa != ob and node[oa] == node[ob]), (a, b)
    assert len(problem.or_groups()) == 4 and len(_models(problem, [], True)) == 1


def test_whole_orders_are_blocks_found_through_the_aog() -> None:
    _, problem = _orders(3, 1, parts=5)
    items = sorted(o for o in problem.objects if o.startswith("o1i"))
    assert len(items) == 5
    # no task names a whole order (each sub-task names one item): the AoG's parallel subtrees pair them
    whole = {f"o1i{i}": f"o2i{i}" for i in range(5)}
    assert swaps_map(problem, {**whole, **{v: k for k, v in whole.items()}}) is not None
    # an item ordered with others in its dish cannot change orders alone
    tied = [i for i in range(5) if swaps_map(problem, {f"o1i{i}": f"o2i{i}", f"o2i{i}": f"o1i{i}"}) is None]
    assert tied
    chains = [[problem.task(t).label for t in c] for c in block_chains(problem)]
    heads = [c for c in chains if len(c) == 3]
    assert heads, chains
    kind, item = heads[0][0].split()
    assert heads[0] == [f"{kind} o{j}{item[2:]}" for j in (1, 2, 3)]


def test_a_swap_maps_the_or_options_with_the_orders() -> None:
    _, problem = _orders(2, 4, parts=4)
    fetches = [t for t in problem.tasks if t.label.startswith("fetch-by-human o1")]
    assert fetches, [t.label for t in problem.tasks]
    item = fetches[0].label.split()[1]
    other = "o2" + item[2:]
    whole = {f"o1i{i}": f"o2i{i}" for i in range(4)}
    perm = swaps_map(problem, {**whole, **{v: k for k, v in whole.items()}})
    assert perm is not None
    human_1, human_2 = _by_label(problem, f"fetch-by-human {item}"), _by_label(problem, f"fetch-by-human {other}")
    assert perm[human_1] == human_2
    assert problem.task(human_1).option != problem.task(human_2).option  # each order has its own Or node


@pytest.mark.parametrize(("k", "parts"), [(2, 3), (3, 2)])
@pytest.mark.parametrize("seed", range(8))
def test_partial_order_family_solvers_agree(k: int, parts: int, seed: int) -> None:
    """The pruned CP-SAT (block symmetry, the stove as an exclusive group), the plain CP-SAT model and the
    DP prove the same optimum on small instances of the family."""
    aog, problem = _orders(k, seed, parts)
    results = [solve_cpsat(problem, OPTS), solve_cpsat(problem, OPTS, redundant=False), solve_dp(problem, OPTS)]
    for s in results:
        assert validate_schedule(problem, s, aog) is None
        assert s.optimal
    assert len({s.makespan for s in results}) == 1, [s.makespan for s in results]


@pytest.mark.parametrize("seed", range(6))
def test_twins_under_or_nodes_keep_the_optimum(seed: int) -> None:
    """Symmetry that maps Or options (twins in sibling branches) cuts no optimum: pruned DP against the
    unpruned one, CP-SAT against its plain model, with a capacity-1 oven."""
    problem = random_problem(7, seed, or_nodes=2, twins=2, stations=2, resources=1, processes=2, capacity=1)
    pruned, plain = solve_dp(problem, OPTS), solve_dp(problem, OPTS, prune=False)
    cp, cp_plain = solve_cpsat(problem, OPTS), solve_cpsat(problem, OPTS, redundant=False)
    assert pruned.optimal and plain.optimal and cp.optimal and cp_plain.optimal
    assert pruned.makespan == plain.makespan == cp.makespan == cp_plain.makespan
    assert all(validate_schedule(problem, s) is None for s in (pruned, cp))
    assert all(all(problem.task(t).option is None for t in c) for c in symmetry_chains(problem))


def test_the_world_follows_the_plated_burgers() -> None:
    """The recipe of the issue: CP-SAT's schedule (proven in seconds on a quiet machine; how fast:
    benchmarks/bench_solvers.py) is valid and the world runs it to the planned makespan."""
    aog = compile_file(ROOT / "tests" / "data" / "burger_plates.xcook").aog
    problem = problem_from_aog(aog)
    s = solve_cpsat(problem, SolveOptions(time_limit=3, seed=0, workers=2))
    assert validate_schedule(problem, s, aog) is None
    assert len(block_chains(problem)) == 1  # the two burgers, their Or nodes mapped onto each other
    assert len(s.choices) == 4  # who fetches each plate and each bun: decided
    run = follow(problem, s, aog)
    assert run.refused == [] and run.finished and run.end is not None
    assert abs(run.end - s.makespan) <= 1 / s.ticks_per_second + 1e-9
