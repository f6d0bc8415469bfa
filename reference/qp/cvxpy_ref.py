"""The reference solver of QP (3): cvxpy expressions, solved by Clarabel.

This is the suite's oracle (docs/architecture.md, independent oracles).  QP (3) is written the way the
paper writes it -- one cvxpy constraint per inequality (3b)-(3j), each
``dB/dt >= -alpha B`` or ``dV/dt <= -lambda V + delta`` -- with the numbers
(values, gradients, Lie derivatives) from :mod:`reference.barriers`.  It
shares the problem description (:class:`LocalProblem`) with the OSQP build
but none of its constraint assembly.

For speed the program is compiled once per shape ``(m, n, c, number of
heading rows in scope, alpha bounds)``
with cvxpy ``Parameter``s (DPP) and re-solved with new values; the numbers
are set from scratch at every solve and Clarabel is never warm-started, so
an answer depends on its problem only (bit for bit), not on earlier solves.

Every answer is checked by :func:`reference.qp.certificate.certify`: the
status is ``OPTIMAL`` only when the certificate passes, whatever Clarabel
says (A13).  ``solve`` never raises; a failure is a status with the message
in ``info``.
"""

from __future__ import annotations

import math
import time
import warnings
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import cvxpy as cp
import numpy as np

from .. import barriers
from .certificate import DEFAULT_TOL, certify
from .problem import LocalProblem, LocalSolution, SolveStatus

__all__ = ["CLARABEL_SETTINGS", "RETRY_SETTINGS", "CvxpyReferenceSolver"]

CLARABEL_SETTINGS: dict[str, Any] = {
    # Clarabel's own setting names (clarabel.DefaultSettings), passed through
    # cvxpy's solve(**kwargs); its defaults are 1e-8 and 200 iterations.
    "tol_gap_abs": 1e-10,
    "tol_gap_rel": 1e-10,
    "tol_feas": 1e-10,
    "tol_infeas_abs": 1e-10,
    "tol_infeas_rel": 1e-10,
    "tol_ktratio": 1e-8,
    "max_iter": 200,
}

RETRY_SETTINGS: dict[str, Any] = {"max_step_fraction": 0.9}
"""Settings of the one retry of a solve that ran out of iterations.  With
Clarabel's step fraction of 0.99 an interior-point iterate can settle into a
cycle (period 4, duality gap stuck near 1; tests/reference/data has such a
QP (3), from apartment-sealed under heading_scope=radius, where 1000
iterations do not help); shorter steps converge there in 15."""

# The six CBF families of QP (3): (row name, alpha block of z).
_CBF_FAMILIES = (
    ("3b", "alpha_obs_p"),
    ("3c", "alpha_obs_theta"),
    ("3d", "alpha_agent_p"),
    ("3e", "alpha_agent_theta"),
    ("3f", "alpha_conn_p"),
    ("3g", "alpha_conn_theta"),
)

_STATUS = {
    cp.INFEASIBLE: SolveStatus.INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: SolveStatus.INFEASIBLE,
    cp.UNBOUNDED: SolveStatus.UNBOUNDED,
    cp.UNBOUNDED_INACCURATE: SolveStatus.UNBOUNDED,
    cp.USER_LIMIT: SolveStatus.MAX_ITER,
    cp.SOLVER_ERROR: SolveStatus.ERROR,
}


@dataclass
class _Program:
    """One compiled cvxpy problem for a shape; its parameters get new values per solve."""

    problem: cp.Problem
    u: cp.Variable
    alphas: dict[str, cp.Variable]
    delta: cp.Variable
    par: dict[str, cp.Parameter]
    constraints: dict[str, cp.Constraint]
    sizes: dict[str, int]


def _rate(P: cp.Parameter, v: cp.Expression, omega: cp.Expression) -> cp.Expression:
    """dB/dt (or dV/dt) = c_v v + c_omega omega + grad_{p_j} B . pdot_j, affine in u,
    from a family's parameter ``P = (c_v, c_omega, neighbour term, B or lambda V)``."""
    return cp.multiply(P[0], v) + cp.multiply(P[1], omega) + P[2]


