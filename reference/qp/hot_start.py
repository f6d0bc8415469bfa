"""Active-set hot start of the OSQP build: re-solve QP (3) on last step's active set.

In closed loop the local QPs of consecutive steps differ little, and so,
mostly, do their active sets (the barrier rows an agent slides along, the
box bound it saturates).  Given a guess ``S`` of the active rows and of
which bound each holds, the QP ``min 1/2 z^T P z + q^T z`` s.t.
``A_S z = b_S`` has, with ``P`` diagonal and positive (A9), the closed form

    (A_S P^-1 A_S^T) y_S = A_S z_f - b_S,    z = z_f - P^-1 A_S^T y_S,

with ``z_f = -P^-1 q`` the unconstrained minimizer (the same linear system
OSQP's polishing solves once ADMM has guessed ``S``; Stellato et al., "OSQP:
an operator splitting solver for quadratic programs", Math. Prog. Comp.
2020, Sec. 4).  The pair ``(z, y)`` is the exact optimum exactly when it
passes the KKT check of :mod:`reference.qp.kkt` (the other rows feasible,
every multiplier of the right sign; the held rows count as active, their
slack being the linear solve's error); the OSQP build accepts it only then
and hands every other block to ADMM.  The guess comes from the signs of
the previous step's multipliers, in OSQP's convention (``y_r > 0``: upper
bound active, ``y_r < 0``: lower bound active).

All blocks of a step are solved together: the systems are padded to the
largest active set of the step (padding rows carry an identity), so the
cost is a few small batched dense operations, whatever the number of agents.
"""

from __future__ import annotations

import numpy as np

from .osqp_assembly import QPBatch

__all__ = ["ACTIVE_MULTIPLIER", "REFINEMENT_STEPS", "REFINEMENT_TOLERANCE", "active_signs", "solve_on_active_set"]

ACTIVE_MULTIPLIER = 1e-9
"""A row counts as active in the guess when its multiplier exceeds this in
magnitude (ADMM leaves ~1e-10 on inactive rows; polishing leaves zeros)."""

REFINEMENT_STEPS = 8
"""Most steps of iterative refinement of the working-set solve, ``G dy = A_S z - b_S``
with ``G = A_S P^-1 A_S^T``.  Near barrier boundaries active rows are often
nearly dependent (agents pressed together at 2 d_m: relative Cholesky pivots
of G of 1e-14 to 1e-12); with two rows nearly parallel and multipliers ~1e6
the plain solve leaves the held rows violated at rounding level, those
violations times the multipliers are the objective's error, and the answer
passes the KKT check with its held rows exempt (a backward-error test)
while its u is off by up to 4e-4 (found by the differential tests; in a
closed loop of agents pressed together, first solves off by up to 3e-3).
Each step shrinks the error by about ``eps / pivot``; refinement stops when
it has converged (:data:`REFINEMENT_TOLERANCE`)."""

REFINEMENT_TOLERANCE = (1e-12, 1e-10)
"""When refinement has converged: every held row holds its bound to the first,
relative to the row's scale, ``|A_r z - b_r| <= tol (1 + |b_r| + sum_j
|A_rj z_j|)`` (rounding leaves ~1e-16), and the last step moved z by at most
the second, relative to ``1 + max |z|`` (a small residual alone does not
make z accurate on a nearly dependent set).  A set that has not converged
after :data:`REFINEMENT_STEPS` steps (dependent rows with inconsistent
bounds, or too nearly dependent for refinement to converge) is refused
(NaN): its KKT point is not known to rounding accuracy."""


def active_signs(y: np.ndarray, threshold: float = ACTIVE_MULTIPLIER) -> np.ndarray:
    """The active-set guess of multipliers ``y`` (any shape): +1 upper, -1 lower, 0 inactive (int8)."""
    y = np.asarray(y, float)
    return np.where(y > threshold, 1, np.where(y < -threshold, -1, 0)).astype(np.int8)


