"""Vectorized assembly of QP (3) as padded sparse blocks (the OSQP build).

Written from ``docs/formalization.md`` (§QP (3): the functions, the program)
independently of the cvxpy reference (docs/architecture.md, independent oracles): it shares the problem
records of :mod:`reference.qp.problem` and nothing else.

The padded block and its fixed pattern (:class:`Padding`,
:class:`BlockPattern`, :func:`pattern_for`) live in
:mod:`reference.qp.osqp_pattern`, the batch :func:`assemble` returns
(:class:`QPBatch`) in :mod:`reference.qp.osqp_batch`; both are re-exported
here, where the build and its kernel import them.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .osqp_batch import QPBatch
from .osqp_pattern import INF, BlockPattern, Padding, padding_for, pattern_for
from .problem import LocalProblem, QPParams
from .step_problems import problem_counts

__all__ = ["Padding", "BlockPattern", "QPBatch", "pattern_for", "assemble", "padding_for", "INF", "GOAL_RESOLUTION"]

_TWO_PI = 2.0 * math.pi
GOAL_RESOLUTION = 1e-8
"""m: closer than this to its goal an agent has no bearing to it (docs/formalization.md, A8)."""


def _wrap(a: np.ndarray) -> np.ndarray:
    """Angles wrapped to [-pi, pi) (A15)."""
    return (a + math.pi) % _TWO_PI - math.pi


_PARAM_NAMES = tuple(QPParams.__dataclass_fields__)


def _param_arrays(problems: Sequence[LocalProblem]) -> dict[str, np.ndarray | float]:
    """The fields of QPParams as scalars (one shared params) or (K,) arrays."""
    first = problems[0].params
    if all(p.params is first for p in problems) or all(p.params == first for p in problems):
        return {name: float(getattr(first, name)) for name in _PARAM_NAMES}
    return {name: np.array([float(getattr(p.params, name)) for p in problems]) for name in _PARAM_NAMES}


def _ragged(parts: list[np.ndarray], width: int) -> np.ndarray:
    """Concatenate per-problem arrays (each (n_k, width) or (n_k,)) into (sum n_k, width)."""
    return np.concatenate(parts).reshape(-1, width) if parts else np.empty((0, width))


def _col(x: np.ndarray | float) -> np.ndarray | float:
    """A parameter as a column for (K, S) broadcasting (scalars unchanged)."""
    return x[:, None] if np.ndim(x) else x


def _heading_out_of_scope(problems: Sequence[LocalProblem], pat: BlockPattern, padding: Padding) -> np.ndarray:
    """Heading rows (3c), (3e) outside the heading-barrier scope (A38), shape (K, R - 2).

    Such a row keeps its place among the rows and its alpha among the
    variables, with zero coefficients and no bounds (its multiplier is 0).
    """
    K, nc = len(problems), pat.n_rows - 2
    off = np.zeros((K, nc), dtype=bool)
    if not any(p.heading_masked for p in problems):
        return off
    obstacles = np.zeros((K, padding.obstacles), dtype=bool)
    agents = np.zeros((K, padding.neighbours), dtype=bool)
    for k, p in enumerate(problems):
        obstacles[k, :p.n_obstacles] = ~p.obstacle_heading_active
        agents[k, :p.n_neighbours] = ~p.agent_heading_active
    for kind, mask in ((1, obstacles), (3, agents)):      # row kinds of (3c) and (3e)
        rows = np.flatnonzero(pat.row_kind[:nc] == kind)
        off[:, rows] = mask[:, pat.row_local[rows]]
    return off


def assemble(problems: Sequence[LocalProblem], padding: Padding) -> QPBatch:
    """QP (3) of every problem on one padded pattern, vectorized over the K problems.

    All targets an agent steers relative to -- its obstacles' closest points
    ``p_o``, its neighbours ``p_j`` and its goal ``p_g`` -- are handled as one
    (K, S) array of *slots*, ``S = Mp + Np + 1``, with ``q = target - p_i``
    (so ``d = -q``), ``eps = wrap(theta_i - atan2(q))`` and
    ``g = perp(q) / (||q|| s)`` where ``s = rho`` for an obstacle (A4) and
    ``||q||`` for a point; ``eps := 0, g := 0`` where ``q = 0``
    (``docs/formalization.md``).  Each row of (3b)-(3i) is then a signed
    gather of these slot quantities (``BlockPattern.row_slot``,
    ``row_sign``):

    ====== ================ ============== ======================== =====================
    row    v coefficient    omega coeff.   alpha coefficient (B)    bound
    ====== ================ ============== ======================== =====================
    (3b)   d.e              0              1/2|d|^2 - 1/2 d_m^2     >= 0
    (3c)   -eps g.e         eps            1/2 eps^2 - 1/2 thr^2    >= 0
    (3d)   d.e              0              1/2|d|^2 - 1/2 (2d_m)^2  >= d.pdot_j
    (3e)   -eps g.e         eps            1/2 eps^2 - 1/2 thr^2    >= -eps g.pdot_j
    (3f)   -d.e             0              1/2 R_c^2 - 1/2|d|^2     >= -d.pdot_j
    (3g)   eps g.e          -eps           1/2 thr_c^2 - 1/2 eps^2  >= eps g.pdot_j
    (3h)   (p - p_g).e      0              (delta_p: -1)            <= -lambda_p V_p
    (3i)   -eps_g g_g.e     eps_g          (delta_theta: -1)        <= -lambda_theta V_theta
    ====== ================ ============== ======================== =====================

    A heading row (3c) or (3e) out of scope (``LocalProblem.obstacle_heading_active``,
    ``agent_heading_active``, A38) has zero coefficients and no bounds; its
    alpha keeps F = -1 and takes its free value.

    Parameters
    ----------
    problems : sequence of LocalProblem, length K >= 1
        Each must fit ``padding`` (:meth:`Padding.fits`).
    padding : Padding

    Returns
    -------
    QPBatch
    """
    K = len(problems)
    pat = pattern_for(padding)
    R = pat.n_rows
    prm = _param_arrays(problems)
    counts = _counts(problems, padding)
    head = np.concatenate([np.concatenate((p.pose, p.goal, p.u_prev)) for p in problems]).astype(float).reshape(K, 7)
    pos, theta, goal, u_prev = head[:, 0:2], head[:, 2:3], head[:, 3:5], head[:, 5:7]
    target, scale, pdot = _slots(problems, counts, padding, goal)
    qq, eps, stacked = _slot_quantities(target, scale, pdot, pos, theta, padding.obstacles)
    nc = R - 2
    act = pat.row_local[None, :] < counts[:, pat.row_count[:nc]]   # (K, R - 2)
    bounded = act & ~_heading_out_of_scope(problems, pat, padding)  # A38: such a row stays, without bounds
    lo, hi = _row_bounds(pat, prm, stacked[3], qq, eps, act, bounded)
    data = _constraint_data(pat, prm, stacked, bounded)
    var_mask = np.ones((K, pat.nz), dtype=bool)
    var_mask[:, 2:R] = act
    row_mask = np.ones((K, pat.n_con), dtype=bool)
    row_mask[:, :nc] = act
    if padding.alpha_bounds:
        row_mask[:, R + 2:] = act
    P, qv = _objective(pat, prm, act, u_prev)
    return QPBatch(pattern=pat, P=P, q=qv, A=data, l=lo, u=hi, var_mask=var_mask, row_mask=row_mask,
                   counts=counts)


def _counts(problems: Sequence[LocalProblem], padding: Padding) -> np.ndarray:
    """(m, n, c) of every problem, shape (K, 3); a ValueError if one does not fit ``padding``."""
    Mp, Np, Cp = padding.obstacles, padding.neighbours, padding.connected
    counts = problem_counts(problems)
    if (counts > np.array([Mp, Np, Cp])).any():
        raise ValueError(f"a problem does not fit {padding}")
    return counts


def _slots(problems: Sequence[LocalProblem], counts: np.ndarray, padding: Padding,
           goal: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The slots of every problem (see :func:`assemble`): targets, curvature scale, neighbour velocities.

    Returns
    -------
    target : ndarray, shape (K, S, 2)
        Obstacle closest points, neighbour positions, the goal last.
    scale : ndarray, shape (K, S)
        rho of an obstacle (A4); 0 for points (their scale is ``||q||``).
    pdot : ndarray, shape (K, S, 2)
        Neighbour velocities pdot_j; zero elsewhere.
    """
    K = len(problems)
    Mp = padding.obstacles
    S = Mp + padding.neighbours + 1
    m, n = counts[:, 0], counts[:, 1]
    target = np.zeros((K, S, 2))
    scale = np.zeros((K, S))         # 0 -> ||q|| (points); rho for obstacles
    pdot = np.zeros((K, S, 2))
    target[:, S - 1] = goal
    total_m, total_n = int(m.sum()), int(n.sum())
    if total_m:
        rows = np.repeat(np.arange(K), m)
        cols = np.arange(total_m) - np.repeat(np.cumsum(m) - m, m)
        target[rows, cols] = _ragged([p.obstacle_points for p in problems], 2)
        scale[rows, cols] = _ragged([p.obstacle_curvature for p in problems], 1)[:, 0]
    if total_n:
        rows = np.repeat(np.arange(K), n)
        cols = Mp + np.arange(total_n) - np.repeat(np.cumsum(n) - n, n)
        nb = _ragged([p.neighbour_poses for p in problems], 3)
        speed = _ragged([p.neighbour_controls for p in problems], 2)[:, 0]
        target[rows, cols] = nb[:, :2]
        pdot[rows, cols] = speed[:, None] * np.column_stack((np.cos(nb[:, 2]), np.sin(nb[:, 2])))
    return target, scale, pdot