def _build(m: int, n: int, c: int, m_heading: int, n_heading: int, alpha_lo: bool, alpha_hi: bool) -> _Program:
    # Heading rows (3c), (3e) out of scope (A38) are left out: the program
    # imposes the first m_heading (n_heading) alphas of the family, which
    # hold the active rows' alphas (see _heading_order); the others appear
    # in the objective only.
    sizes = {"3b": m, "3c": m_heading, "3d": n, "3e": n_heading, "3f": c, "3g": c}
    u = cp.Variable(2, name="u")
    v, omega = u[0], u[1]
    variables = {"3b": m, "3c": m, "3d": n, "3e": n, "3f": c, "3g": c}
    alphas = {block: cp.Variable(variables[row], name=block) for row, block in _CBF_FAMILIES if variables[row]}

    def alpha(block: str, row: str) -> cp.Expression:
        var = alphas[block]
        return var if sizes[row] == var.size else var[: sizes[row]]
    delta = cp.Variable(2, name="delta")
    delta_p, delta_theta = delta[0], delta[1]
    # One parameter per family (one value assignment per solve): rows
    # (c_v, c_omega, neighbour term, B) for each CBF, (c_v, c_omega, 0, lambda V) for each CLF.
    par: dict[str, cp.Parameter] = {row: cp.Parameter((4, sizes[row]), name=row) for row, _ in _CBF_FAMILIES if sizes[row]}
    par["3h"] = cp.Parameter(4, name="3h")
    par["3i"] = cp.Parameter(4, name="3i")
    par["3j.b_u"] = cp.Parameter(4, name="b_u")

    def B(row: str) -> cp.Expression:
        return par[row][3]

    cons: dict[str, cp.Constraint] = {}
    if m:
        # (3b)  dB_{l,p}/dt >= -alpha_{l,p} B_{l,p},            l in M_i
        cons["3b"] = _rate(par["3b"], v, omega) >= -cp.multiply(alphas["alpha_obs_p"], B("3b"))
    if m_heading:
        # (3c)  dB_{l,theta}/dt >= -alpha_{l,theta} B_{l,theta},  l in M_i (in scope, A38)
        cons["3c"] = _rate(par["3c"], v, omega) >= -cp.multiply(alpha("alpha_obs_theta", "3c"), B("3c"))
    if n:
        # (3d)  dB_{ij,p}/dt >= -alpha_{ij,p} B_{ij,p},          j in N_i
        cons["3d"] = _rate(par["3d"], v, omega) >= -cp.multiply(alphas["alpha_agent_p"], B("3d"))
    if n_heading:
        # (3e)  dB_{ij,theta}/dt >= -alpha_{ij,theta} B_{ij,theta},  j in N_i (in scope, A38)
        cons["3e"] = _rate(par["3e"], v, omega) >= -cp.multiply(alpha("alpha_agent_theta", "3e"), B("3e"))
    if c:
        # (3f)  dB~_{ij,p}/dt >= -alpha~_{ij,p} B~_{ij,p},       j in N~_i
        cons["3f"] = _rate(par["3f"], v, omega) >= -cp.multiply(alphas["alpha_conn_p"], B("3f"))
        # (3g)  dB~_{ij,theta}/dt >= -alpha~_{ij,theta} B~_{ij,theta},  j in N~_i
        cons["3g"] = _rate(par["3g"], v, omega) >= -cp.multiply(alphas["alpha_conn_theta"], B("3g"))
    # (3h)  dV_p/dt <= -lambda_p V_p + delta_p
    cons["3h"] = _rate(par["3h"], v, omega) <= -par["3h"][3] + delta_p
    # (3i)  dV_theta/dt <= -lambda_theta V_theta + delta_theta
    cons["3i"] = _rate(par["3i"], v, omega) <= -par["3i"][3] + delta_theta
    # (3j)  A_u u <= b_u: v <= v_max, omega <= omega_max, -v <= -v_min, -omega <= omega_max
    A_u = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    cons["3j"] = A_u @ u <= par["3j.b_u"]
    # A7  alpha_min <= alpha <= alpha_max (only the finite sides)
    if alpha_lo:
        par["A7.alpha_min"] = cp.Parameter(name="alpha_min")
        for block, var in alphas.items():
            cons[f"A7.lo.{block}"] = var >= par["A7.alpha_min"]
    if alpha_hi:
        par["A7.alpha_max"] = cp.Parameter(name="alpha_max")
        for block, var in alphas.items():
            cons[f"A7.hi.{block}"] = var <= par["A7.alpha_max"]

    # (3a)  min 1/2 z^T Q z + F^T z,  z = (u, alphas..., delta), Q diagonal (A9)
    z = cp.hstack([u, *alphas.values(), delta])
    nz = 4 + sum(var.size for var in alphas.values())
    par["3a.q"] = cp.Parameter(nz, nonneg=True, name="Q_diag")
    par["3a.F"] = cp.Parameter(nz, name="F")
    objective = cp.Minimize(0.5 * cp.sum(cp.multiply(par["3a.q"], cp.square(z))) + par["3a.F"] @ z)
    problem = cp.Problem(objective, list(cons.values()))
    return _Program(problem, u, alphas, delta, par, cons, sizes)


