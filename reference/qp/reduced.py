"""An exact solver of QP (3) in the reduced space of u (the arbiter's second method).

QP (3) has a special structure (``docs/formalization.md``): every slack
(each alpha, each delta) appears in exactly one row and in the objective
with its own diagonal weight.  For a fixed input u the slack of row r is
then a one-dimensional convex problem with a closed-form solution, and
eliminating every slack leaves a strongly convex, piecewise-quadratic
function of the two inputs (v, omega),

    f(u) = 1/2 (u - u0)^T W (u - u0) + sum_r ( k_r/2 s_r(u)_+^2 + l_r s_r(u)_+ ),

    s_r(u) = c_r - a_r . u,   k_r = w_r / B_r^2,   l_r = (w_r abar_r + f_r) / B_r,

minimized over the polygon ``P`` cut out by the input box (3j) and the rows
that are hard (``B_r = 0``, or the limit a bounded alpha (A7) puts on its
row).  Here a row is written ``a_r . u + B_r x_r >= b_r`` with slack x_r
(weight w_r, linear cost f_r, bounds [lo_r, hi_r]), ``abar_r = clip(-f_r/w_r,
lo_r, hi_r)`` is the slack's value when the row does not bind, and
``c_r = b_r - B_r abar_r``.

The minimum over ``P`` is exact: f is minimized without constraints by a
generalized Newton method with exact line searches (finite on a
piecewise quadratic), and on every line that can carry the minimum -- the
edges of ``P`` and the kinks ``s_r = 0`` of rows with ``l_r != 0`` -- by an
exact one-dimensional search over the sorted breakpoints; the best feasible
candidate wins.  A tiny ``B_r`` (a barrier at ~1e-7, which closed loops
reach routinely) is harmless here, unlike in the dual active-set and ADMM
methods, where it produces multipliers of ~1/B_r.  ``P`` is empty exactly
when no pairwise intersection of its lines is feasible, which certifies
infeasibility.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ReducedResult", "solve_reduced"]


@dataclass(frozen=True)
class ReducedResult:
    """Outcome of :func:`solve_reduced`.

    Attributes
    ----------
    status : {"optimal", "infeasible", "unsupported"}
    x : ndarray, shape (nz,), or None
    y_rows : ndarray, shape (n_rows,), or None
        Row multipliers, OSQP sign convention.
    y_bounds : ndarray, shape (nz,), or None
        Multipliers of the variable bounds.
    """

    status: str
    x: np.ndarray | None = None
    y_rows: np.ndarray | None = None
    y_bounds: np.ndarray | None = None


class _Rows:
    """The soft rows in the reduced form (arrays of shape (n,) / (n, 2))."""

    def __init__(self, a: np.ndarray, c: np.ndarray, k: np.ndarray, l: np.ndarray) -> None:
        self.a, self.c, self.k, self.l = a, c, k, l

    def f(self, u: np.ndarray, W: np.ndarray, u0: np.ndarray) -> float:
        s = np.maximum(self.c - self.a @ u, 0.0)
        du = u - u0
        return float(0.5 * du @ (W * du) + np.sum(0.5 * self.k * s * s + self.l * s))

    def grad_hess(self, u: np.ndarray, W: np.ndarray, u0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s = self.c - self.a @ u
        on = s > 0
        g = W * (u - u0) - (self.k[on] * s[on] + self.l[on]) @ self.a[on]
        Hm = np.diag(W) + (self.a[on].T * self.k[on]) @ self.a[on]
        return g, Hm


def _line_min(rows: _Rows, W: np.ndarray, u0: np.ndarray, p: np.ndarray, d: np.ndarray,
              t0: float, t1: float) -> float:
    """Exact minimizer in t of f(p + t d) over [t0, t1] (either may be infinite).

    f' is piecewise linear and non-decreasing, with jumps l_r (a_r . d) at
    the breakpoints s_r = 0; the pieces between sorted breakpoints are
    evaluated at once and the first one on which f' reaches zero holds the
    minimizer.
    """
    ad = rows.a @ d
    ap = rows.c - rows.a @ p              # s_r(t) = ap - t ad
    dWd = float(d @ (W * d))
    base = float(d @ (W * (p - u0)))      # f'(t) = base + t dWd - sum_on (k s + l) ad
    moving = ad != 0
    with np.errstate(divide="ignore", invalid="ignore"):
        tb = np.where(moving, ap / np.where(moving, ad, 1.0), np.nan)
    bps = np.unique(tb[moving & (tb > t0) & (tb < t1)])
    lo = np.concatenate(([t0], bps))
    hi = np.concatenate((bps, [t1]))
    mid = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (lo + hi),
                   np.where(np.isfinite(hi), hi - 1.0, np.where(np.isfinite(lo), lo + 1.0, 0.0)))
    on = (ap[None, :] - mid[:, None] * ad[None, :]) > 0          # (pieces, rows)
    slope = dWd + on @ (rows.k * ad * ad)
    offset = base - on @ ((rows.k * ap + rows.l) * ad)
    with np.errstate(invalid="ignore", over="ignore"):
        d_hi = np.where(np.isfinite(hi), offset + hi * slope, np.where(slope > 0, np.inf, offset))
        d_lo = np.where(np.isfinite(lo), offset + lo * slope, np.where(slope > 0, -np.inf, offset))
    hit = np.flatnonzero(d_hi >= 0)
    if not hit.size:
        return t1
    i = int(hit[0])
    if d_lo[i] >= 0:
        return float(lo[i])
    return float(-offset[i] / slope[i]) if slope[i] > 0 else float(lo[i])


def _newton(rows: _Rows, W: np.ndarray, u0: np.ndarray, max_iter: int = 100) -> np.ndarray:
    """Unconstrained minimizer of f (generalized Newton, exact line search,
    then full steps while the set of binding rows stays the same)."""
    u = u0.copy()
    for _ in range(max_iter):
        g, Hm = rows.grad_hess(u, W, u0)
        if not np.isfinite(g).all():
            break
        try:
            d = -np.linalg.solve(Hm, g)
        except np.linalg.LinAlgError:
            d = -g
        if not np.any(d):
            break
        on = (rows.c - rows.a @ u) > 0
        full = u + d
        if np.array_equal((rows.c - rows.a @ full) > 0, on):
            u = full                      # the quadratic piece's own minimizer
            break
        t = _line_min(rows, W, u0, u, d, 0.0, math.inf)
        u_new = u + t * d
        if np.array_equal(u_new, u):
            break
        u = u_new
    return u


def _segment(n: np.ndarray, b: float, lines: list[tuple[np.ndarray, float]], skip: int,
             tol: float) -> tuple[np.ndarray, np.ndarray, float, float] | None:
    """The part of the line n . u = b inside every half-plane n_h . u >= b_h (h != skip)."""
    nn = float(n @ n)
    if nn == 0:
        return None
    p = n * (b / nn)
    d = np.array([-n[1], n[0]])
    t0, t1 = -math.inf, math.inf
    for h, (nh, bh) in enumerate(lines):
        if h == skip:
            continue
        nd = float(nh @ d)
        rhs = bh - float(nh @ p)         # need t nd >= rhs
        if abs(nd) <= 1e-15 * max(1.0, float(np.abs(nh).max())):
            if rhs > tol * max(1.0, abs(bh)):
                return None
            continue
        t = rhs / nd
        if nd > 0:
            t0 = max(t0, t)
        else:
            t1 = min(t1, t)
    if t0 > t1 + tol:
        return None
    return p, d, t0, max(t0, t1)


def _feasible(u: np.ndarray, lines: list[tuple[np.ndarray, float]], tol: float) -> bool:
    return all(float(n @ u) >= b - tol * max(1.0, abs(b), float(np.abs(n).max()) * float(np.abs(u).max(initial=0.0)))
               for n, b in lines)


@dataclass(frozen=True)
class _Reduced:
    """QP (3) in the reduced space of u: the soft rows, the hard lines and the maps back."""

    W: np.ndarray
    u0: np.ndarray
    xs: np.ndarray
    rows: _Rows
    hard: list[tuple[np.ndarray, float]]
    hard_src: list[tuple[str, int]]
    sign: np.ndarray
    soft_idx: list[int]
    col_of_row: np.ndarray
    slack_rows: list[np.ndarray]


def _slack_columns(G: np.ndarray) -> tuple[list[np.ndarray], np.ndarray] | None:
    """The row of each slack column and the slack column of each row (-1: none); None if a slack is shared."""
    n_rows, nz = G.shape
    slack_rows = [np.flatnonzero(G[:, j]) for j in range(2, nz)]
    if any(len(r) > 1 for r in slack_rows):
        return None
    col_of_row = -np.ones(n_rows, dtype=int)
    for j, r in enumerate(slack_rows):
        if len(r):
            col_of_row[r[0]] = j + 2
    return slack_rows, col_of_row


def _box_lines(zlo: np.ndarray, zhi: np.ndarray, hard: list[tuple[np.ndarray, float]],
               hard_src: list[tuple[str, int]]) -> None:
    """Append the input box (3j) to the hard lines."""
    for i in range(2):
        if math.isfinite(zlo[i]):
            n = np.zeros(2); n[i] = 1.0
            hard.append((n, float(zlo[i]))); hard_src.append(("lower", i))
        if math.isfinite(zhi[i]):
            n = np.zeros(2); n[i] = -1.0
            hard.append((n, float(-zhi[i]))); hard_src.append(("upper", i))


def _reduce(H: np.ndarray, f: np.ndarray, G: np.ndarray, lo: np.ndarray, hi: np.ndarray,
            zlo: np.ndarray, zhi: np.ndarray, hard_ratio: float) -> _Reduced | None:
    """Eliminate every slack: the soft rows of f(u) and the hard lines of P; None if a row is two-sided."""
    n_rows, nz = G.shape
    columns = _slack_columns(G)
    if columns is None:
        return None
    slack_rows, col_of_row = columns
    W, u0 = H[:2], -f[:2] / H[:2]
    # Slack values when their row does not bind.
    xs = np.clip(-f / H, zlo, zhi)
    soft_a, soft_c, soft_k, soft_l, soft_idx = [], [], [], [], []
    hard: list[tuple[np.ndarray, float]] = []
    hard_src: list[tuple[str, int]] = []
    sign = np.zeros(n_rows)
    for r in range(n_rows):
        if math.isfinite(lo[r]) and math.isfinite(hi[r]):
            return None
        s = 1.0 if math.isfinite(lo[r]) else (-1.0 if math.isfinite(hi[r]) else 0.0)
        sign[r] = s
        if s == 0.0:
            continue
        a = s * G[r, :2]
        b = s * (lo[r] if s > 0 else hi[r])
        j = col_of_row[r]
        B = s * G[r, j] if j >= 0 else 0.0
        if abs(B) <= hard_ratio * float(np.abs(a).max()):
            # A barrier at (or within rounding of) zero: the row is hard, its
            # slack stays at its free value (exact up to |B y|).
            hard.append((a, b - B * (xs[j] if j >= 0 else 0.0)))
            hard_src.append(("row", r))
            continue
        wj, fj, ab = H[j], f[j], xs[j]
        soft_a.append(a)
        soft_c.append(b - B * ab)
        soft_k.append(wj / (B * B))
        soft_l.append((wj * ab + fj) / B)
        soft_idx.append(r)
        limit = zhi[j] if B > 0 else zlo[j]          # a . u >= b - B * limit
        if math.isfinite(limit):
            hard.append((a, b - B * limit))
            hard_src.append(("limit", r))
    _box_lines(zlo, zhi, hard, hard_src)
    rows = _Rows(np.array(soft_a).reshape(-1, 2), np.array(soft_c), np.array(soft_k), np.array(soft_l))
    return _Reduced(W, u0, xs, rows, hard, hard_src, sign, soft_idx, col_of_row, slack_rows)


def _minimize(red: _Reduced, tol: float) -> np.ndarray | None:
    """The best feasible candidate: the free minimizer, then the line minima on P's edges and the kinks."""
    rows, W, u0, hard = red.rows, red.W, red.u0, red.hard
    cands: list[np.ndarray] = []
    u_free = _newton(rows, W, u0)
    smooth = not np.any(rows.l)
    if _feasible(u_free, hard, tol):
        cands.append(u_free)
    lines = list(hard) if not (cands and smooth) else []
    kinks = [(rows.a[i], float(rows.c[i])) for i in np.flatnonzero(rows.l != 0)] if lines or not smooth else []
    for idx, (n, b) in enumerate(lines + kinks):
        seg = _segment(n, b, hard, idx if idx < len(lines) else -1, tol)
        if seg is None:
            continue
        p, d, t0, t1 = seg
        if not (math.isfinite(t0) or math.isfinite(t1)) and not hard:
            continue
        t = _line_min(rows, W, u0, p, d, t0, t1)
        if math.isfinite(t):
            cands.append(p + t * d)
    cands = [u for u in cands if np.isfinite(u).all() and _feasible(u, hard, 1e3 * tol)]
    if not cands:
        return None
    return min(cands, key=lambda c: rows.f(c, W, u0))


