"""The OPTIMAL answers to a step's QP (3) instances as whole-step arrays.

An exact kernel (:mod:`reference.qp.compiled`) settles every QP of a step in
one call and leaves its answers in step-wide arrays.  :class:`StepSolutions`
keeps them so: item k is the :class:`~reference.qp.problem.LocalSolution` of
problem k, made from its rows the first time it is asked for, and a reader
of whole steps (:func:`reference.qp.apply.solve_all`) takes the arrays as
they are, without one ``LocalSolution`` per agent.  It is to a step's
answers what :class:`~reference.qp.step_problems.StepProblems` is to its
problems.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from .made_on_use import MadeOnUse
from .problem import LocalSolution, SolveStatus

__all__ = ["StepSolutions", "solution_sequence"]


@dataclass(frozen=True, eq=False)
class StepSolutions(MadeOnUse[LocalSolution]):
    """K OPTIMAL answers, answer k being item k.

    Attributes
    ----------
    z : ndarray, shape (K, width)
        Row k starts with answer k's z in ``VariableLayout`` order (u, every
        alpha, both deltas), ``n_var[k]`` entries.
    n_var : ndarray of int, shape (K,)
    duals : ndarray, shape (K, width)
        Row k starts with answer k's multipliers in the spec's row order
        (``LocalSolution.duals``), ``n_dual[k]`` entries.
    n_dual : ndarray of int, shape (K,)
    objective : ndarray, shape (K,)
        (1/2) z^T Q z + F^T z (3a) of each answer.
    residuals : ndarray, shape (K, 3)
        KKT residuals of each answer: primal, dual, complementarity
        (``info["prim_res"]``, ``"dual_res"``, ``"comp_res"``).
    solve_time : float
        Each answer's share of the call's time (s).
    notes : tuple of mapping, length K
        Each answer's ``info`` but its residuals (shared mappings, not copied).
    tail : mapping
        Entries every answer's ``info`` ends with, after the residuals.

    Notes
    -----
    Every answer is OPTIMAL: a solver hands back a ``StepSolutions`` only
    for a step its exact kernel settled in full, and a list otherwise (into
    which it may take the items of the answers the kernel did settle).
    Items hold views of the rows of ``z`` and ``duals``, as the solvers'
    lists did; ``u`` is a copy.
    """

    z: np.ndarray
    n_var: np.ndarray
    duals: np.ndarray
    n_dual: np.ndarray
    objective: np.ndarray
    residuals: np.ndarray
    solve_time: float
    notes: tuple[Mapping[str, Any], ...]
    tail: Mapping[str, Any] = field(default_factory=dict)
    _made: dict[int, LocalSolution] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        K = len(self.objective)
        if not (len(self.z) == len(self.n_var) == len(self.duals) == len(self.n_dual) == len(self.residuals)
                == len(self.notes) == K):
            raise ValueError(f"StepSolutions of {K} answers: z, n_var, duals, n_dual, residuals and notes "
                             f"must have {K} rows each")

    def __len__(self) -> int:
        return len(self.objective)

    @property
    def u(self) -> np.ndarray:
        """(v, omega) of every answer, shape (K, 2) (a view of ``z``)."""
        return self.z[:, :2]

    @property
    def statuses(self) -> tuple[SolveStatus, ...]:
        """The status of every answer: OPTIMAL."""
        return (SolveStatus.OPTIMAL,) * len(self)

    def z_rows(self) -> list[list[float]]:
        """z of every answer in ``VariableLayout`` order, as lists of floats."""
        return [row[:n] for row, n in zip(self.z.tolist(), self.n_var.tolist())]

    def _make(self, k: int) -> LocalSolution:
        r_p, r_d, r_c = self.residuals[k].tolist()
        z = self.z[k, :int(self.n_var[k])]
        return LocalSolution(u=z[:2].copy(), status=SolveStatus.OPTIMAL, objective=float(self.objective[k]), z=z,
                             duals=self.duals[k, :int(self.n_dual[k])], solve_time=self.solve_time,
                             info={**self.notes[k], "prim_res": r_p, "dual_res": r_d, "comp_res": r_c, **self.tail})


def solution_sequence(solutions: Sequence[LocalSolution]) -> Sequence[LocalSolution]:
    """``solutions`` as a solver may return them: a StepSolutions as it is, anything else as a list."""
    return solutions if isinstance(solutions, StepSolutions) else list(solutions)
