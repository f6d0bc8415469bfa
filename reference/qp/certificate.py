"""Solver-independent optimality certificate of a local QP (3) solution.

Any solver's answer -- the cvxpy reference, the OSQP build, a third-party
plug-in -- is certified the same way: QP (3) is assembled here a third time,
as dense ``l <= A z <= u`` rows written one at a time from
``docs/formalization.md`` (§"QP (3): the program", with the numbers from
:mod:`reference.barriers`), and the KKT conditions are checked at the
solution.  This module is a checker: solvers must not build their
constraints with it (docs/architecture.md, independent oracles).

Multipliers follow the sign convention of ``docs/formalization.md``
§Certificate: ``Q z + F + A^T y = 0`` with ``y_r >= 0`` where row r's upper
bound is active and ``y_r <= 0`` where its lower bound is active.

Tolerances (``tol``, default ``DEFAULT_TOL = 1e-6``; all infinity norms):

* primal residual ``max_r max(0, a_r z - u_r, l_r - a_r z)``
  <= ``tol * (1 + max(||A z||, ||finite l, u||))``;
* stationarity ``||Q z + F + A^T y||`` <= ``tol * (1 + max(||Q z||, ||F||, ||A^T y||))``;
* dual sign: the wrong-signed part of y (``y_r > 0`` where ``u_r = +inf``,
  ``y_r < 0`` where ``l_r = -inf``) <= ``tol * (1 + ||y||)``;
* complementarity ``max_r y_r^+ s_r^u / (1 + y_r^+)`` and likewise with
  ``y_r^-`` and ``s_r^l``, over the finite bounds (``s^u = |u_r - a_r z|``,
  ``s^l = |a_r z - l_r|``), <= the primal threshold: the product ``y s`` for
  small multipliers (an interior-point iterate near a weakly active row has
  both y and s ~ 1e-5), the slack itself for large ones, so that a huge
  multiplier (a barrier numerically at zero, alpha ~ 1/B) cannot excuse a
  slack row as it would in a plain ``y s`` test.

Without multipliers they are estimated by non-negative least squares over
the nearly active rows, each with the sign its active bound allows, so that
a primal-only answer can still be certified: first the rows with slack
<= ``10 tol (1 + |bound|)``, and, only if those cannot certify the point,
the rows with slack <= ``ACTIVE_FACTOR tol (1 + |bound|)`` (ACTIVE_FACTOR =
1e3); the better of the two is reported.  Limitation: at a degenerate
optimum where a barrier is numerically zero (``|B| ~ 1e-13``) the exact
multipliers grow like ``1 / B`` and cancel each other; NNLS then leaves a
stationarity residual of ~1e-6 and the point is not certified (a false
negative, never a false positive).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from .. import barriers
from .problem import LocalProblem, LocalSolution

__all__ = ["DEFAULT_TOL", "ACTIVE_FACTOR", "DenseQP", "Certificate", "dense_qp", "row_labels", "certify"]

DEFAULT_TOL = 1e-6
ACTIVE_FACTOR = 1e3


@dataclass(frozen=True, eq=False)
class DenseQP:
    """QP (3) as ``min 1/2 z^T Q z + F^T z  s.t.  lower <= A z <= upper``.

    Attributes
    ----------
    Q : ndarray, shape (nz, nz)
    F : ndarray, shape (nz,)
    A : ndarray, shape (nr, nz)
    lower, upper : ndarray, shape (nr,)
        Row bounds, +-inf where a side is absent.
    labels : tuple of str, length nr
        The row of ``docs/formalization.md`` each row comes from, e.g.
        ``"3b[0]"``, ``"3j[v]"``, ``"A7[alpha_conn_p][1]"``.
    """

    Q: np.ndarray
    F: np.ndarray
    A: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    labels: tuple[str, ...]

    def objective(self, z: np.ndarray) -> float:
        """(1/2) z^T Q z + F^T z (3a)."""
        return float(0.5 * z @ self.Q @ z + self.F @ z)


@dataclass(frozen=True, eq=False)
class Certificate:
    """The KKT residuals of one solution and the verdict.

    Attributes
    ----------
    ok : bool
        Every residual below its threshold.
    primal_residual, stationarity, dual_sign, complementarity : float
        The residuals defined in the module docstring (inf when z is missing).
    primal_tol, stationarity_tol, dual_tol : float
        The thresholds actually applied (``primal_tol`` also bounds the
        complementarity, ``dual_tol`` the dual sign).
    duals : ndarray, shape (nr,) or None
        The multipliers used (the solver's, or the estimate).
    duals_estimated : bool
        The multipliers were estimated by NNLS (the solution had none).
    objective : float
        (1/2) z^T Q z + F^T z at the solution's z.
    reason : str
        Empty when ``ok``; else which check failed, with its numbers.
    """

    ok: bool
    primal_residual: float
    stationarity: float
    dual_sign: float
    complementarity: float
    primal_tol: float
    stationarity_tol: float
    dual_tol: float
    duals: np.ndarray | None
    duals_estimated: bool
    objective: float
    reason: str = ""


def _has_alpha_rows(problem: LocalProblem) -> bool:
    p = problem.params
    return math.isfinite(p.alpha_min) or math.isfinite(p.alpha_max)


def row_labels(problem: LocalProblem) -> tuple[str, ...]:
    """Labels of the constraint rows in the order of the duals (§Certificate)."""
    m, n, c = problem.n_obstacles, problem.n_neighbours, problem.n_connected
    labels = [f"3b[{k}]" for k in range(m)] + [f"3c[{k}]" for k in range(m)]
    labels += [f"3d[{k}]" for k in range(n)] + [f"3e[{k}]" for k in range(n)]
    labels += [f"3f[{k}]" for k in range(c)] + [f"3g[{k}]" for k in range(c)]
    labels += ["3h", "3i", "3j[v]", "3j[omega]"]
    if _has_alpha_rows(problem):
        layout = problem.layout
        for block in ("alpha_obs_p", "alpha_obs_theta", "alpha_agent_p", "alpha_agent_theta", "alpha_conn_p", "alpha_conn_theta"):
            s = layout.block(block)
            labels += [f"A7[{block}][{k}]" for k in range(s.stop - s.start)]
    return tuple(labels)


def dense_qp(problem: LocalProblem) -> DenseQP:
    """Assemble QP (3) of ``problem`` densely, one row at a time.

    Rows in the order of ``docs/formalization.md`` (the order of the duals):
    (3b) x m, (3c) x m, (3d) x n, (3e) x n, (3f) x c, (3g) x c, (3h), (3i),
    (3j) for v, (3j) for omega, then the A7 alpha bounds (one row per alpha,
    in z order) only when ``alpha_min`` or ``alpha_max`` is finite.
    """
    p = problem.params
    layout = problem.layout
    pose = np.asarray(problem.pose, dtype=float)
    theta = float(pose[2])
    nz = layout.size
    V, OMEGA = 0, 1
    A_rows: list[np.ndarray] = []
    lower: list[float] = []
    upper: list[float] = []

    def cbf_row(b: barriers.BarrierValue, alpha_index: int, pdot_j: np.ndarray) -> None:
        # dB/dt >= -alpha B  <=>  c_v v + c_omega omega + B alpha >= -grad_{p_j} B . pdot_j
        c_v, c_omega = b.input_coefficients(theta)
        row = np.zeros(nz)
        row[V], row[OMEGA], row[alpha_index] = c_v, c_omega, b.value
        A_rows.append(row)
        lower.append(-b.neighbour_rate(pdot_j))
        upper.append(math.inf)

    def clf_row(f: barriers.BarrierValue, delta_index: int, rate: float) -> None:
        # dV/dt <= -lambda V + delta  <=>  c_v v + c_omega omega - delta <= -lambda V
        c_v, c_omega = f.input_coefficients(theta)
        row = np.zeros(nz)
        row[V], row[OMEGA], row[delta_index] = c_v, c_omega, -1.0
        A_rows.append(row)
        lower.append(-math.inf)
        upper.append(-rate * f.value)

    still = np.zeros(2)
    obs_p, obs_t = layout.block("alpha_obs_p").start, layout.block("alpha_obs_theta").start
    for k in range(problem.n_obstacles):  # (3b)
        b = barriers.obstacle_distance_barrier(pose, problem.obstacle_points[k], p.safety_distance)
        cbf_row(b, obs_p + k, still)
    for k in range(problem.n_obstacles):  # (3c)
        b = barriers.obstacle_heading_barrier(pose, problem.obstacle_points[k], float(problem.obstacle_curvature[k]), p.theta_threshold)
        cbf_row(b, obs_t + k, still)

    velocities = [barriers.neighbour_velocity(problem.neighbour_poses[k], problem.neighbour_controls[k]) for k in range(problem.n_neighbours)]
    positions = [np.asarray(problem.neighbour_poses[k][:2], dtype=float) for k in range(problem.n_neighbours)]
    ag_p, ag_t = layout.block("alpha_agent_p").start, layout.block("alpha_agent_theta").start
    for k in range(problem.n_neighbours):  # (3d)
        cbf_row(barriers.agent_distance_barrier(pose, positions[k], p.safety_distance), ag_p + k, velocities[k])
    for k in range(problem.n_neighbours):  # (3e)
        cbf_row(barriers.agent_heading_barrier(pose, positions[k], p.theta_threshold), ag_t + k, velocities[k])
    cn_p, cn_t = layout.block("alpha_conn_p").start, layout.block("alpha_conn_theta").start
    for k in range(problem.n_connected):  # (3f)
        cbf_row(barriers.connectivity_distance_barrier(pose, positions[k], p.connect_radius), cn_p + k, velocities[k])
    for k in range(problem.n_connected):  # (3g)
        cbf_row(barriers.connectivity_heading_barrier(pose, positions[k], p.theta_connect_threshold), cn_t + k, velocities[k])

    delta = layout.block("delta").start
    clf_row(barriers.goal_distance_lyapunov(pose, problem.goal), delta, p.lambda_p)  # (3h)
    clf_row(barriers.goal_heading_lyapunov(pose, problem.goal, p.theta_goal_threshold), delta + 1, p.lambda_theta)  # (3i)

    for index, lo, hi in ((V, p.v_min, p.v_max), (OMEGA, -p.omega_max, p.omega_max)):  # (3j)
        row = np.zeros(nz)
        row[index] = 1.0
        A_rows.append(row)
        lower.append(lo)
        upper.append(hi)
    if _has_alpha_rows(problem):  # A7
        for index in range(layout.alphas.start, layout.alphas.stop):
            row = np.zeros(nz)
            row[index] = 1.0
            A_rows.append(row)
            lower.append(p.alpha_min)
            upper.append(p.alpha_max)

    q_diag = np.r_[p.weight_v, p.weight_omega, np.full(layout.alphas.stop - layout.alphas.start, p.weight_alpha),
                   p.weight_delta, p.weight_delta]
    u_prev = np.asarray(problem.u_prev, dtype=float)
    F = np.r_[-p.weight_v * u_prev[0], -p.weight_omega * u_prev[1],
              -np.ones(layout.alphas.stop - layout.alphas.start), 1.0, 1.0]
    A = np.vstack(A_rows) if A_rows else np.zeros((0, nz))
    return DenseQP(np.diag(q_diag), F, A, np.asarray(lower), np.asarray(upper), row_labels(problem))


def _estimate_duals(qp: DenseQP, z: np.ndarray, Az: np.ndarray, active: float) -> np.ndarray:
    """NNLS multipliers on the rows with slack <= ``active * (1 + |bound|)``,
    each with the sign its active bound allows (the convention above)."""
    residual = qp.Q @ z + qp.F
    columns, where, signs = [], [], []
    for r in range(len(Az)):
        lo, hi = qp.lower[r], qp.upper[r]
        if math.isfinite(hi) and hi - Az[r] <= active * (1 + abs(hi)):
            columns.append(qp.A[r]), where.append(r), signs.append(1.0)
        if math.isfinite(lo) and Az[r] - lo <= active * (1 + abs(lo)):
            columns.append(-qp.A[r]), where.append(r), signs.append(-1.0)
    y = np.zeros(len(Az))
    if columns:
        mu, _ = nnls(np.column_stack(columns), -residual)
        for r, s, value in zip(where, signs, mu):
            y[r] += s * value
    return y


def certify(problem: LocalProblem, solution: LocalSolution, *, tol: float = DEFAULT_TOL) -> Certificate:
    """Check a solution of QP (3) against the KKT conditions.

    Parameters
    ----------
    problem : LocalProblem
    solution : LocalSolution
        Its ``z`` (whole decision vector, ``VariableLayout`` order) and, when
        present, its ``duals`` (rows of :func:`row_labels`, sign convention of
        ``docs/formalization.md`` §Certificate).
    tol : float
        Relative tolerance; the thresholds are in the module docstring.

    Returns
    -------
    Certificate
        Never raises on a bad solution: a missing or non-finite z, or duals
        of the wrong length, give ``ok=False`` with the reason.
    """
    qp = dense_qp(problem)
    nr, nz = qp.A.shape
    z = None if solution.z is None else np.asarray(solution.z, dtype=float).reshape(-1)

    def failed(reason: str) -> Certificate:
        inf = math.inf
        return Certificate(False, inf, inf, inf, inf, 0.0, 0.0, 0.0, None, False, math.nan, reason)

    if z is None:
        return failed("no decision vector z")
    if z.shape != (nz,):
        return failed(f"z has {z.size} entries, the layout has {nz}")
    if not np.all(np.isfinite(z)):
        return failed("z is not finite")
    Az = qp.A @ z
    if solution.duals is None:
        # Widen the nearly-active set only when the strict one cannot explain
        # stationarity, so that a slack row is not given a spurious multiplier.
        best = None
        for active in (10.0 * tol, ACTIVE_FACTOR * tol):
            candidate = _residuals(qp, z, Az, _estimate_duals(qp, z, Az, active), tol, True)
            if best is None or candidate.ok or _badness(candidate) < _badness(best):
                best = candidate
            if candidate.ok:
                break
        return best
    y = np.asarray(solution.duals, dtype=float).reshape(-1)
    if y.shape != (nr,):
        return failed(f"duals have {y.size} entries, QP (3) has {nr} rows")
    if not np.all(np.isfinite(y)):
        return failed("duals are not finite")
    return _residuals(qp, z, Az, y, tol, False)


def _badness(c: Certificate) -> float:
    return max(c.primal_residual / c.primal_tol, c.stationarity / c.stationarity_tol,
               c.dual_sign / c.dual_tol, c.complementarity / c.primal_tol)


def _residuals(qp: DenseQP, z: np.ndarray, Az: np.ndarray, y: np.ndarray, tol: float, estimated: bool) -> Certificate:
    """The four residuals of the module docstring and their thresholds."""
    finite_lo, finite_hi = np.isfinite(qp.lower), np.isfinite(qp.upper)
    primal = float(np.max(np.r_[0.0, (Az - qp.upper)[finite_hi], (qp.lower - Az)[finite_lo]]))
    bounds = np.r_[qp.lower[finite_lo], qp.upper[finite_hi]]
    scale_primal = max(float(np.max(np.abs(Az), initial=0.0)), float(np.max(np.abs(bounds), initial=0.0)))
    primal_tol = tol * (1.0 + scale_primal)

    Qz, ATy = qp.Q @ z, qp.A.T @ y
    stationarity = float(np.max(np.abs(Qz + qp.F + ATy), initial=0.0))
    scale_stat = max(float(np.max(np.abs(Qz), initial=0.0)), float(np.max(np.abs(qp.F), initial=0.0)),
                     float(np.max(np.abs(ATy), initial=0.0)))
    stationarity_tol = tol * (1.0 + scale_stat)

    y_up, y_down = np.maximum(y, 0.0), np.maximum(-y, 0.0)
    dual_sign = float(np.max(np.r_[0.0, y_up[~finite_hi], y_down[~finite_lo]]))
    dual_tol = tol * (1.0 + float(np.max(np.abs(y), initial=0.0)))
    # y s / (1 + |y|) on each side with a finite bound: the product y s for
    # small multipliers, the slack itself for large ones
    slack_up = np.abs(np.where(finite_hi, qp.upper - Az, 0.0))
    slack_down = np.abs(np.where(finite_lo, Az - qp.lower, 0.0))
    comp = np.maximum(np.where(finite_hi, y_up * slack_up / (1.0 + y_up), 0.0),
                      np.where(finite_lo, y_down * slack_down / (1.0 + y_down), 0.0))
    complementarity = float(np.max(comp, initial=0.0))

    checks = (
        ("primal residual", primal, primal_tol),
        ("stationarity", stationarity, stationarity_tol),
        ("dual sign", dual_sign, dual_tol),
        ("complementarity", complementarity, primal_tol),
    )
    failures = [f"{name} {value:.3g} > {limit:.3g}" for name, value, limit in checks if not value <= limit]
    return Certificate(
        ok=not failures,
        primal_residual=primal,
        stationarity=stationarity,
        dual_sign=dual_sign,
        complementarity=complementarity,
        primal_tol=primal_tol,
        stationarity_tol=stationarity_tol,
        dual_tol=dual_tol,
        duals=y,
        duals_estimated=estimated,
        objective=qp.objective(z),
        reason="; ".join(failures),
    )
