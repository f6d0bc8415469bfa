"""QP (3) of the paper: problem records, sensing, and the solvers."""

from .apply import FALLBACKS, Fallback, qp_record, solve_all
from .build import NEIGHBOUR_VELOCITIES, NeighbourVelocity, local_problems, neighbour_sets, obstacle_features
from .certificate import Certificate, DenseQP, certify, dense_qp, row_labels
from .problem import LocalProblem, LocalQPSolver, LocalSolution, QPParams, SolveStatus, VariableLayout
from .step_problems import StepProblems
from .step_solutions import StepSolutions

__all__ = [
    "FALLBACKS", "Fallback", "NEIGHBOUR_VELOCITIES", "NeighbourVelocity",
    "qp_record", "solve_all", "LocalProblem", "LocalQPSolver", "LocalSolution", "QPParams", "SolveStatus",
    "StepProblems", "StepSolutions", "VariableLayout", "local_problems", "neighbour_sets", "obstacle_features",
    "Certificate", "DenseQP", "certify", "dense_qp", "row_labels",
]
# The cvxpy reference solver (reference.qp.cvxpy_ref.CvxpyReferenceSolver) is
# not imported here, so that importing reference does not import cvxpy;
# reference.make_solver("cvxpy") builds it.