def _slot_quantities(target: np.ndarray, scale: np.ndarray, pdot: np.ndarray, pos: np.ndarray, theta: np.ndarray,
                     obstacles: int) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """The quantities of every slot the rows gather (see :func:`assemble`).

    Returns ``qq = ||q||^2`` and ``eps``, shape (K, S), and the stacked
    (K, 2S) arrays -- position part then heading part of every slot -- of
    the v coefficients, the omega coefficients, the alpha coefficients
    without their constants and the lower bounds: ``(AV, AW, BB, LO)``.
    """
    K, S = scale.shape
    is_point = np.ones(S, dtype=bool)
    is_point[:obstacles] = False
    q = target - pos[:, None, :]
    qx, qy = q[..., 0], q[..., 1]
    qq = qx * qx + qy * qy
    norm = np.sqrt(qq)
    zero = norm == 0.0
    zero[:, S - 1] = norm[:, S - 1] <= GOAL_RESOLUTION  # at the goal (A8)
    cos_t, sin_t = np.cos(theta), np.sin(theta)          # (K, 1)
    eps = np.where(zero, 0.0, _wrap(theta - np.arctan2(qy, qx)))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        den = norm * np.where(is_point, norm, scale)      # 0 * inf (agent on a flat face) -> nan -> g = 0
        inv = 1.0 / den                                   # a subnormal den overflows: inv = inf
        inv = np.where((den > 0.0) & np.isfinite(inv) & ~zero, inv, 0.0)
    gx, gy = qy * inv, -qx * inv                          # g = perp(q) / (||q|| s)
    d_e = -(qx * cos_t + qy * sin_t)                      # d . e_i, d = -q
    ge = gx * cos_t + gy * sin_t                          # g . e_i
    d_pd = -(qx * pdot[..., 0] + qy * pdot[..., 1])       # d . pdot_j
    g_pd = gx * pdot[..., 0] + gy * pdot[..., 1]          # g . pdot_j

    # Stacked (K, 2S): position part then heading part of every slot.
    AV = np.concatenate((d_e, -eps * ge), axis=1)
    AW = np.concatenate((np.zeros((K, S)), eps), axis=1)
    BB = np.concatenate((0.5 * qq, 0.5 * eps * eps), axis=1)
    LO = np.concatenate((d_pd, -eps * g_pd), axis=1)
    return qq, eps, (AV, AW, BB, LO)


