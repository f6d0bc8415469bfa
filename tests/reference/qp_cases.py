"""Hand-built local QP (3) instances with answers worked out on paper."""

from __future__ import annotations

import math

import numpy as np

from reference.qp.problem import LocalProblem, QPParams

__all__ = ["make_problem", "head_on", "connectivity_edge", "free_path", "HEAD_ON_V", "connectivity_edge_v"]


def make_problem(pose, goal, *, u_prev=(0.0, 0.0), neighbours=(), controls=None, n_connected=0,
                 obstacle_points=(), curvature=(), params=None) -> LocalProblem:
    neighbours = np.asarray(neighbours, dtype=float).reshape(-1, 3)
    n = len(neighbours)
    controls = np.zeros((n, 2)) if controls is None else np.asarray(controls, dtype=float).reshape(-1, 2)
    points = np.asarray(obstacle_points, dtype=float).reshape(-1, 2)
    return LocalProblem(
        agent=0, pose=np.asarray(pose, dtype=float), goal=np.asarray(goal, dtype=float),
        u_prev=np.asarray(u_prev, dtype=float), neighbour_ids=np.arange(1, n + 1), neighbour_poses=neighbours,
        neighbour_controls=controls, n_connected=n_connected, obstacle_ids=np.arange(len(points)),
        obstacle_points=points, obstacle_curvature=np.asarray(curvature, dtype=float).reshape(-1),
        params=params or QPParams(),
    )


def head_on() -> LocalProblem:
    """Agent at the origin heading +x at 0.3 m/s toward its goal (3, 0); a
    neighbour (not connected) 0.3 m ahead coming straight at it at 0.3 m/s.

    With omega decoupled (eps = eps_g = 0), the QP reduces to
    min 1/2 v^2 - 0.3 v + 1/2 a^2 - a + 1/2 d^2 + d
    s.t. a >= 12 (v + 0.3)  [(3d): -0.3 (v + 0.3) + 0.025 a >= 0],
         d >= 4.5 - 3 v     [(3h)],
    both active: 154 v + 14.4 = 0.
    """
    return make_problem([0.0, 0.0, 0.0], [3.0, 0.0], u_prev=[0.3, 0.0],
                        neighbours=[[0.3, 0.0, math.pi]], controls=[[0.3, 0.0]])


HEAD_ON_V = -14.4 / 154.0


def connectivity_edge(gap: float = 1e-3, u_prev: float = 0.3) -> LocalProblem:
    """Agent at the origin heading +x toward its goal (3, 0), a connected,
    still neighbour straight behind it at R_c - gap: driving on breaks the edge."""
    return make_problem([0.0, 0.0, 0.0], [3.0, 0.0], u_prev=[u_prev, 0.0],
                        neighbours=[[-(1.7 - gap), 0.0, 0.0]], n_connected=1)


def connectivity_edge_v(gap: float = 1e-3, u_prev: float = 0.3) -> float:
    """Optimal v of :func:`connectivity_edge`.

    (3f): -D v + Bc a >= 0 with D = 1.7 - gap, Bc = (1.7^2 - D^2) / 2, so
    a >= k v, k = D / Bc; with (3h) d >= 4.5 - 3 v both active,
    (1 + k^2 + 9) v = u_prev + k + 16.5.  (omega is decoupled: g . e = 0.)
    """
    D = 1.7 - gap
    k = D / (0.5 * (1.7**2 - D**2))
    return (u_prev + k + 16.5) / (10.0 + k**2)


def free_path() -> LocalProblem:
    """No neighbours or obstacles, goal 2 m straight ahead: 5 v = 6 + v_prev
    unconstrained, so v saturates at v_max and omega = 0."""
    return make_problem([0.5, -0.5, 0.25], [0.5 + 2 * math.cos(0.25), -0.5 + 2 * math.sin(0.25)], u_prev=[0.1, 0.0])