def _soft_slacks(red: _Reduced, u: np.ndarray, H: np.ndarray, f: np.ndarray, G: np.ndarray,
                 zlo: np.ndarray, zhi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The slacks at u and the multipliers (>= 0) of the soft rows in >= form."""
    rows, sign, col_of_row = red.rows, red.sign, red.col_of_row
    x = red.xs.copy()
    x[:2] = u
    lam = np.zeros(G.shape[0])          # >= 0, multipliers of the rows in >= form
    for i, r in enumerate(red.soft_idx):
        j = col_of_row[r]
        s = float(rows.c[i] - rows.a[i] @ u)
        if s > 0:
            B = sign[r] * G[r, j]
            x[j] = red.xs[j] + s / B
            x[j] = min(max(x[j], zlo[j]), zhi[j])
            lam[r] = max((H[j] * x[j] + f[j]) / B, 0.0)
    return x, lam


def _hard_multipliers(red: _Reduced, u: np.ndarray, lam: np.ndarray, G: np.ndarray,
                      tol: float) -> np.ndarray:
    """Multipliers of the hard constraints active at u: sum mu_h n_h = g (nnls)."""
    hard = red.hard
    g = red.W * (u - red.u0) - lam @ (red.sign[:, None] * G[:, :2])
    active = [h for h, (n, b) in enumerate(hard) if abs(float(n @ u) - b) <= 1e3 * tol * max(1.0, abs(b))]
    mu = np.zeros(len(hard))
    if active and np.any(g):
        from scipy.optimize import nnls

        N = np.array([hard[h][0] for h in active]).T
        sol, _ = nnls(N, g)
        mu[active] = sol
    return mu


def _hard_duals(red: _Reduced, mu: np.ndarray, lam: np.ndarray, x: np.ndarray, G: np.ndarray,
                zlo: np.ndarray, zhi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row and bound multipliers (OSQP signs) from mu; a binding slack limit sets its slack in x."""
    sign, col_of_row = red.sign, red.col_of_row
    y_rows = -sign * lam
    y_bounds = np.zeros(G.shape[1])
    for h, (kind, i) in enumerate(red.hard_src):
        if mu[h] == 0:
            continue
        if kind == "row":
            y_rows[i] += -sign[i] * mu[h]
        elif kind == "lower":
            y_bounds[i] -= mu[h]
        elif kind == "upper":
            y_bounds[i] += mu[h]
        else:                                  # the bound of the row's slack binds
            r = i
            j = col_of_row[r]
            B = sign[r] * G[r, j]
            y_rows[r] += -sign[r] * mu[h]
            x[j] = zhi[j] if B > 0 else zlo[j]
    return y_rows, y_bounds


def solve_reduced(H: np.ndarray, f: np.ndarray, G: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                  zlo: np.ndarray, zhi: np.ndarray, *, tol: float = 1e-11, hard_ratio: float = 0.0) -> ReducedResult:
    """Solve ``min 1/2 z^T diag(H) z + f^T z  s.t.  lo <= G z <= hi, zlo <= z <= zhi`` exactly.

    Parameters
    ----------
    H, f : ndarray, shape (nz,)
        Diagonal of Q and F of (3a) (z in ``VariableLayout`` order: u first).
    G : ndarray, shape (n_rows, nz)
        The rows (3b)-(3i); each slack column (2 .. nz-1) must appear in
        exactly one row, and each row must be one-sided.
    lo, hi : ndarray, shape (n_rows,)
    zlo, zhi : ndarray, shape (nz,)
        Variable bounds (box (3j) on u, A7 on the alphas).
    tol : float
        Feasibility tolerance of the candidate points (relative).
    hard_ratio : float
        Rows whose slack coefficient is at most ``hard_ratio * max|a_r|``
        are solved as hard rows with the slack at its free value; with a
        barrier within rounding of zero (``B ~ 1e-13``) the reduced penalty
        ``w / B^2`` is beyond double precision, and this is exact up to
        ``|B y|``.

    Returns
    -------
    ReducedResult
        ``"unsupported"`` when the matrices do not have the structure above.
    """
    H, f, G = np.asarray(H, float), np.asarray(f, float), np.asarray(G, float)
    nz = G.shape[1]
    if nz < 2 or np.any(H <= 0):
        return ReducedResult("unsupported")
    red = _reduce(H, f, G, lo, hi, zlo, zhi, hard_ratio)
    if red is None:
        return ReducedResult("unsupported")
    u = _minimize(red, tol)
    if u is None:
        return ReducedResult("infeasible")
    # Recover the slacks and the multipliers.
    x, lam = _soft_slacks(red, u, H, f, G, zlo, zhi)
    mu = _hard_multipliers(red, u, lam, G, tol)
    y_rows, y_bounds = _hard_duals(red, mu, lam, x, G, zlo, zhi)
    # Slack bound multipliers from stationarity of the slacks: w x + f + G_rj y_r + yb_j = 0.
    for j in range(2, nz):
        rr = red.slack_rows[j - 2]
        rest = H[j] * x[j] + f[j] + (G[rr[0], j] * y_rows[rr[0]] if len(rr) else 0.0)
        at_bound = (x[j] <= zlo[j]) or (x[j] >= zhi[j])
        if at_bound:
            y_bounds[j] = -rest
    return ReducedResult("optimal", x=x, y_rows=y_rows, y_bounds=y_bounds)