def _heading_order(problem: LocalProblem) -> dict[str, np.ndarray]:
    """Per alpha block, the problem's index of each entry of the cvxpy
    variable: the heading families list their active rows first (A38)."""

    def order(mask: np.ndarray) -> np.ndarray:
        return np.r_[np.flatnonzero(mask), np.flatnonzero(~mask)].astype(int)

    return {"alpha_obs_theta": order(problem.obstacle_heading_active),
            "alpha_agent_theta": order(problem.agent_heading_active)}


def _set_rate(par: dict[str, cp.Parameter], name: str, values: list[barriers.BarrierValue], theta: float,
              pdot: list[np.ndarray]) -> None:
    rows = [(*b.input_coefficients(theta), b.neighbour_rate(w), b.value) for b, w in zip(values, pdot)]
    par[name].value = np.array(rows, dtype=float).T


def _set_values(prog: _Program, problem: LocalProblem) -> None:
    """Every parameter of ``prog`` from ``problem``, through reference.barriers."""
    p = problem.params
    pose = np.asarray(problem.pose, dtype=float)
    theta = float(pose[2])
    par = prog.par
    m, n, c = problem.n_obstacles, problem.n_neighbours, problem.n_connected
    still = [np.zeros(2)] * max(m, 1)
    points, rho = problem.obstacle_points, problem.obstacle_curvature
    if m:
        _set_rate(par, "3b", [barriers.obstacle_distance_barrier(pose, points[k], p.safety_distance) for k in range(m)],
                  theta, still)
    heading_obs = np.flatnonzero(problem.obstacle_heading_active)
    if heading_obs.size:
        _set_rate(par, "3c", [barriers.obstacle_heading_barrier(pose, points[k], float(rho[k]), p.theta_threshold)
                              for k in heading_obs], theta, still)
    positions = [np.asarray(problem.neighbour_poses[k][:2], dtype=float) for k in range(n)]
    pdot = [barriers.neighbour_velocity(problem.neighbour_poses[k], problem.neighbour_controls[k]) for k in range(n)]
    if n:
        _set_rate(par, "3d", [barriers.agent_distance_barrier(pose, q, p.safety_distance) for q in positions], theta, pdot)
    heading_nb = np.flatnonzero(problem.agent_heading_active)
    if heading_nb.size:
        _set_rate(par, "3e", [barriers.agent_heading_barrier(pose, positions[k], p.theta_threshold) for k in heading_nb],
                  theta, [pdot[k] for k in heading_nb])
    if c:
        _set_rate(par, "3f", [barriers.connectivity_distance_barrier(pose, q, p.connect_radius) for q in positions[:c]],
                  theta, pdot[:c])
        _set_rate(par, "3g", [barriers.connectivity_heading_barrier(pose, q, p.theta_connect_threshold)
                              for q in positions[:c]], theta, pdot[:c])
    for row, f, rate in (("3h", barriers.goal_distance_lyapunov(pose, problem.goal), p.lambda_p),
                         ("3i", barriers.goal_heading_lyapunov(pose, problem.goal, p.theta_goal_threshold), p.lambda_theta)):
        par[row].value = np.array([*f.input_coefficients(theta), 0.0, rate * f.value])
    par["3j.b_u"].value = np.array([p.v_max, p.omega_max, -p.v_min, p.omega_max])
    if "A7.alpha_min" in par:
        par["A7.alpha_min"].value = p.alpha_min
    if "A7.alpha_max" in par:
        par["A7.alpha_max"].value = p.alpha_max
    n_alpha = 2 * (m + n + c)
    u_prev = np.asarray(problem.u_prev, dtype=float)
    par["3a.q"].value = np.r_[p.weight_v, p.weight_omega, np.full(n_alpha, p.weight_alpha), p.weight_delta, p.weight_delta]
    par["3a.F"].value = np.r_[-p.weight_v * u_prev[0], -p.weight_omega * u_prev[1], -np.ones(n_alpha), 1.0, 1.0]


