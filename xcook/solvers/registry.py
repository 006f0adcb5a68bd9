"""The solver registry: one signature, ``solve(problem, options) -> Schedule``; the CLI's choices."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from xcook.compiler import ir
from xcook.diagnostics import Kind, XcookError
from xcook.solvers.dp import solve_dp
from xcook.solvers.extract import problem_from_aog
from xcook.solvers.options import SolveOptions
from xcook.solvers.problem import Problem
from xcook.solvers.schedule import Schedule
from xcook.solvers.state import Commitment, WorldState

Solver = Callable[[Problem, SolveOptions], Schedule]


def solve_cpsat(problem: Problem, options: SolveOptions) -> Schedule:
    """:func:`xcook.solvers.cpsat.solve_cpsat`, importing OR-Tools (about 0.4 s) only when CP-SAT runs."""
    from xcook.solvers.cpsat import solve_cpsat as cpsat

    return cpsat(problem, options)


SOLVERS: dict[str, Solver] = {
    "dp": solve_dp,
    "cpsat": solve_cpsat,
}


def solve(problem: Problem, solver: str = "dp", options: SolveOptions | None = None) -> Schedule:
    if solver not in SOLVERS:
        raise XcookError(f"unknown solver '{solver}' (choose from {', '.join(SOLVERS)})", Kind.BAD_VALUE)
    return SOLVERS[solver](problem, options or SolveOptions())


def plan(aog: ir.AoG, solver: str = "dp", state: WorldState | None = None,
         commitments: Sequence[Commitment] = (), time_limit: float = 10.0, seed: int = 0,
         workers: int = 2) -> Schedule:
    """The optimal joint schedule of ``aog`` from ``state`` (default: the start) with commitments."""
    problem = problem_from_aog(aog, state, commitments)
    return solve(problem, solver, SolveOptions(time_limit=time_limit, seed=seed, workers=workers))
