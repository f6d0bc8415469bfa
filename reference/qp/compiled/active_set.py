"""Exact solves of one padded block of QP (3) by active sets, compiled.

The block is ``min 1/2 z^T P z + q^T z  s.t.  l <= A z <= u`` with P
diagonal and positive (A9).  Two methods:

- :func:`solve_on_working_set`: the KKT point with a given set of rows held
  at a bound (+1 upper, -1 lower),

      (A_S P^-1 A_S^T) y_S = A_S z_f - b_S,    z = z_f - P^-1 A_S^T y_S,

  ``z_f = -P^-1 q`` (the closed form of :mod:`reference.qp.hot_start`),
  solved by a Cholesky factorization of the Schur complement;
- :func:`dual_active_set`: the dual method of Goldfarb and Idnani ("A
  numerically stable dual method for solving strictly convex quadratic
  programs", Math. Prog. 27, 1983, Sec. 3).  It starts at the unconstrained
  minimizer ``z_f``, which is dual feasible, adds the most violated
  constraint, and drops active ones whose multiplier would turn negative,
  so that every iterate is the optimum of the QP on its working set; it ends
  at the optimum or proves that the block has no feasible point.  Each
  two-sided row is two constraints, ``A_r z >= l_r`` and ``-A_r z >= -u_r``.
  The working set it ends on is then re-solved by
  :func:`solve_on_working_set`, so that the answer is the exact KKT point of
  that set up to rounding, as DAQP's is.

Both refine the working-set solve and refuse a set on which refinement does
not converge (``hot_start.REFINEMENT_STEPS``, ``REFINEMENT_TOLERANCE``), as
the NumPy hot start does.

Neither method decides acceptance: the caller applies the KKT check
(:mod:`reference.qp.compiled.kkt`) to what they return.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from ..hot_start import REFINEMENT_STEPS, REFINEMENT_TOLERANCE
from ._jit import jit
from .rows import row_abs_dot, row_dense, row_dot, row_norm

__all__ = ["ActiveSetStatus", "DEPENDENT", "solve_on_working_set", "dual_active_set"]

DEPENDENT = 1e-14
"""The dual method takes a violated constraint as dependent on the working set
(no primal step) when less than this share of it, in the metric of P^-1, is
independent of the working set's rows."""


class ActiveSetStatus(enum.IntEnum):
    """Outcomes of :func:`dual_active_set`."""

    OPTIMAL = 0
    INFEASIBLE = 1      # a violated constraint no step can satisfy (Goldfarb-Idnani step 2(c)(i))
    MAX_ITER = 2
    SINGULAR = 3        # a working set whose KKT point is not known to rounding accuracy (solve_on_working_set)


@jit
def _cholesky(G: np.ndarray, m: int) -> bool:
    """In place: the lower Cholesky factor of ``G[:m, :m]``; False if it is not positive definite."""
    for j in range(m):
        d = G[j, j]
        for k in range(j):
            d -= G[j, k] * G[j, k]
        if not d > 0.0:
            return False
        d = math.sqrt(d)
        G[j, j] = d
        for i in range(j + 1, m):
            s = G[i, j]
            for k in range(j):
                s -= G[i, k] * G[j, k]
            G[i, j] = s / d
    return True


@jit
def _cholesky_solve(L: np.ndarray, m: int, b: np.ndarray) -> None:
    """In place: ``b[:m] = (L L^T)^-1 b[:m]``."""
    for i in range(m):
        s = b[i]
        for k in range(i):
            s -= L[i, k] * b[k]
        b[i] = s / L[i, i]
    for i in range(m - 1, -1, -1):
        s = b[i]
        for k in range(i + 1, m):
            s -= L[k, i] * b[k]
        b[i] = s / L[i, i]


@jit
def _schur(normals: np.ndarray, m: int, p_inv: np.ndarray, G: np.ndarray) -> None:
    """``G[:m, :m] = N P^-1 N^T`` for the first m rows N of ``normals``."""
    nz = p_inv.shape[0]
    for i in range(m):
        for j in range(i + 1):
            s = 0.0
            for c in range(nz):
                s += normals[i, c] * p_inv[c] * normals[j, c]
            G[i, j] = s
            G[j, i] = s