def _row_bounds(pat: BlockPattern, prm: dict[str, np.ndarray | float], LO: np.ndarray, qq: np.ndarray, eps: np.ndarray,
                act: np.ndarray, bounded: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The row bounds (l, u) of every block, shape (K, n_con): (3b)-(3i), the box (3j), the alpha bounds (A7)."""
    K, S = qq.shape
    R = pat.n_rows
    nc = R - 2
    slot, sign = pat.row_slot, pat.row_sign
    lo = np.full((K, pat.n_con), -INF)
    hi = np.full((K, pat.n_con), INF)
    lo[:, :nc] = np.where(bounded, LO[:, slot[:nc]] * sign[:nc], -INF)
    # CLFs (3h), (3i) (A8): V_p = 1/2 ||p - p_g||^2, V_theta = 1/2 eps_g^2 - 1/2 thr_g^2.
    hi[:, nc] = -prm["lambda_p"] * 0.5 * qq[:, S - 1]
    hi[:, nc + 1] = -prm["lambda_theta"] * (0.5 * eps[:, S - 1] ** 2 - 0.5 * prm["theta_goal_threshold"] ** 2)
    # Input box (3j) (A10) and alpha bounds (A7).
    lo[:, R], hi[:, R] = prm["v_min"], prm["v_max"]
    lo[:, R + 1], hi[:, R + 1] = -prm["omega_max"], prm["omega_max"]
    if pat.padding.alpha_bounds:
        lo[:, R + 2:] = np.where(act, _col(prm["alpha_min"]), -INF)
        hi[:, R + 2:] = np.where(act, _col(prm["alpha_max"]), INF)
    return lo, hi


def _constraint_data(pat: BlockPattern, prm: dict[str, np.ndarray | float],
                     stacked: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], bounded: np.ndarray) -> np.ndarray:
    """The CSC data of A of every block in ``pat`` order, shape (K, nnz): the signed gathers of the slots."""
    AV, AW, BB, _LO = stacked
    K = AV.shape[0]
    slot, sign = pat.row_slot, pat.row_sign
    av = AV[:, slot] * sign
    aw = AW[:, slot] * sign
    nc = pat.n_rows - 2
    d_m = prm["safety_distance"]
    thr = prm["theta_threshold"]
    consts = np.stack(np.broadcast_arrays(
        -0.5 * d_m ** 2, -0.5 * thr ** 2, -0.5 * (2.0 * d_m) ** 2, -0.5 * thr ** 2,
        0.5 * prm["connect_radius"] ** 2, 0.5 * prm["theta_connect_threshold"] ** 2), axis=-1)
    coef = BB[:, slot[:nc]] * sign[:nc] + consts[..., pat.row_kind[:nc]]
    av[:, :nc] = np.where(bounded, av[:, :nc], 0.0)
    aw[:, :nc] = np.where(bounded, aw[:, :nc], 0.0)
    data = np.empty((K, pat.nnz))
    data[:] = pat.template
    data[:, pat.pos_v] = av
    data[:, pat.pos_w] = aw[:, pat.theta_rows]
    data[:, pat.pos_alpha] = np.where(bounded, coef, 0.0)
    return data


def _objective(pat: BlockPattern, prm: dict[str, np.ndarray | float], act: np.ndarray,
               u_prev: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The diagonal of Q and F of every block (3a) (A9), shapes (K, nz).

    Q = diag(w_v, w_omega, w_alpha.., w_delta, w_delta),
    F = (-w_v v_prev, -w_omega omega_prev, -1.., +1, +1); F = 0 at inactive alphas.
    """
    K = act.shape[0]
    R = pat.n_rows
    P = np.empty((K, pat.nz))
    P[:, 0], P[:, 1] = prm["weight_v"], prm["weight_omega"]
    P[:, 2:R] = _col(prm["weight_alpha"])
    P[:, R:] = _col(prm["weight_delta"])
    qv = np.empty((K, pat.nz))
    qv[:, 0:2] = -P[:, 0:2] * u_prev
    qv[:, 2:R] = np.where(act, -1.0, 0.0)
    qv[:, R:] = 1.0
    return P, qv
