"""The per-step kernel in one compiled call: assembly, hot start, dual active set, KKT check, answers.

:func:`solve_problems` gathers a step's problems into flat arrays (the only
work per problem left to Python) and makes one compiled call that

1. assembles every block of QP (3) on the padded pattern
   (:func:`~reference.qp.compiled.assembly._assemble_blocks`),
2. takes each block's active-set guess from its previous multipliers
   (``hot_start.active_signs``: +1 above ``threshold``, -1 below
   ``-threshold``),
3. solves each block on that set, or by the dual active-set method where
   the guess is missing or fails, and accepts an answer only when it passes
   the KKT check (:func:`~reference.qp.compiled.step._solve_blocks`), and
4. computes the objective (3a) of every answer and writes the answer in
   the spec's order: z over the block's active variables
   (``VariableLayout``), the multipliers of its rows ((3b)-(3i), the box
   (3j), the alpha bounds (A7) when they are finite).

The arrays are those of the two-call path (:func:`assemble_compiled`, then
:func:`~reference.qp.compiled.step.solve_step`, then ``QPBatch.spec_all``
and ``QPBatch.objective``) bit for bit: the same compiled functions compute
them, and NumPy sums the objective's terms.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import Any, Mapping, Sequence

import numpy as np

from ..hot_start import ACTIVE_MULTIPLIER
from ..kkt import KKTResiduals, KKTTolerances
from ..osqp_assembly import Padding, QPBatch, pattern_for
from ..problem import LocalProblem
from ..step_solutions import StepSolutions
from ._jit import jit
from .assembly import _assemble_blocks, assemble_compiled, gather, pattern_arguments, raise_for_status
from .step import MAX_ITERATIONS, SETTLED_BY, VIOLATION_TOL, StepResult, _solve_blocks

__all__ = ["PipelineResult", "SETTLED_BY", "solve_problems"]


@dataclass(frozen=True, eq=False)
class PipelineResult:
    """A step's K blocks, the kernel's answers, and those answers in the spec's order.

    Attributes
    ----------
    problems : sequence of LocalProblem
    padding : Padding
        What the kernel solved (:attr:`batch` assembles them again).
    z : ndarray, shape (K, nz)
    y : ndarray, shape (K, n_con)
    held : ndarray of int8, shape (K, n_con)
    residuals : ndarray, shape (K, 3)
    settled : ndarray of int8, shape (K,)
        The kernel's padded answers, as in :class:`StepResult` (:attr:`step`); residuals in the columns
        primal, dual, complementarity.
    objective : ndarray, shape (K,)
        (1/2) z^T Q z + F^T z (3a) of each answer, ``QPBatch.objective`` bit for bit.
    spec_z : ndarray, shape (K, nz)
        Row k starts with z of block k over its active variables (``VariableLayout`` order),
        ``n_var[k]`` entries.
    n_var : ndarray of int, shape (K,)
    spec_duals : ndarray, shape (K, n_con)
        Row k starts with the spec's dual vector of block k (``QPBatch.spec_duals``), ``n_dual[k]`` entries.
    n_dual : ndarray of int, shape (K,)
    unsettled : int
        How many blocks the kernel handed back (``Settled.NO``).
    """

    problems: Sequence[LocalProblem]
    padding: Padding
    z: np.ndarray
    y: np.ndarray
    held: np.ndarray
    residuals: np.ndarray
    settled: np.ndarray
    objective: np.ndarray
    spec_z: np.ndarray
    n_var: np.ndarray
    spec_duals: np.ndarray
    n_dual: np.ndarray
    unsettled: int

    @cached_property
    def batch(self) -> QPBatch:
        """The padded blocks the kernel solved (for the caller's solver, where the kernel hands a block
        back): :func:`~reference.qp.compiled.assembly.assemble_compiled` of the problems, the kernel's own
        assembly, made again only when asked for (the kernel does not hand its copy back: each array it
        returns costs a Python object)."""
        return assemble_compiled(self.problems, self.padding)

    @cached_property
    def step(self) -> StepResult:
        """The kernel's padded answers and how it settled each block."""
        res = self.residuals
        residuals = KKTResiduals(primal=res[:, 0].copy(), dual=res[:, 1].copy(), complementarity=res[:, 2].copy())
        return StepResult(z=self.z, y=self.y, held=self.held, residuals=residuals, settled=self.settled)

    def solutions(self, solve_time: float, notes: tuple[Mapping[str, Any], ...],
                  tail: Mapping[str, Any] = MappingProxyType({})) -> StepSolutions:
        """The answers as a :class:`~reference.qp.step_solutions.StepSolutions` (every block settled: see its
        notes), with each answer's share of the call's time and its ``info`` but the residuals (``notes``, ``tail``)."""
        return StepSolutions(z=self.spec_z, n_var=self.n_var, duals=self.spec_duals, n_dual=self.n_dual,
                             objective=self.objective, residuals=self.residuals, solve_time=solve_time, notes=notes,
                             tail=tail)

    def answers(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(z, duals) of every block in the spec's order: views of ``spec_z`` and ``spec_duals``, shapes
        (n_var[k],) and (n_dual[k],)."""
        return [(self.spec_z[k, :nv], self.spec_duals[k, :nd])
                for k, (nv, nd) in enumerate(zip(self.n_var.tolist(), self.n_dual.tolist()))]


@jit
def _objective_terms(P, q, z, var_mask):
    """The terms of (1/2) z^T Q z + F^T z (3a) of every block over its active variables, shape (K, nz),
    as ``QPBatch.objective`` forms them (their sum along axis 1 is left to NumPy, whose pairwise order
    the objective's rounding follows)."""
    K, nz = z.shape
    terms = np.empty((K, nz))
    for k in range(K):
        for c in range(nz):
            zc = z[k, c] if var_mask[k, c] else 0.0
            terms[k, c] = 0.5 * P[k, c] * zc * zc + q[k, c] * zc
    return terms


@jit
def _signs(y_last, threshold):
    """``hot_start.active_signs``: +1 where y > threshold, -1 where y < -threshold, else 0."""
    signs = np.zeros(y_last.shape, np.int8)
    for k in range(y_last.shape[0]):
        for r in range(y_last.shape[1]):
            if y_last[k, r] > threshold:
                signs[k, r] = 1
            elif y_last[k, r] < -threshold:
                signs[k, r] = -1
    return signs


@jit
def _spec_order(z, y, l, u, var_mask, row_mask, n_rows, alpha_bounds, spec_z, n_var, spec_duals, n_dual):
    """z and y of every block compacted to the spec's order (``QPBatch.spec_all``)."""
    for k in range(z.shape[0]):
        n = 0
        for c in range(z.shape[1]):
            if var_mask[k, c]:
                spec_z[k, n] = z[k, c]
                n += 1
        n_var[k] = n
        # the alpha bound rows (A7) count only in a block with a finite bound on an active alpha
        bounded = False
        if alpha_bounds:
            for r in range(n_rows + 2, l.shape[1]):
                if row_mask[k, r] and (np.isfinite(l[k, r]) or np.isfinite(u[k, r])):
                    bounded = True
        n = 0
        for r in range(y.shape[1]):
            if row_mask[k, r] and (r < n_rows + 2 or bounded):
                spec_duals[k, n] = y[k, r]
                n += 1
        n_dual[k] = n


@jit
def _pipeline(poses, goals, u_prev, params, two, counts, points, curvature, nb_poses, nb_controls, obstacle_active,
              agent_active, Mp, Np, Cp, alpha_bounds, template, pos_v, pos_w, pos_alpha, theta_rows, row_slot,
              row_sign, row_kind, row_local, row_count, row_pos, row_col, indptr, row_of, y_last, has_last,
              threshold, tol_primal, tol_dual, tol_comp, violation_tol, max_iter):
    """The kernel of :func:`solve_problems`: the arguments of ``_assemble_blocks``, the pattern's row
    tables, the previous multipliers and the tolerances in; the answers and their spec order out."""
    status, P, q, A, lo, hi, var_mask, row_mask = _assemble_blocks(
        poses, goals, u_prev, params, two, counts, points, curvature, nb_poses, nb_controls, obstacle_active,
        agent_active, Mp, Np, Cp, alpha_bounds, template, pos_v, pos_w, pos_alpha, theta_rows, row_slot, row_sign,
        row_kind, row_local, row_count)
    K, nz, n_con = P.shape[0], P.shape[1], lo.shape[1]
    z = np.empty((K, nz))
    y = np.empty((K, n_con))
    held = np.zeros((K, n_con), np.int8)
    res = np.empty((K, 3))
    settled = np.zeros(K, np.int8)
    spec_z = np.empty((K, nz))
    n_var = np.zeros(K, np.int64)
    spec_duals = np.empty((K, n_con))
    n_dual = np.zeros(K, np.int64)
    terms = np.empty((K, nz))
    if K:
        _solve_blocks(P, q, A, lo, hi, row_mask, var_mask, row_pos, row_col, indptr, row_of,
                      _signs(y_last, threshold), has_last, tol_primal, tol_dual, tol_comp, violation_tol, max_iter,
                      z, y, held, res, settled)
        _spec_order(z, y, lo, hi, var_mask, row_mask, 2 * (Mp + Np + Cp) + 2, alpha_bounds, spec_z, n_var,
                    spec_duals, n_dual)
        terms = _objective_terms(P, q, z, var_mask)
    unsettled = 0
    for k in range(K):
        unsettled += settled[k] == 0
    return status, z, y, held, res, settled, terms, spec_z, n_var, spec_duals, n_dual, unsettled


def solve_problems(problems: Sequence[LocalProblem], padding: Padding, y_last: np.ndarray, has_last: np.ndarray,
                   tolerances: KKTTolerances, *, threshold: float = ACTIVE_MULTIPLIER,
                   violation_tol: float = VIOLATION_TOL, max_iter: int = MAX_ITERATIONS) -> PipelineResult:
    """Every problem of a step assembled and solved exactly where the kernel can (module docstring).

    Parameters
    ----------
    problems : sequence of LocalProblem, length K >= 1
        Each must fit ``padding`` (as for :func:`~reference.qp.compiled.assembly.assemble_compiled`).
    padding : Padding
    y_last : ndarray, shape (K, n_con)
        Each block's previous multipliers on this padding (OSQP's sign convention); read where ``has_last``.
    has_last : ndarray of bool, shape (K,)
        Whether block k has a previous answer to hot-start from.
    tolerances : KKTTolerances
        An answer is accepted only within them.
    threshold : float
        A multiplier counts as active above it (``hot_start.ACTIVE_MULTIPLIER``).

    Returns
    -------
    PipelineResult

    Raises
    ------
    ValueError, IndexError
        As ``assemble_compiled`` for problems that do not fit ``padding``.
    """
    pat = pattern_for(padding)
    (status, z, y, held, residuals, settled, terms, spec_z, n_var, spec_duals, n_dual, unsettled) = _pipeline(
        *gather(problems), padding.obstacles, padding.neighbours, padding.connected, padding.alpha_bounds,
        *pattern_arguments(pat), pat.row_pos, pat.row_col, pat.A_indptr, pat.row_of,
        np.ascontiguousarray(y_last, np.float64), np.ascontiguousarray(has_last, np.bool_),
        threshold, tolerances.primal, tolerances.dual, tolerances.complementarity, violation_tol, max_iter)
    raise_for_status(status, padding)
    return PipelineResult(problems=problems, padding=padding, z=z, y=y, held=held, residuals=residuals,
                          settled=settled, objective=terms.sum(axis=1), spec_z=spec_z, n_var=n_var,
                          spec_duals=spec_duals, n_dual=n_dual, unsettled=int(unsettled))
