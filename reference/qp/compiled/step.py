"""The per-step kernel: every block of a step solved exactly, or handed back.

For each padded block k of a :class:`~reference.qp.osqp_assembly.QPBatch`:

1. when the agent has a previous answer, the *hot start*: the KKT point on
   the rows its multipliers held (``signs[k]``, :mod:`reference.qp.hot_start`);
2. if that is missing or fails the KKT check, the dual active-set method
   (:func:`~reference.qp.compiled.active_set.dual_active_set`);
3. the answer is accepted only when it passes the KKT check at the
   caller's tolerances (:mod:`reference.qp.compiled.kkt`); a block that
   neither method settles is marked for the caller's solver (OSQP).

All blocks in one compiled loop; no Python per agent or row.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from ..kkt import KKTResiduals, KKTTolerances
from ..osqp_assembly import QPBatch
from ._jit import jit
from .active_set import dual_active_set, solve_on_working_set
from .kkt import block_residuals, passes

__all__ = ["Settled", "SETTLED_BY", "StepResult", "solve_step", "VIOLATION_TOL", "MAX_ITERATIONS"]

VIOLATION_TOL = 1e-12
"""A constraint counts as violated in the dual method above this (in units of z)."""

MAX_ITERATIONS = 200
"""Dual active-set iterations per block before the block is handed back."""


class Settled(enum.IntEnum):
    """How the kernel settled a block."""

    NO = 0             #: neither method passed the KKT check: the caller's solver decides
    HOT_START = 1      #: the previous step's active set
    ACTIVE_SET = 2     #: the dual active-set method


SETTLED_BY = {Settled.NO: None, Settled.HOT_START: "hot-start", Settled.ACTIVE_SET: "active-set"}
"""The method that settled a block (the OSQP build's ``info["settled_by"]``), by code (an int code is a key too)."""


@dataclass(frozen=True, eq=False)
class StepResult:
    """The kernel's answer for K blocks.

    Attributes
    ----------
    z : ndarray, shape (K, nz)
    y : ndarray, shape (K, n_con)
        OSQP's sign convention.
    held : ndarray of int8, shape (K, n_con)
        Rows held at a bound by the answer (for ``kkt_residuals(..., held=)``).
    residuals : KKTResiduals
        Of the answers, with ``held``.
    settled : ndarray of int8, shape (K,)
        A :class:`Settled` value per block.
    """

    z: np.ndarray
    y: np.ndarray
    held: np.ndarray
    residuals: KKTResiduals
    settled: np.ndarray

    @property
    def accepted(self) -> np.ndarray:
        return self.settled != Settled.NO


@jit
def _solve_blocks(P, q, data, l, u, row_mask, var_mask, row_pos, row_col, indptr, row_of, signs, has_signs,
                  tol_primal, tol_dual, tol_comp, violation_tol, max_iter, z, y, held, res, settled):
    K = P.shape[0]
    for k in range(K):
        settled[k] = 0
        if has_signs[k]:
            solve_on_working_set(P[k], q[k], data[k], l[k], u[k], row_mask[k], row_pos, row_col, signs[k],
                                 z[k], y[k], held[k])
            rp, rd, rc = block_residuals(P[k], q[k], data[k], l[k], u[k], row_mask[k], var_mask[k], row_pos,
                                         row_col, indptr, row_of, z[k], y[k], held[k])
            res[k, 0], res[k, 1], res[k, 2] = rp, rd, rc
            if passes(rp, rd, rc, tol_primal, tol_dual, tol_comp):
                settled[k] = 1
                continue
        # whatever the method's own status, the KKT check decides (as for every answer of the build)
        dual_active_set(P[k], q[k], data[k], l[k], u[k], row_mask[k], row_pos, row_col, z[k], y[k], held[k],
                        violation_tol, max_iter)
        rp, rd, rc = block_residuals(P[k], q[k], data[k], l[k], u[k], row_mask[k], var_mask[k], row_pos, row_col,
                                     indptr, row_of, z[k], y[k], held[k])
        res[k, 0], res[k, 1], res[k, 2] = rp, rd, rc
        if passes(rp, rd, rc, tol_primal, tol_dual, tol_comp):
            settled[k] = 2


def solve_step(batch: QPBatch, signs: np.ndarray, has_signs: np.ndarray, tolerances: KKTTolerances, *,
               violation_tol: float = VIOLATION_TOL, max_iter: int = MAX_ITERATIONS) -> StepResult:
    """Every block of ``batch`` solved exactly where the kernel can (module docstring).

    Parameters
    ----------
    batch : QPBatch
        K padded blocks of QP (3).
    signs : ndarray of int8, shape (K, n_con)
        The active-set guess of each block (``hot_start.active_signs`` of
        the agent's previous multipliers); ignored where ``has_signs`` is False.
    has_signs : ndarray of bool, shape (K,)
    tolerances : KKTTolerances
        An answer is accepted only within them.

    Returns
    -------
    StepResult
    """
    pat = batch.pattern
    K = batch.size
    z = np.empty((K, pat.nz))
    y = np.empty((K, pat.n_con))
    held = np.zeros((K, pat.n_con), np.int8)
    res = np.empty((K, 3))
    settled = np.zeros(K, np.int8)
    _solve_blocks(batch.P, batch.q, batch.A, batch.l, batch.u, batch.row_mask, batch.var_mask,
                  pat.row_pos, pat.row_col, pat.A_indptr, pat.row_of, np.ascontiguousarray(signs, np.int8),
                  np.ascontiguousarray(has_signs, np.bool_), tolerances.primal, tolerances.dual,
                  tolerances.complementarity, violation_tol, max_iter, z, y, held, res, settled)
    residuals = KKTResiduals(primal=res[:, 0].copy(), dual=res[:, 1].copy(), complementarity=res[:, 2].copy())
    return StepResult(z=z, y=y, held=held, residuals=residuals, settled=settled)
