"""Apply a local-QP solver to every agent of one step, with the documented
fallback for failed solves (A13) and one ``qp.csv`` record per solve."""

from __future__ import annotations

import enum
import math
from typing import Any, Sequence

import numpy as np

from .problem import LocalProblem, LocalQPSolver, LocalSolution, SolveStatus
from .step_problems import problem_agents, problem_counts
from .step_solutions import StepSolutions, solution_sequence

__all__ = ["Fallback", "FALLBACKS", "solve_all", "qp_record"]


class Fallback(enum.StrEnum):
    """The input of an agent whose solve failed (A13); equal to its value string."""

    STOP = "stop"
    """Zero input: the agent stops."""
    PREVIOUS = "previous"
    """The input the agent applied at the previous step."""


FALLBACKS = tuple(f.value for f in Fallback)
"""The values of :class:`Fallback`, in its order."""

_OPTIMAL = SolveStatus.OPTIMAL.value


def qp_record(problem: LocalProblem, solution: LocalSolution, applied: np.ndarray, fallback: bool) -> dict[str, Any]:
    """The ``qp.csv`` row of one solve (without the step)."""
    return _record(problem.agent, (problem.n_obstacles, problem.n_neighbours, problem.n_connected),
                   solution.status.value, solution.objective, solution.solve_time,
                   None if solution.z is None else solution.z.tolist(), np.asarray(applied, dtype=float).tolist(),
                   fallback)


def _record(agent: int, counts: Sequence[int], status: str, objective: float, solve_time: float,
            z: list[float] | None, applied: Sequence[float], fallback: bool) -> dict[str, Any]:
    """:func:`qp_record` of agent ``agent``'s problem with (m, n, c) = ``counts``, from the answer's
    status value, objective, solve time and z (None: no z), and the applied (v, omega)."""
    # z holds u, every alpha, then delta (``VariableLayout``), whatever the counts
    alpha_min, alpha_max = _value_range([] if z is None else z[2:-2])
    delta_p, delta_theta = (math.nan, math.nan) if z is None else z[-2:]
    v, omega = applied
    m, n, c = counts
    return {
        "agent": agent,
        "status": status,
        "objective": float(objective),
        "solve_time": float(solve_time),
        "fallback": int(fallback),
        "v": v,
        "omega": omega,
        "n_neighbours": n,
        "n_connected": c,
        "n_obstacles": m,
        "delta_p": delta_p,
        "delta_theta": delta_theta,
        "alpha_min": alpha_min,
        "alpha_max": alpha_max,
    }


def _value_range(values: list[float]) -> tuple[float, float]:
    """(min, max) of ``values`` as NumPy's ``min``/``max`` give them: NaN when one is NaN or there is none."""
    if not values or any(map(math.isnan, values)):
        return math.nan, math.nan
    return min(values), max(values)


def solve_all(
    solver: LocalQPSolver, problems: Sequence[LocalProblem], *, fallback: Fallback | str = Fallback.STOP
) -> tuple[np.ndarray, Sequence[LocalSolution], tuple[dict[str, Any], ...]]:
    """Solve every agent's QP; failed solves get the fallback input (A13).

    Parameters
    ----------
    solver : LocalQPSolver
        Its ``solve_many(problems)`` is used when it has one (vectorized
        builds), else ``solve`` per problem.
    problems : sequence of LocalProblem
        One per agent, in agent order.
    fallback : Fallback or its value, {"stop", "previous"}
        Input of an agent whose solve is not certified OPTIMAL: (0, 0), or
        its previous input ``u_prev``.

    Returns
    -------
    controls : ndarray, shape (N, 2)
    solutions : sequence of LocalSolution
        As the solver returned them (a list, or the solver's
        :class:`~reference.qp.step_solutions.StepSolutions`).
    records : tuple of dict
        One ``qp.csv`` row per agent.
    """
    if fallback not in FALLBACKS:
        raise ValueError(f"fallback must be one of {FALLBACKS}, got {fallback!r}")
    many = getattr(solver, "solve_many", None)
    solutions = solution_sequence(many(problems)) if callable(many) else [solver.solve(p) for p in problems]
    agents, counts = problem_agents(problems), problem_counts(problems).tolist()
    if isinstance(solutions, StepSolutions):     # every answer OPTIMAL, read from the step's arrays
        controls = solutions.u.copy()
        shared = float(solutions.solve_time)
        return controls, solutions, tuple(
            _record(agent, c, _OPTIMAL, f, shared, z, applied, False)
            for agent, c, f, z, applied in zip(agents, counts, solutions.objective.tolist(), solutions.z_rows(),
                                               controls.tolist()))
    controls = np.zeros((len(problems), 2))
    records = []
    for k, (agent, c, solution) in enumerate(zip(agents, counts, solutions)):
        failed = not solution.status.ok
        if not failed:
            controls[k] = solution.u
        elif fallback == Fallback.PREVIOUS:
            controls[k] = problems[k].u_prev
        records.append(_record(agent, c, solution.status.value, solution.objective, solution.solve_time,
                               None if solution.z is None else solution.z.tolist(), controls[k].tolist(), failed))
    return controls, solutions, tuple(records)
