"""The KKT check of one padded block, compiled.

The same residuals as :func:`reference.qp.kkt.kkt_residuals` (its module
docstring defines them) for one block at a time:

- primal ``r_p``: the largest bound violation of an active row, divided by
  the row's largest coefficient;
- dual ``r_d``: ``max |P z + q + A^T y|`` over the active variables;
- complementarity ``r_c``: the largest ``y_+ |u - A z|`` or
  ``y_- |A z - l|`` of an active row (a multiplier on an infinite bound
  counts in full), with the slack of a row *held* at a bound taken as 0.

``P z + q + A^T y`` is summed with Neumaier's compensated summation:
near-degenerate blocks have multipliers of ~1e20 whose products cancel, and
a plain sequential sum loses the residual to rounding (the NumPy version
sums ``A^T y`` pairwise for the same reason).  The two versions agree up to
the rounding of the products, ``~eps * sum |terms|`` per residual.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit
from .rows import row_dot, row_norm

__all__ = ["block_residuals", "passes"]


@jit
def _all_finite(x: np.ndarray) -> bool:
    for v in x:
        if not math.isfinite(v):
            return False
    return True


@jit
def _stationarity(P: np.ndarray, q: np.ndarray, z: np.ndarray, data: np.ndarray, indptr: np.ndarray,
                  row_of: np.ndarray, y: np.ndarray, c: int) -> float:
    """``(P z + q + A^T y)[c]``, the terms summed with Neumaier's compensation."""
    total = P[c] * z[c]
    carry = 0.0
    for e in range(indptr[c] - 1, indptr[c + 1]):
        term = q[c] if e < indptr[c] else data[e] * y[row_of[e]]
        t = total + term
        if abs(total) >= abs(term):
            carry += (total - t) + term
        else:
            carry += (term - t) + total
        total = t
    return total + carry


@jit
def block_residuals(P: np.ndarray, q: np.ndarray, data: np.ndarray, l: np.ndarray, u: np.ndarray,
                    row_mask: np.ndarray, var_mask: np.ndarray, row_pos: np.ndarray, row_col: np.ndarray,
                    indptr: np.ndarray, row_of: np.ndarray, z: np.ndarray, y: np.ndarray,
                    held: np.ndarray) -> tuple[float, float, float]:
    """(r_p, r_d, r_c) of one block at ``(z, y)``; NaN for all three if z or y is not finite.

    Shapes: P, q, z, var_mask (nz,); data (nnz,); l, u, y, row_mask, held
    (n_con,), ``held`` +1 / -1 for a row held at its upper / lower bound.
    """
    if not (_all_finite(z) and _all_finite(y)):
        return math.nan, math.nan, math.nan
    primal = 0.0
    comp = 0.0
    for r in range(l.shape[0]):
        if not row_mask[r]:
            continue
        az = row_dot(data, row_pos, row_col, r, z)
        up_finite, lo_finite = math.isfinite(u[r]), math.isfinite(l[r])
        viol = 0.0
        if up_finite:
            viol = max(viol, az - u[r])
        if lo_finite:
            viol = max(viol, l[r] - az)
        norm = row_norm(data, row_pos, r)
        viol = viol / (norm if norm > 0.0 else 1.0)
        if viol > primal or viol != viol:
            primal = viol
        y_up, y_lo = max(y[r], 0.0), max(-y[r], 0.0)
        s_up = y_up
        if up_finite:
            s_up = y_up * (0.0 if held[r] > 0 else abs(u[r] - az))
        s_lo = y_lo
        if lo_finite:
            s_lo = y_lo * (0.0 if held[r] < 0 else abs(az - l[r]))
        s = max(s_up, s_lo)
        if s > comp or s != s:
            comp = s
    dual = 0.0
    for c in range(P.shape[0]):
        if not var_mask[c]:
            continue
        stat = abs(_stationarity(P, q, z, data, indptr, row_of, y, c))
        if stat > dual or stat != stat:
            dual = stat
    return primal, dual, comp


@jit
def passes(primal: float, dual: float, comp: float, tol_primal: float, tol_dual: float, tol_comp: float) -> bool:
    """Every residual within its tolerance (NaN fails), as ``KKTResiduals.passed``."""
    return primal <= tol_primal and dual <= tol_dual and comp <= tol_comp
