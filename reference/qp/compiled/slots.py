"""The slot terms of one padded block of QP (3), compiled (for :mod:`reference.qp.compiled.assembly`).

Every row (3b)-(3i) of a block takes its coefficients from one slot: an
obstacle's closest point, a neighbour or the goal.  :func:`block_slots`
computes the terms of every slot of a block with the same IEEE operations,
in the same order, as :func:`reference.qp.osqp_assembly.assemble` (see
:mod:`reference.qp.compiled.assembly` on where they can differ).
"""

from __future__ import annotations

import math

from ..osqp_assembly import GOAL_RESOLUTION
from ._jit import jit

__all__ = ["AV", "AW", "BB", "LO", "slot_terms", "block_slots"]

_TWO_PI = 2.0 * math.pi

# Columns of the per-slot terms: v coefficient, omega coefficient, alpha
# coefficient (before the constant of the row kind) and lower bound of a row.
AV, AW, BB, LO = 0, 1, 2, 3


@jit
def _wrap(a):
    """Angle ``a`` (rad) wrapped to [-pi, pi) (A15), as ``(a + pi) mod 2 pi - pi``."""
    return (a + math.pi) % _TWO_PI - math.pi


@jit
def slot_terms(out, s, S, qx, qy, scale, is_point, is_goal, theta, cos_t, sin_t, pdx, pdy):
    """Fill the position part ``out[s]`` and heading part ``out[S + s]`` of one slot.

    The slot's target is at ``q = target - p_i`` (m) from the agent (so
    ``d = -q``); with ``eps = wrap(theta_i - atan2(q))`` (rad) and
    ``g = perp(q) / (||q|| r)`` (1/m), ``r = rho`` for an obstacle (A4) and
    ``||q||`` for a point, the rows of the slot take (``assemble``'s table)

    ============ ============ ============== ============== ===============
    part         v coeff.     omega coeff.   alpha coeff.   lower bound
    ============ ============ ============== ============== ===============
    position     d.e          0              1/2 |d|^2      d.pdot_j
    heading      -eps g.e     eps            1/2 eps^2      -eps g.pdot_j
    ============ ============ ============== ============== ===============

    ``eps := 0`` and ``g := 0`` where q = 0 (for the goal slot: ||q|| <=
    1e-8, A8); ``g := 0`` also where ``||q|| r`` is 0, not finite, or so
    small (subnormal) that its inverse overflows; rho may be 0 or inf (the
    agent on a flat face: ``0 * inf`` is NaN).

    Parameters
    ----------
    out : ndarray, shape (2 S, 4)
        Columns ``AV, AW, BB, LO``.
    s, S : int
        Slot index and number of slots.
    qx, qy : float
        q (m).
    scale : float
        rho (m) of an obstacle slot; ignored for a point.
    is_point, is_goal : bool
    theta, cos_t, sin_t : float
        theta_i (rad) and its cosine and sine (e_i).
    pdx, pdy : float
        pdot_j (m/s) of a neighbour slot, else 0 (A11).

    Returns
    -------
    qq, eps : float
        ||q||^2 (m^2) and eps (rad).
    """
    qq = qx * qx + qy * qy
    norm = math.sqrt(qq)
    zero = norm <= GOAL_RESOLUTION if is_goal else norm == 0.0
    eps = 0.0 if zero else _wrap(theta - math.atan2(qy, qx))
    den = norm * (norm if is_point else scale)
    inv = 1.0 / den
    if zero or not (den > 0.0 and math.isfinite(inv)):
        inv = 0.0
    gx, gy = qy * inv, -qx * inv                 # g = perp(q) / (||q|| s)
    ge = gx * cos_t + gy * sin_t                 # g . e_i
    out[s, AV] = -(qx * cos_t + qy * sin_t)     # d . e_i
    out[s, AW] = 0.0
    out[s, BB] = 0.5 * qq
    out[s, LO] = -(qx * pdx + qy * pdy)         # d . pdot_j
    out[S + s, AV] = -eps * ge
    out[S + s, AW] = eps
    out[S + s, BB] = 0.5 * eps * eps
    out[S + s, LO] = -eps * (gx * pdx + gy * pdy)
    return qq, eps


@jit
def block_slots(out, x, y, theta, goal_x, goal_y, points, curvature, o0, m, nb_poses, nb_controls, n0, n,
                 c, Mp, Np):
    """The terms of every slot of one block: obstacles, neighbours, goal.

    Slots ``0..Mp`` hold the obstacles' closest points p_o (A2, A4),
    ``Mp..Mp+Np`` the neighbours p_j with pdot_j = v_j (cos theta_j,
    sin theta_j) (A11), slot ``S - 1`` the goal p_g (A8).  Unused slots
    feed only inactive rows and are zero -- except when c > n, where
    connectivity rows read unused slots: then every slot is computed as the
    NumPy assembly does, with the target at the origin.

    Parameters
    ----------
    out : ndarray, shape (2 S, 4)
        See :func:`slot_terms`.
    x, y, theta : float
        Pose of the agent (m, m, rad).
    goal_x, goal_y : float
        p_g (m).
    points, curvature : ndarray, shape (M, 2), (M,)
        Closest points (m) and curvature scales rho (m) of all problems; this
        block's are rows ``o0 .. o0 + m``.
    nb_poses, nb_controls : ndarray, shape (N, 3), (N, 2)
        Neighbour poses and controls of all problems; this block's are rows
        ``n0 .. n0 + n``.
    c : int
        Connected neighbours of the block.
    Mp, Np : int
        Obstacle and neighbour slots of the padding.

    Returns
    -------
    qq_goal, eps_goal : float
        ||p_i - p_g||^2 (m^2) and eps_g (rad) of the goal slot.
    """
    S = Mp + Np + 1
    qq_goal = eps_goal = 0.0
    cos_t, sin_t = math.cos(theta), math.sin(theta)
    every = c > n
    for s in range(S):
        tx = ty = scale = pdx = pdy = 0.0
        if s < Mp:
            if s < m:
                tx, ty, scale = points[o0 + s, 0], points[o0 + s, 1], curvature[o0 + s]
            elif not every:
                out[s, :] = 0.0
                out[S + s, :] = 0.0
                continue
        elif s < S - 1:
            j = s - Mp
            if j < n:
                tx, ty = nb_poses[n0 + j, 0], nb_poses[n0 + j, 1]
                speed, heading = nb_controls[n0 + j, 0], nb_poses[n0 + j, 2]
                pdx, pdy = speed * math.cos(heading), speed * math.sin(heading)
            elif not every:
                out[s, :] = 0.0
                out[S + s, :] = 0.0
                continue
        else:
            tx, ty = goal_x, goal_y
        qq, eps = slot_terms(out, s, S, tx - x, ty - y, scale, s >= Mp, s == S - 1, theta, cos_t, sin_t, pdx, pdy)
        if s == S - 1:
            qq_goal, eps_goal = qq, eps
    return qq_goal, eps_goal
