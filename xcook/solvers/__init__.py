"""Joint task planning over the compiled STC-AoG: the DP and CP-SAT solvers, the validator."""

from xcook.solvers.extract import problem_from_aog
from xcook.solvers.options import SolveOptions
from xcook.solvers.problem import Problem, Task, random_problem
from xcook.solvers.registry import SOLVERS, Solver, plan, solve
from xcook.solvers.schedule import Schedule, Slot
from xcook.solvers.state import Commitment, WorldState
from xcook.solvers.validate import Violation, validate_schedule, validate_schedule_cli

__all__ = ["SOLVERS", "Commitment", "Problem", "Schedule", "Slot", "SolveOptions", "Solver", "Task",
           "Violation", "WorldState", "plan", "problem_from_aog", "random_problem", "solve",
           "validate_schedule", "validate_schedule_cli"]
