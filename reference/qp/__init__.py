"""QP (3) of the paper: problem records, sensing, and the solvers."""

from .apply import FALLBACKS, qp_record, solve_all
from .build import NEIGHBOUR_VELOCITIES, local_problems, neighbour_sets, obstacle_features
from .problem import LocalProblem, LocalQPSolver, LocalSolution, QPParams, SolveStatus, VariableLayout

__all__ = [
    "FALLBACKS", "NEIGHBOUR_VELOCITIES", "qp_record", "solve_all", "LocalProblem", "LocalQPSolver", "LocalSolution", "QPParams", "SolveStatus",
    "VariableLayout", "local_problems", "neighbour_sets", "obstacle_features",
]