def _duals(prog: _Program, problem: LocalProblem) -> np.ndarray | None:
    """Multipliers in the row order and sign convention of docs/formalization.md §Certificate.

    cvxpy's multipliers are >= 0 for both ``>=`` and ``<=`` constraints; in
    the convention ``Q z + F + A^T y = 0`` a ``>=`` row gets ``y = -lambda``
    and a ``<=`` row ``y = +lambda``.
    """
    cons = prog.constraints

    def dual(name: str) -> np.ndarray:
        value = cons[name].dual_value
        if value is None:
            raise ValueError(f"no dual for {name}")
        return np.atleast_1d(np.asarray(value, dtype=float))

    order = _heading_order(problem)
    try:
        parts = []
        for row, block in _CBF_FAMILIES:
            if block not in prog.alphas:
                continue
            family = np.zeros(prog.alphas[block].size)
            if prog.sizes[row]:
                family[: prog.sizes[row]] = -dual(row)
            parts.append(_unpermute(family, order.get(block)))   # an inactive heading row has no bound: y = 0
        parts += [dual("3h"), dual("3i")]
        box = dual("3j")
        parts.append(np.array([box[0] - box[2], box[1] - box[3]]))
        if "A7.alpha_min" in prog.par or "A7.alpha_max" in prog.par:
            for block in prog.alphas:
                lo = dual(f"A7.lo.{block}") if f"A7.lo.{block}" in cons else 0.0
                hi = dual(f"A7.hi.{block}") if f"A7.hi.{block}" in cons else 0.0
                parts.append(_unpermute(np.broadcast_to(hi - lo, prog.alphas[block].shape), order.get(block)))
    except ValueError:
        return None
    return np.concatenate(parts)


def _unpermute(values: np.ndarray, order: np.ndarray | None) -> np.ndarray:
    """Entries of a cvxpy alpha variable back in the problem's row order."""
    values = np.asarray(values, dtype=float)
    if order is None:
        return values
    out = np.empty_like(values)
    out[order] = values
    return out


def _z(prog: _Program, problem: LocalProblem) -> np.ndarray:
    """z in ``VariableLayout`` order from the cvxpy variables."""
    order = _heading_order(problem)
    alphas = [_unpermute(var.value, order.get(block)) for block, var in prog.alphas.items()]
    return np.concatenate([prog.u.value, *alphas, prog.delta.value]).astype(float)


