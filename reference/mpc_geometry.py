"""Geometry for the MPC baseline: separating half-planes and reachability pruning.

The obstacle-avoidance condition ``dist(p, O) >= d_m`` is non-smooth for a
box or polygon (its gradient jumps where the closest feature changes from an
edge to a vertex).  The MPC replaces it, per agent, obstacle and horizon step,
by one *separating half-plane* ``n . p >= b + d_m``: with ``p_bar`` the
predicted position of the same step in the previous plan and ``c`` its
closest point on ``O``, ``n = (p_bar - c) / ||p_bar - c||`` and ``b = n . c``.
Since ``O`` is convex, ``n . (q - c) <= 0`` for every ``q`` in ``O`` (the
projection property), so ``n . p - b >= d_m`` implies ``dist(p, O) >= d_m``:
the half-plane is a sound, linear (hence smooth) inner approximation of the
safe set, re-linearised at every sampling instant.  When ``p_bar`` lies in
``O`` (no closest-point normal), the face of ``O`` with the largest signed
distance to ``p_bar`` is used, which is also a supporting half-plane.

Pruning uses the reachability bound ``||p(t_k) - p(t_0)|| <= k v_max dt``
(arc length bounds displacement): a constraint that no pair of admissible
trajectories can reach within the horizon is switched off, which leaves the
feasible set unchanged.
"""

from __future__ import annotations

import numpy as np

from .obstacles import Box, Circle, Obstacle, Polygon

__all__ = ["faces", "separating_halfplanes", "reach_steps", "is_polygonal"]


def faces(obstacle: Box | Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Outward unit normals and offsets of a convex polygon's faces.

    Parameters
    ----------
    obstacle : Box or Polygon

    Returns
    -------
    normals : ndarray, shape (F, 2)
    offsets : ndarray, shape (F,)
        ``n_f . q <= offsets_f`` for every point ``q`` of the obstacle (m).
    """
    if isinstance(obstacle, Box):
        (x0, y0), (x1, y1) = obstacle.min, obstacle.max
        v = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)
    else:
        v = np.asarray(obstacle.vertices, dtype=float)
    x, y = v[:, 0], v[:, 1]
    if np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) < 0:
        v = v[::-1]
    edge = np.roll(v, -1, axis=0) - v
    normals = np.column_stack((edge[:, 1], -edge[:, 0]))  # outward for counter-clockwise vertices
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return normals, np.einsum("fk,fk->f", normals, v)


def separating_halfplanes(obstacle: Box | Polygon, points: np.ndarray, *, eps: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Supporting half-planes of ``obstacle`` facing ``points``.

    Parameters
    ----------
    obstacle : Box or Polygon
        Convex.
    points : ndarray, shape (P, 2)
        Linearisation points ``p_bar`` (m).
    eps : float
        Distance (m) below which a point counts as inside (face rule).

    Returns
    -------
    normals : ndarray, shape (P, 2)
        Unit normals ``n``.
    offsets : ndarray, shape (P,)
        ``b`` such that ``n . q <= b`` for all ``q`` in the obstacle, so that
        ``n . p - b`` is a lower bound on ``dist(p, obstacle)`` (m).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    closest = obstacle.closest_point(points)
    d = points - closest
    dist = np.linalg.norm(d, axis=1)
    normals = np.empty_like(points)
    offsets = np.empty(len(points))
    out = dist > eps
    normals[out] = d[out] / dist[out, None]
    offsets[out] = np.einsum("pk,pk->p", normals[out], closest[out])
    if not out.all():
        fn, fb = faces(obstacle)
        signed = points[~out] @ fn.T - fb  # (P_in, F)
        best = np.argmax(signed, axis=1)
        normals[~out] = fn[best]
        offsets[~out] = fb[best]
    return normals, offsets


def reach_steps(clearance: np.ndarray, step_length: float, horizon: int) -> np.ndarray:
    """Which horizon steps a constraint with slack ``clearance`` can become active at.

    Parameters
    ----------
    clearance : ndarray, shape (...)
        How far (m) each constraint is from becoming active at the current
        state (e.g. ``||p_i - p_j|| - 2 d_m`` for a pair).
    step_length : float
        Largest possible decrease of the clearance per step (m): ``2 v_max
        dt`` for an agent pair (both move), ``v_max dt`` for an obstacle.
    horizon : int
        T.

    Returns
    -------
    ndarray of bool, shape (T, ...)
        ``active[k - 1]`` is true when step k can reach the constraint,
        i.e. ``clearance - k step_length <= 0``.
    """
    k = np.arange(1, horizon + 1).reshape((-1,) + (1,) * np.ndim(clearance))
    return np.asarray(clearance)[None] - k * step_length <= 0.0


def is_polygonal(obstacle: Obstacle) -> bool:
    """Whether ``obstacle`` is handled by half-planes (boxes, polygons) rather than exactly (circles)."""
    return not isinstance(obstacle, Circle)