@jit
def solve_on_working_set(P: np.ndarray, q: np.ndarray, data: np.ndarray, l: np.ndarray, u: np.ndarray,
                         row_mask: np.ndarray, row_pos: np.ndarray, row_col: np.ndarray, signs: np.ndarray,
                         z: np.ndarray, y: np.ndarray, held: np.ndarray) -> bool:
    """The KKT point of one block with the rows of ``signs`` held at a bound.

    Rows whose chosen bound is infinite, and inactive rows, are dropped.
    Writes ``z`` (nz,), ``y`` (n_con,; OSQP's sign convention, 0 off the set)
    and ``held`` (n_con,; the rows held).  Returns False, with z and y NaN,
    when the held rows are linearly dependent (the Schur complement is not
    positive definite) or so nearly that refinement does not converge
    (``hot_start.REFINEMENT_TOLERANCE``).
    """
    nz, n_con = P.shape[0], l.shape[0]
    p_inv = 1.0 / P
    rows = np.empty(n_con, np.int64)
    m = 0
    for r in range(n_con):
        held[r] = 0
        y[r] = 0.0
        if signs[r] == 0 or not row_mask[r]:
            continue
        bound = u[r] if signs[r] > 0 else l[r]
        if math.isfinite(bound):
            rows[m] = r
            held[r] = signs[r]
            m += 1
    for c in range(nz):
        z[c] = -p_inv[c] * q[c]
    if m == 0:
        return True
    normals = np.empty((m, nz))
    rhs = np.empty(m)
    for i in range(m):
        r = rows[i]
        row_dense(data, row_pos, row_col, r, 1.0, normals[i])
        rhs[i] = row_dot(data, row_pos, row_col, r, z) - (u[r] if held[r] > 0 else l[r])
    G = np.empty((m, m))
    _schur(normals, m, p_inv, G)
    if not _cholesky(G, m):
        z[:] = math.nan
        y[:] = math.nan
        return False
    _cholesky_solve(G, m, rhs)
    _step_along(normals, m, p_inv, rhs, z)
    # refinement, G dy = A_S z - b_S, until the held rows are met (hot_start.REFINEMENT_TOLERANCE)
    scale = np.empty(m)
    for i in range(m):
        r = rows[i]
        scale[i] = 1.0 + abs(u[r] if held[r] > 0 else l[r]) + row_abs_dot(data, row_pos, row_col, r, z)
    met, still = REFINEMENT_TOLERANCE
    correction = np.empty(m)
    _held_residual(data, l, u, row_pos, row_col, rows, m, held, z, scale, correction, met)
    converged = False
    for _ in range(REFINEMENT_STEPS):
        _cholesky_solve(G, m, correction)
        moved = _step_along(normals, m, p_inv, correction, z)
        for i in range(m):
            rhs[i] += correction[i]
        size = 0.0
        for c in range(nz):
            size = max(size, abs(z[c]))
        rows_met = _held_residual(data, l, u, row_pos, row_col, rows, m, held, z, scale, correction, met)
        if rows_met and moved <= still * (1.0 + size):
            converged = True
            break
    if not converged:                            # the set's KKT point is not known to rounding accuracy
        z[:] = math.nan
        y[:] = math.nan
        return False
    for i in range(m):
        y[rows[i]] = rhs[i]
    return True


@jit
def _step_along(normals: np.ndarray, m: int, p_inv: np.ndarray, dy: np.ndarray, z: np.ndarray) -> float:
    """In place: ``z -= P^-1 N^T dy`` for the first m rows N of ``normals``; the largest change of an entry."""
    moved = 0.0
    for c in range(z.shape[0]):
        change = 0.0
        for i in range(m):
            change += p_inv[c] * normals[i, c] * dy[i]
        z[c] -= change
        moved = max(moved, abs(change))
    return moved


@jit
def _held_residual(data: np.ndarray, l: np.ndarray, u: np.ndarray, row_pos: np.ndarray, row_col: np.ndarray,
                   rows: np.ndarray, m: int, held: np.ndarray, z: np.ndarray, scale: np.ndarray,
                   residual: np.ndarray, tol: float) -> bool:
    """``residual[:m] = A_S z - b_S``; whether every held row is met to ``tol * scale``."""
    met = True
    for i in range(m):
        r = rows[i]
        residual[i] = row_dot(data, row_pos, row_col, r, z) - (u[r] if held[r] > 0 else l[r])
        if not abs(residual[i]) <= tol * scale[i]:
            met = False
    return met


@jit
def _row_norms(data: np.ndarray, row_pos: np.ndarray, row_mask: np.ndarray) -> np.ndarray:
    """``row_norm`` of every active row of a block (0 for the inactive ones), shape (n_con,)."""
    norms = np.zeros(row_mask.shape[0])
    for r in range(row_mask.shape[0]):
        if row_mask[r]:
            norms[r] = row_norm(data, row_pos, r)
    return norms


