"""KKT residuals of padded QP (3) blocks, vectorized over a batch.

The OSQP build and the exact arbiter decide "solved" with this check on
their *own* matrices (:class:`reference.qp.osqp_assembly.QPBatch`), not by
trusting a solver's status.  For ``min 1/2 z^T P z + q^T z`` s.t.
``l <= A z <= u`` with multipliers ``y`` in OSQP's sign convention
(``P z + q + A^T y = 0``, ``y_r >= 0`` where the upper bound is active,
``y_r <= 0`` where the lower bound is active; ``docs/formalization.md``
§Certificate), over the *active* rows and variables of each block:

- primal residual ``r_p = max_r max(0, A_r z - u_r, l_r - A_r z) / ||A_r||_inf``:
  how far z is from each row's half-space, in the units of z;
- dual residual (stationarity) ``r_d = ||P z + q + A^T y||_inf``, absolute;
- complementarity ``r_c = max_r |y_r| s_r`` where ``s_r`` is the slack of
  the bound that the sign of ``y_r`` points to (``|y_r|`` itself when that
  bound is infinite: a sign violation), in the units of the objective.
  Rows that a candidate was *computed* to hold at their bounds (``held``,
  the exact active-set re-solve of :mod:`reference.qp.hot_start`) count as
  active: their slack is the linear solve's error, ~1e-13, which the primal
  and stationarity residuals already measure, and which multipliers ~1e6
  -- agents touching, B ~ 0 -- would otherwise turn into a failure for
  ever.  Nothing else gets that allowance: an ADMM answer 1e-9 short of a
  bound with a large multiplier has alphas off by ``1e-9 / B``.

Why these units: P is positive definite with smallest weight mu, and a
point with these residuals is the exact optimum of the same QP with F
shifted by r_d and each row's bound shifted by its residual; so r_d bounds
the error in z by ``||r_d||_2 / mu`` and r_c by ``sqrt(2 sum r_c / mu)``,
whatever the size of the multipliers.  Tests relative to ``||b||`` or
``||A^T y||`` (OSQP's own) bound nothing near a barrier boundary, where
rows have tiny coefficients and the exact multipliers grow like 1/B: a
solution 1e-5 outside such a row passes them and is 1e-3 off in u.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .osqp_assembly import QPBatch

__all__ = ["KKTTolerances", "KKTResiduals", "kkt_residuals", "farkas_certificate_ok"]


@dataclass(frozen=True)
class KKTTolerances:
    """Tolerances of the KKT check (module docstring): primal in units of z,
    dual in units of the objective's gradient, complementarity in units of
    the objective."""

    primal: float = 1e-8
    dual: float = 1e-7
    complementarity: float = 1e-9


@dataclass(frozen=True, eq=False)
class KKTResiduals:
    """Residuals of K blocks, each an ndarray of shape (K,): r_p, r_d, r_c."""

    primal: np.ndarray
    dual: np.ndarray
    complementarity: np.ndarray

    def passed(self, tol: KKTTolerances) -> np.ndarray:
        """Boolean (K,): every residual below its tolerance (NaN fails)."""
        return (self.primal <= tol.primal) & (self.dual <= tol.dual) & (self.complementarity <= tol.complementarity)

    def updated(self, index: np.ndarray, other: "KKTResiduals") -> "KKTResiduals":
        """These residuals with entries ``index`` replaced by ``other``'s (same order)."""
        def put(mine: np.ndarray, theirs: np.ndarray) -> np.ndarray:
            out = mine.copy()
            out[index] = theirs
            return out
        return KKTResiduals(primal=put(self.primal, other.primal), dual=put(self.dual, other.dual),
                            complementarity=put(self.complementarity, other.complementarity))

    def score(self, tol: KKTTolerances) -> np.ndarray:
        """max of residual / tolerance (K,): <= 1 exactly when :meth:`passed`."""
        return np.maximum.reduce([self.primal / tol.primal, self.dual / tol.dual,
                                  self.complementarity / tol.complementarity])


def _rowmax(x: np.ndarray, mask: np.ndarray) -> np.ndarray:
    return np.where(mask, x, 0.0).max(axis=1, initial=0.0)