class CvxpyReferenceSolver:
    """QP (3) in cvxpy, solved by Clarabel at tight tolerances (the oracle).

    Parameters
    ----------
    settings : mapping, optional
        Clarabel settings overriding :data:`CLARABEL_SETTINGS`.
    certificate_tol : float
        ``tol`` of :func:`reference.qp.certificate.certify` deciding OPTIMAL
        versus INACCURATE.
    cache_size : int
        Compiled programs kept (one per problem shape).
    retry : mapping or None
        Settings of the one retry of a solve out of iterations
        (:data:`RETRY_SETTINGS`); None: no retry.
    """

    name = "cvxpy"

    def __init__(self, *, settings: dict[str, Any] | None = None, certificate_tol: float = DEFAULT_TOL,
                 cache_size: int = 64, retry: dict[str, Any] | None = RETRY_SETTINGS) -> None:
        self.settings = {**CLARABEL_SETTINGS, **(settings or {})}
        self.retry = None if retry is None else {**self.settings, **retry}
        self.certificate_tol = certificate_tol
        self.cache_size = cache_size
        self._programs: OrderedDict[tuple, _Program] = OrderedDict()

    def _program(self, problem: LocalProblem) -> _Program:
        p = problem.params
        key = (problem.n_obstacles, problem.n_neighbours, problem.n_connected,
               int(problem.obstacle_heading_active.sum()), int(problem.agent_heading_active.sum()),
               math.isfinite(p.alpha_min), math.isfinite(p.alpha_max))
        prog = self._programs.get(key)
        if prog is None:
            prog = _build(*key)
            self._programs[key] = prog
            while len(self._programs) > self.cache_size:
                self._programs.popitem(last=False)
        else:
            self._programs.move_to_end(key)
        return prog

    def solve(self, problem: LocalProblem) -> LocalSolution:
        """Solve one agent's QP (3); never raises.

        Returns
        -------
        LocalSolution
            ``status`` OPTIMAL only when the certificate passes (else
            INACCURATE when there is a z); INFEASIBLE, UNBOUNDED, MAX_ITER or
            ERROR from Clarabel's status (a solve out of iterations is
            retried once with :data:`RETRY_SETTINGS`, ``info["retried"]``);
            ERROR with ``info["message"]`` when building or solving raised.
            ``duals`` in the row order of ``docs/formalization.md`` §Certificate.
        """
        began = time.perf_counter()
        nan_u = np.full(2, np.nan)
        try:
            _check(problem)
            prog = self._program(problem)
            _set_values(prog, problem)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "solution may be inaccurate": the status says it
                # warm_start=False: cvxpy's default would update and reuse the previous
                # Clarabel solver, making the answer depend on earlier solves
                prog.problem.solve(solver=cp.CLARABEL, warm_start=False, **self.settings)
                retried = self.retry is not None and prog.problem.status == cp.USER_LIMIT
                if retried:
                    prog.problem.solve(solver=cp.CLARABEL, warm_start=False, **self.retry)
        except Exception as exc:  # noqa: BLE001 -- any failure is a status, never a crash
            return LocalSolution(u=nan_u, status=SolveStatus.ERROR, solve_time=time.perf_counter() - began,
                                 info={"message": f"{type(exc).__name__}: {exc}", "solver": "clarabel"})
        status = prog.problem.status
        stats = prog.problem.solver_stats
        info: dict[str, Any] = {
            "solver": "clarabel",
            "cvxpy_status": status,
            "iterations": getattr(stats, "num_iters", None),
            "clarabel_time": getattr(stats, "solve_time", None),
            "retried": retried,
        }
        if status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
            return LocalSolution(u=nan_u, status=_STATUS.get(status, SolveStatus.ERROR),
                                 solve_time=time.perf_counter() - began, info=info)
        z = _z(prog, problem)
        duals = _duals(prog, problem)
        candidate = LocalSolution(u=z[:2].copy(), status=SolveStatus.INACCURATE, z=z, duals=duals)
        cert = certify(problem, candidate, tol=self.certificate_tol)
        info.update(primal_residual=cert.primal_residual, stationarity=cert.stationarity,
                    complementarity=cert.complementarity, dual_sign=cert.dual_sign,
                    certificate=cert.reason or "ok")
        return LocalSolution(
            u=z[:2].copy(),
            status=SolveStatus.OPTIMAL if cert.ok else SolveStatus.INACCURATE,
            objective=cert.objective,
            z=z,
            duals=duals,
            solve_time=time.perf_counter() - began,
            info=info,
        )


def _check(problem: LocalProblem) -> None:
    """Refuse data cvxpy cannot take (the caller turns this into ERROR)."""
    p = problem.params
    if not all(math.isfinite(x) for x in (p.v_min, p.v_max, p.omega_max)):
        raise ValueError(f"input box (3j) must be finite, got v in [{p.v_min}, {p.v_max}], |omega| <= {p.omega_max}")
    if not 0 <= problem.n_connected <= problem.n_neighbours:
        raise ValueError(f"n_connected {problem.n_connected} outside 0..{problem.n_neighbours}")