@jit
def _most_violated(data: np.ndarray, l: np.ndarray, u: np.ndarray, norms: np.ndarray, row_pos: np.ndarray,
                   row_col: np.ndarray, z: np.ndarray, side: np.ndarray, tol: float) -> tuple[int, int]:
    """(row, side) of the constraint with the largest scaled violation above ``tol``; (-1, 0) if none.

    ``norms`` are the rows' ``row_norm`` (:func:`_row_norms`; 0: an inactive
    or empty row, not a candidate).  ``side[r]`` is the bound row r holds in
    the working set (0: none); a held row is not a candidate.  side -1:
    ``A_r z >= l_r``; +1: ``A_r z <= u_r``.
    """
    worst, row, which = 0.0, -1, 0
    for r in range(l.shape[0]):
        norm = norms[r]
        if norm == 0.0 or side[r] != 0:
            continue
        az = row_dot(data, row_pos, row_col, r, z)
        if math.isfinite(l[r]):
            v = (l[r] - az) / norm
            if v > tol * max(1.0, abs(l[r]) / norm) and v > worst:
                worst, row, which = v, r, -1
        if math.isfinite(u[r]):
            v = (az - u[r]) / norm
            if v > tol * max(1.0, abs(u[r]) / norm) and v > worst:
                worst, row, which = v, r, 1
    return row, which


@jit
def _direction(normals: np.ndarray, m: int, p_inv: np.ndarray, n_p: np.ndarray, G: np.ndarray, factored: bool,
               r_vec: np.ndarray, step: np.ndarray) -> bool:
    """``r = (N P^-1 N^T)^-1 N P^-1 n_p`` and the primal direction ``P^-1 (n_p - N^T r)``; False if N is singular.

    ``G`` holds the Cholesky factor of the first m rows' ``N P^-1 N^T`` when ``factored``; else it is
    computed here.
    """
    nz = p_inv.shape[0]
    for c in range(nz):
        step[c] = p_inv[c] * n_p[c]
    if m:
        if not factored:
            _schur(normals, m, p_inv, G)
            if not _cholesky(G, m):
                return False
        for i in range(m):
            s = 0.0
            for c in range(nz):
                s += normals[i, c] * p_inv[c] * n_p[c]
            r_vec[i] = s
        _cholesky_solve(G, m, r_vec)
        for i in range(m):
            for c in range(nz):
                step[c] -= p_inv[c] * normals[i, c] * r_vec[i]
    return True


@jit
def _extend_cholesky(G: np.ndarray, normals: np.ndarray, i: int, p_inv: np.ndarray) -> bool:
    """In place: the Cholesky factor of rows ``:i`` in ``G`` extended by row i of ``normals``.

    The new row of ``N P^-1 N^T`` and of its factor are computed with the
    operations of :func:`_schur` and :func:`_cholesky` in their order, so
    that the factor is the one they compute from scratch, bit for bit.
    False (as :func:`_cholesky`) when the extended matrix is not positive definite.
    """
    nz = p_inv.shape[0]
    for j in range(i + 1):
        s = 0.0
        for c in range(nz):
            s += normals[i, c] * p_inv[c] * normals[j, c]
        G[i, j] = s
    for j in range(i):
        s = G[i, j]
        for k in range(j):
            s -= G[i, k] * G[j, k]
        G[i, j] = s / G[j, j]
    d = G[i, i]
    for k in range(i):
        d -= G[i, k] * G[i, k]
    if not d > 0.0:
        return False
    G[i, i] = math.sqrt(d)
    return True


@jit
def _dual_step(mult: np.ndarray, r_vec: np.ndarray, m: int) -> tuple[float, int]:
    """The dual step length, the first working multiplier to reach 0, and that multiplier's position (-1: none)."""
    t_dual, drop = math.inf, -1
    for i in range(m):
        if r_vec[i] > 0.0 and mult[i] / r_vec[i] < t_dual:
            t_dual, drop = mult[i] / r_vec[i], i
    return t_dual, drop


@jit
def _primal_step(n_p: np.ndarray, step: np.ndarray, p_inv: np.ndarray, z: np.ndarray, b_p: float) -> float:
    """The primal step length, the step that satisfies constraint ``n_p . z >= b_p`` (inf: none)."""
    curvature = 0.0
    scale = 0.0
    slack = -b_p
    for c in range(p_inv.shape[0]):
        curvature += n_p[c] * step[c]
        scale += n_p[c] * p_inv[c] * n_p[c]
        slack += n_p[c] * z[c]
    # a constraint (nearly) dependent on the working set takes no primal step (Goldfarb-Idnani's
    # z = 0 case), by the same share of independence as the working-set factorization
    return -slack / curvature if curvature > DEPENDENT * scale else math.inf