def solve_on_active_set(batch: QPBatch, signs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Primal and dual solutions of every block with the rows of ``signs`` held at their bounds.

    Parameters
    ----------
    batch : QPBatch
        K padded blocks of QP (3).
    signs : ndarray of int, shape (K, n_con)
        +1: row held at its upper bound, -1: at its lower bound, 0: dropped.
        Rows whose chosen bound is infinite, and inactive (padding) rows,
        are dropped.

    Returns
    -------
    z : ndarray, shape (K, nz)
    y : ndarray, shape (K, n_con)
        OSQP's sign convention, zero off the active set.  Blocks whose
        reduced system is singular (linearly dependent active rows), or so
        nearly that refinement does not converge (:data:`REFINEMENT_TOLERANCE`),
        get NaN, which fails the KKT check.
    held : ndarray of int8, shape (K, n_con)
        The rows held at a bound (``signs`` where a row was held, else 0):
        pass it to the KKT check (``kkt_residuals(..., held=held)``).

    Notes
    -----
    Not a solver by itself: the result is the optimum only for a correct
    guess, which :func:`reference.qp.kkt.kkt_residuals` decides.
    """
    pat = batch.pattern
    K = batch.size
    signs = np.asarray(signs)
    bound = np.where(signs > 0, batch.u, np.where(signs < 0, batch.l, np.nan))
    active = (signs != 0) & np.isfinite(bound) & batch.row_mask
    held = np.where(active, signs, 0).astype(np.int8)
    p_inv = 1.0 / batch.P
    z_free = -p_inv * batch.q
    y = np.zeros((K, pat.n_con))
    counts = active.sum(axis=1)
    width = int(counts.max(initial=0))
    if width == 0:
        return z_free, y, held
    # the active rows of each block first, in row order; slots past the count are padding
    rows = np.argsort(~active, axis=1, kind="stable")[:, :width]
    in_use = np.arange(width)[None, :] < counts[:, None]
    blocks = np.arange(K)[:, None]
    A_s = _rows_dense(batch, rows, in_use)                                 # (K, width, nz)
    b_s = np.where(in_use, bound[blocks, rows], 0.0)
    schur = (A_s * p_inv[:, None, :]) @ A_s.transpose(0, 2, 1)           # A_S P^-1 A_S^T
    diag = np.arange(width)
    schur[:, diag, diag] += ~in_use
    rhs = (A_s @ z_free[:, :, None])[:, :, 0] - b_s
    y_s = _solve_batched(schur, rhs) * in_use
    z = z_free - p_inv * (y_s[:, None, :] @ A_s)[:, 0, :]
    met, still = REFINEMENT_TOLERANCE
    with np.errstate(invalid="ignore", over="ignore"):   # a singular block's NaN stays NaN
        scale = 1.0 + np.abs(b_s) + (np.abs(A_s) @ np.abs(z)[:, :, None])[:, :, 0]
        residual = np.where(in_use, (A_s @ z[:, :, None])[:, :, 0] - b_s, 0.0)
        for _ in range(REFINEMENT_STEPS):
            dy = _solve_batched(schur, residual) * in_use
            dz = p_inv * (dy[:, None, :] @ A_s)[:, 0, :]
            y_s = y_s + dy
            z = z - dz
            residual = np.where(in_use, (A_s @ z[:, :, None])[:, :, 0] - b_s, 0.0)
            refused = ~((np.abs(residual) <= met * scale).all(axis=1)
                        & (np.abs(dz).max(axis=1) <= still * (1.0 + np.abs(z).max(axis=1))))
            if not (refused & np.isfinite(z).all(axis=1)).any():
                break
    y_s[refused] = np.nan
    z[refused] = np.nan
    y[blocks, rows] = y_s
    return z, y, held


def _rows_dense(batch: QPBatch, rows: np.ndarray, in_use: np.ndarray) -> np.ndarray:
    """Rows ``rows`` (K, width) of every block's A as dense (K, width, nz); slots not in use zero."""
    pat = batch.pattern
    K, width = rows.shape
    data = np.concatenate((batch.A, np.zeros((K, 1))), axis=1)
    values = data[np.arange(K)[:, None, None], pat.row_pos[rows]] * in_use[:, :, None]
    out = np.zeros((K, width, pat.nz + 1))
    out[np.arange(K)[:, None, None], np.arange(width)[None, :, None], pat.row_col[rows]] = values
    return out[:, :, :pat.nz]


def _solve_batched(matrices: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """``matrices[k] x[k] = rhs[k]`` for every k; NaN rows where a matrix is singular."""
    try:
        return np.linalg.solve(matrices, rhs[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        out = np.full(rhs.shape, np.nan)
        for k in range(rhs.shape[0]):
            try:
                out[k] = np.linalg.solve(matrices[k], rhs[k])
            except np.linalg.LinAlgError:
                pass
        return out