def kkt_residuals(batch: QPBatch, z: np.ndarray, y: np.ndarray, *,
                  held: np.ndarray | None = None) -> KKTResiduals:
    """KKT residuals of every block of ``batch`` at primal ``z`` and dual ``y``.

    Parameters
    ----------
    batch : QPBatch
    z : ndarray, shape (K, nz)
        Padded primal solutions.
    y : ndarray, shape (K, n_con)
        Padded multipliers (OSQP sign convention).
    held : ndarray of int, shape (K, n_con), optional
        Rows held at a bound by construction (module docstring): +1 at the
        upper bound, -1 at the lower one, 0 not held; that bound's slack
        counts as zero in the complementarity residual (a multiplier of the
        wrong sign still fails).

    Returns
    -------
    KKTResiduals
    """
    pat = batch.pattern
    z = np.asarray(z, float)
    y = np.asarray(y, float)
    K = batch.size
    pad = np.zeros((K, 1))
    A_rows = np.concatenate((batch.A, pad), axis=1)[:, pat.row_pos]          # (K, n_con, w)
    Az = np.einsum("krw,krw->kr", A_rows, np.concatenate((z, pad), axis=1)[:, pat.row_col])
    row_norm = np.abs(A_rows).max(axis=2)
    # reduceat sums long columns pairwise: near-degenerate blocks have multipliers ~1e20 whose
    # products cancel, and a sequential sum (bincount) loses the residual to rounding
    ATy = np.add.reduceat(batch.A * y[:, pat.row_of], pat.A_indptr[:-1], axis=1)
    rm, vm = batch.row_mask, batch.var_mask
    fin_l, fin_u = np.isfinite(batch.l), np.isfinite(batch.u)
    with np.errstate(invalid="ignore", divide="ignore"):
        viol = np.maximum(np.where(fin_u, Az - batch.u, 0.0), np.where(fin_l, batch.l - Az, 0.0))
        viol = np.maximum(viol, 0.0) / np.where(row_norm > 0, row_norm, 1.0)
    primal = _rowmax(viol, rm)
    stat = batch.P * z + batch.q + ATy
    dual = _rowmax(np.abs(stat), vm)
    y_up, y_lo = np.maximum(y, 0.0), np.maximum(-y, 0.0)
    with np.errstate(invalid="ignore"):
        slack_up, slack_lo = np.abs(batch.u - Az), np.abs(Az - batch.l)
        if held is not None:
            slack_up, slack_lo = np.where(held > 0, 0.0, slack_up), np.where(held < 0, 0.0, slack_lo)
        s_up = np.where(fin_u, y_up * slack_up, y_up)
        s_lo = np.where(fin_l, y_lo * slack_lo, y_lo)
    comp = _rowmax(np.maximum(s_up, s_lo), rm)
    nan = ~(np.isfinite(z).all(axis=1) & np.isfinite(y).all(axis=1))
    if nan.any():
        primal, dual, comp = (np.where(nan, np.nan, r) for r in (primal, dual, comp))
    return KKTResiduals(primal=primal, dual=dual, complementarity=comp)


def farkas_certificate_ok(batch: QPBatch, k: int, dy: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether ``dy`` certifies that block ``k`` is primal infeasible.

    A certificate satisfies ``A^T dy = 0`` and ``u^T dy_+ - l^T dy_- < 0``
    (Farkas); both are checked relative to ``||dy||_inf``, on the active
    rows (``dy`` must vanish on inactive ones, whose bounds are infinite).
    """
    pat = batch.pattern
    dy = np.where(batch.row_mask[k], np.asarray(dy, float), 0.0)
    scale = np.abs(dy).max(initial=0.0)
    if not np.isfinite(scale) or scale == 0.0:
        return False
    dy = dy / scale
    ATdy = np.add.reduceat(batch.A[k] * dy[pat.row_of], pat.A_indptr[:-1])
    up, lo = np.maximum(dy, 0.0), np.maximum(-dy, 0.0)
    if ((up > tol) & ~np.isfinite(batch.u[k])).any() or ((lo > tol) & ~np.isfinite(batch.l[k])).any():
        return False
    support = np.sum(np.where(up > 0, up * np.where(np.isfinite(batch.u[k]), batch.u[k], 0.0), 0.0)) - np.sum(
        np.where(lo > 0, lo * np.where(np.isfinite(batch.l[k]), batch.l[k], 0.0), 0.0))
    a_scale = max(1.0, float(np.abs(batch.A[k]).max(initial=0.0)))
    return bool(np.abs(ATdy[batch.var_mask[k]]).max(initial=0.0) <= tol * a_scale and support < -tol)