@jit
def _drop_working(rows: np.ndarray, mult: np.ndarray, normals: np.ndarray, side: np.ndarray, drop: int,
                  m: int) -> int:
    """In place: working row ``drop`` left out of the working set; the new size of the set."""
    side[rows[drop]] = 0
    for i in range(drop, m - 1):
        rows[i] = rows[i + 1]
        mult[i] = mult[i + 1]
        normals[i, :] = normals[i + 1, :]
    return m - 1


@jit
def _working_signs(rows: np.ndarray, side: np.ndarray, m: int, n_con: int) -> np.ndarray:
    """The bound each row holds in the working set, as :func:`solve_on_working_set` takes it."""
    signs = np.zeros(n_con, np.int8)
    for i in range(m):
        signs[rows[i]] = side[rows[i]]
    return signs


@jit
def dual_active_set(P: np.ndarray, q: np.ndarray, data: np.ndarray, l: np.ndarray, u: np.ndarray,
                    row_mask: np.ndarray, row_pos: np.ndarray, row_col: np.ndarray, z: np.ndarray,
                    y: np.ndarray, held: np.ndarray, tol: float, max_iter: int) -> int:
    """One block solved by the Goldfarb-Idnani dual method (module docstring).

    Writes ``z``, ``y``, ``held`` as :func:`solve_on_working_set` does, for
    the working set the method ends on, and returns an
    :class:`ActiveSetStatus` code.  ``tol``: a constraint counts as violated
    above ``tol`` (scaled by its row's largest coefficient, and relatively
    to its bound when that is larger than 1).
    """
    nz, n_con = P.shape[0], l.shape[0]
    p_inv = 1.0 / P
    side = np.zeros(n_con, np.int8)        # the working set: which bound each row holds
    rows = np.empty(nz + 1, np.int64)      # working rows in order (at most nz independent ones)
    mult = np.zeros(nz + 1)                # their multipliers (>= 0, Goldfarb-Idnani's u)
    normals = np.empty((nz + 1, nz))       # their normals n = -side * A_r (constraint n.z >= b); row i set when added
    G = np.empty((nz + 1, nz + 1))
    r_vec = np.empty(nz + 1)
    n_p = np.empty(nz)
    step = np.empty(nz)
    for c in range(nz):
        z[c] = -p_inv[c] * q[c]
    norms = _row_norms(data, row_pos, row_mask)
    m = 0
    factored = True                        # G holds the factor of the working set's N P^-1 N^T
    status = ActiveSetStatus.MAX_ITER
    iterations = 0
    while iterations < max_iter:
        p, s_p = _most_violated(data, l, u, norms, row_pos, row_col, z, side, tol)
        if p < 0:
            status = ActiveSetStatus.OPTIMAL
            break
        row_dense(data, row_pos, row_col, p, -float(s_p), n_p)
        b_p = -u[p] if s_p > 0 else l[p]
        mult_p = 0.0
        added = False
        while not added and iterations < max_iter:
            iterations += 1
            if not _direction(normals, m, p_inv, n_p, G, factored, r_vec, step):
                status = ActiveSetStatus.SINGULAR
                iterations = max_iter
                break
            factored = True
            t_dual, drop = _dual_step(mult, r_vec, m)
            t_primal = _primal_step(n_p, step, p_inv, z, b_p)
            t = min(t_dual, t_primal)
            if t == math.inf:
                status = ActiveSetStatus.INFEASIBLE
                iterations = max_iter
                break
            if t_primal < math.inf:
                for c in range(nz):
                    z[c] += t * step[c]
            for i in range(m):
                mult[i] -= t * r_vec[i]
            mult_p += t
            if t_primal <= t_dual:
                rows[m] = p
                side[p] = s_p
                mult[m] = mult_p
                normals[m, :] = n_p
                # a factor that does not extend is left to _direction, whose factorization then fails
                factored = _extend_cholesky(G, normals, m, p_inv)
                m += 1
                added = True
            else:                             # drop the blocking constraint, keep p's multiplier
                m = _drop_working(rows, mult, normals, side, drop, m)
                factored = False
        if status != ActiveSetStatus.MAX_ITER:
            break
    signs = _working_signs(rows, side, m, n_con)
    if not solve_on_working_set(P, q, data, l, u, row_mask, row_pos, row_col, signs, z, y, held):
        return ActiveSetStatus.SINGULAR
    return status
