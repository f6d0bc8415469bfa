"""The barrier and Lyapunov functions of Sec. III-B, one function each.

Every function takes one agent's pose ``x_i = (x, y, theta)`` (m, m, rad)
and the geometry it depends on (a closest obstacle point, a neighbour's
position, the goal), and returns a :class:`BarrierValue`: the value and the
gradients with respect to the agent's own state and, for the pairwise
functions, the neighbour's position.  The exact forms, and the choices
where the paper is silent (A2-A8), are those of ``docs/formalization.md``
§"QP (3): the functions".

Along the unicycle ``x' = v cos theta, y' = v sin theta, theta' = omega``
with a neighbour moving at ``pdot_j``, every function's time derivative is

    dB/dt = (grad_p B . e_i) v + (dB/dtheta) omega + grad_{p_j} B . pdot_j,

affine in ``u_i = (v, omega)`` (:meth:`BarrierValue.input_coefficients`).

Conventions: ``e_i = (cos theta, sin theta)``, ``perp(q) = (q_y, -q_x)``,
``wrap`` maps an angle to ``[-pi, pi)`` (A15).  Heading functions are
continuous at ``eps = +-pi`` but their gradient jumps there (the wrap).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .dynamics import wrap_angle
from .params import Params

__all__ = [
    "BarrierValue",
    "neighbour_velocity",
    "obstacle_distance_barrier",
    "obstacle_heading_barrier",
    "agent_distance_barrier",
    "agent_heading_barrier",
    "connectivity_distance_barrier",
    "connectivity_heading_barrier",
    "goal_distance_lyapunov",
    "goal_heading_lyapunov",
    "GOAL_RESOLUTION",
]

GOAL_RESOLUTION = 1e-8
"""Distance (m) within which an agent is at its goal for V_theta (A8): the
bearing's gradient ``g_g`` has size ``1 / ||p_gi - p_i||``, so that closer
than this the rows of (3i) carry coefficients beyond 1e8 that no two
assemblies of QP (3) round alike; the bearing is taken as undefined there."""

_NO_NEIGHBOUR = np.zeros(2)


@dataclass(frozen=True, eq=False)
class BarrierValue:
    """Value and gradients of one barrier (or Lyapunov) function at one state.

    Attributes
    ----------
    value : float
        The function's value (m^2 for the position functions, rad^2 for the
        heading functions).
    grad : ndarray, shape (3,)
        Gradient with respect to the agent's own state (x_i, y_i, theta_i):
        (m, m, rad^2) for position functions, (rad^2/m, rad^2/m, rad) for
        heading functions.
    grad_neighbour : ndarray, shape (2,)
        Gradient with respect to the neighbour's position p_j (zeros for the
        obstacle and goal functions, whose other argument is fixed).
    """

    value: float
    grad: np.ndarray
    grad_neighbour: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def input_coefficients(self, theta: float) -> tuple[float, float]:
        """(c_v, c_omega) with dB/dt = c_v v + c_omega omega + neighbour term.

        ``c_v = grad_p B . e_i`` (L_g B applied to v) and ``c_omega = dB/dtheta``.
        """
        e = np.array([math.cos(theta), math.sin(theta)])
        return float(self.grad[:2] @ e), float(self.grad[2])

    def neighbour_rate(self, pdot_j: np.ndarray) -> float:
        """The term ``dB/dx_j x_j' = grad_{p_j} B . pdot_j`` of Sec. III-B (m^2/s or rad^2/s)."""
        return float(self.grad_neighbour @ np.asarray(pdot_j, dtype=float))

    def time_derivative(self, theta: float, u: np.ndarray, pdot_j: np.ndarray = _NO_NEIGHBOUR) -> float:
        """dB/dt along the unicycle under input ``u = (v, omega)`` with the
        neighbour moving at ``pdot_j`` (m/s)."""
        c_v, c_omega = self.input_coefficients(theta)
        return c_v * float(u[0]) + c_omega * float(u[1]) + self.neighbour_rate(pdot_j)


def neighbour_velocity(neighbour_pose: np.ndarray, neighbour_control: np.ndarray) -> np.ndarray:
    """``pdot_j = v_j e_j``: a neighbour's planar velocity (m/s), shape (2,) (A11)."""
    theta = float(neighbour_pose[2])
    return float(neighbour_control[0]) * np.array([math.cos(theta), math.sin(theta)])


def _perp(q: np.ndarray) -> np.ndarray:
    return np.array([q[1], -q[0]])


def _wrap(a: float) -> float:
    return float(wrap_angle(a))


def _heading_error(pose: np.ndarray, target: np.ndarray) -> tuple[float, np.ndarray]:
    """``eps = wrap(theta - atan2(q))`` and ``g = perp(q) / ||q||^2`` for
    ``q = target - p`` (so ``grad_p atan2(q) = g``); both zero when ``q = 0``."""
    q = np.asarray(target, dtype=float) - pose[:2]
    q2 = float(q @ q)
    if q2 == 0.0:
        return 0.0, np.zeros(2)
    return _wrap(pose[2] - math.atan2(q[1], q[0])), _perp(q) / q2


def obstacle_distance_barrier(pose: np.ndarray, closest_point: np.ndarray, safety_distance: float) -> BarrierValue:
    """B_{l,p} of (3b): ``1/2 ||p_i - p_o||^2 - 1/2 r_obs^2`` with r_obs = d_m (A2).

    Parameters
    ----------
    pose : ndarray, shape (3,)
        (x, y, theta) of agent i, (m, m, rad).
    closest_point : ndarray, shape (2,)
        p_o, the point of the convex obstacle O_l closest to p_i (m).
    safety_distance : float
        d_m (m); r_obs is ``Params.obstacle_clearance`` = d_m.

    Returns
    -------
    BarrierValue
        Gradient ``(d_x, d_y, 0)`` with ``d = p_i - p_o`` (envelope theorem:
        the motion of p_o along the boundary does not change the distance to
        first order, O_l being convex).
    """
    pose = np.asarray(pose, dtype=float)
    d = pose[:2] - np.asarray(closest_point, dtype=float)
    value = 0.5 * float(d @ d) - 0.5 * Params.obstacle_clearance_for(safety_distance) ** 2
    return BarrierValue(value, np.array([d[0], d[1], 0.0]))


def obstacle_heading_barrier(
    pose: np.ndarray, closest_point: np.ndarray, curvature: float, theta_threshold: float
) -> BarrierValue:
    """B_{l,theta} of (3c): ``1/2 eps^2 - 1/2 theta_thr^2``, ``eps = wrap(theta_i - theta_o)`` (A4).

    ``theta_o = atan2(q)`` with ``q = p_o - p_i`` is the direction from the
    agent to its closest obstacle point; ``B >= 0`` means "not heading within
    theta_thr of the obstacle".

    Parameters
    ----------
    pose : ndarray, shape (3,)
    closest_point : ndarray, shape (2,)
        p_o (m).
    curvature : float
        rho (m): distance from p_i to the centre of curvature of the obstacle
        boundary at p_o (``LocalProblem.obstacle_curvature``; +inf on a flat
        face, where theta_o does not move with p_i).  Must be > 0 outside
        the obstacle.
    theta_threshold : float
        theta_thr (rad).

    Returns
    -------
    BarrierValue
        ``grad_p B = -eps grad_p theta_o`` with ``grad_p theta_o = perp(q) /
        (||q|| rho)``, ``dB/dtheta = eps``.  Inside the obstacle (q = 0):
        eps = 0 and grad_p theta_o = 0.

    Raises
    ------
    ValueError
        When ``curvature`` is not positive outside the obstacle.
    """
    pose = np.asarray(pose, dtype=float)
    q = np.asarray(closest_point, dtype=float) - pose[:2]
    norm_q = float(np.hypot(q[0], q[1]))
    if norm_q == 0.0:
        eps, grad_theta_o = 0.0, np.zeros(2)
    else:
        if not curvature > 0:
            raise ValueError(f"curvature distance must be positive (m), got {curvature!r}")
        eps = _wrap(pose[2] - math.atan2(q[1], q[0]))
        grad_theta_o = np.zeros(2) if math.isinf(curvature) else _perp(q) / (norm_q * curvature)
    value = 0.5 * eps**2 - 0.5 * theta_threshold**2
    grad_p = -eps * grad_theta_o
    return BarrierValue(value, np.array([grad_p[0], grad_p[1], eps]))


def agent_distance_barrier(pose: np.ndarray, neighbour_position: np.ndarray, safety_distance: float) -> BarrierValue:
    """B_{ij,p} of (3d): ``1/2 ||p_i - p_j||^2 - 1/2 (2 d_m)^2`` (A3).

    Parameters
    ----------
    pose : ndarray, shape (3,)
        Agent i's (x, y, theta).
    neighbour_position : ndarray, shape (2,)
        p_j (m).
    safety_distance : float
        d_m (m); agents keep ``Params.agent_clearance`` = 2 d_m apart.

    Returns
    -------
    BarrierValue
        ``grad = (d_x, d_y, 0)``, ``grad_neighbour = -d`` with ``d = p_i - p_j``.
    """
    pose = np.asarray(pose, dtype=float)
    d = pose[:2] - np.asarray(neighbour_position, dtype=float)
    value = 0.5 * float(d @ d) - 0.5 * Params.agent_clearance_for(safety_distance) ** 2
    return BarrierValue(value, np.array([d[0], d[1], 0.0]), -d)


def agent_heading_barrier(pose: np.ndarray, neighbour_position: np.ndarray, theta_threshold: float) -> BarrierValue:
    """B_{ij,theta} of (3e): ``1/2 eps^2 - 1/2 theta_thr^2``, ``eps = wrap(theta_i - theta_ij)``.

    ``theta_ij = atan2(q)``, ``q = p_j - p_i``: ``B >= 0`` means "not heading
    within theta_thr of neighbour j".

    Parameters
    ----------
    pose : ndarray, shape (3,)
    neighbour_position : ndarray, shape (2,)
        p_j (m).
    theta_threshold : float
        theta_thr (rad).

    Returns
    -------
    BarrierValue
        With ``g = perp(q) / ||q||^2`` (``grad_{p_i} theta_ij = g``,
        ``grad_{p_j} theta_ij = -g``): ``grad = (-eps g, eps)``,
        ``grad_neighbour = eps g``.  At ``p_i = p_j``: eps = 0, g = 0.
    """
    pose = np.asarray(pose, dtype=float)
    eps, g = _heading_error(pose, neighbour_position)
    value = 0.5 * eps**2 - 0.5 * theta_threshold**2
    return BarrierValue(value, np.array([-eps * g[0], -eps * g[1], eps]), eps * g)


def connectivity_distance_barrier(pose: np.ndarray, neighbour_position: np.ndarray, connect_radius: float) -> BarrierValue:
    """B~_{ij,p} of (3f): ``1/2 R_c^2 - 1/2 ||p_i - p_j||^2`` (A5, R_c = R_s by default).

    Parameters
    ----------
    pose : ndarray, shape (3,)
    neighbour_position : ndarray, shape (2,)
        p_j (m).
    connect_radius : float
        R_c (m).

    Returns
    -------
    BarrierValue
        ``grad = (-d, 0)``, ``grad_neighbour = d`` with ``d = p_i - p_j``.
    """
    pose = np.asarray(pose, dtype=float)
    d = pose[:2] - np.asarray(neighbour_position, dtype=float)
    value = 0.5 * connect_radius**2 - 0.5 * float(d @ d)
    return BarrierValue(value, np.array([-d[0], -d[1], 0.0]), d.copy())


def connectivity_heading_barrier(
    pose: np.ndarray, neighbour_position: np.ndarray, theta_connect_threshold: float
) -> BarrierValue:
    """B~_{ij,theta} of (3g): ``1/2 theta_c^2 - 1/2 eps^2``, eps as in (3e) (A6).

    ``B~ >= 0`` means "heading within theta_c of the direction to j".

    Parameters
    ----------
    pose : ndarray, shape (3,)
    neighbour_position : ndarray, shape (2,)
        p_j (m).
    theta_connect_threshold : float
        theta_c (rad).

    Returns
    -------
    BarrierValue
        The negated gradients of :func:`agent_heading_barrier`:
        ``grad = (eps g, -eps)``, ``grad_neighbour = -eps g``.
    """
    pose = np.asarray(pose, dtype=float)
    eps, g = _heading_error(pose, neighbour_position)
    value = 0.5 * theta_connect_threshold**2 - 0.5 * eps**2
    return BarrierValue(value, np.array([eps * g[0], eps * g[1], -eps]), -eps * g)


def goal_distance_lyapunov(pose: np.ndarray, goal: np.ndarray) -> BarrierValue:
    """V_p of (3h): ``1/2 ||p_i - p_gi||^2``.

    Parameters
    ----------
    pose : ndarray, shape (3,)
    goal : ndarray, shape (2,)
        p_gi (m).

    Returns
    -------
    BarrierValue
        ``grad = (p_i - p_gi, 0)``.
    """
    pose = np.asarray(pose, dtype=float)
    d = pose[:2] - np.asarray(goal, dtype=float)
    return BarrierValue(0.5 * float(d @ d), np.array([d[0], d[1], 0.0]))


def goal_heading_lyapunov(pose: np.ndarray, goal: np.ndarray, theta_goal_threshold: float) -> BarrierValue:
    """V_theta of (3i): ``1/2 eps_g^2 - 1/2 theta_gthr^2``, ``eps_g = wrap(theta_i - theta_ig)`` (A8).

    ``theta_ig = atan2(p_gi - p_i)`` is the bearing of the goal.

    Parameters
    ----------
    pose : ndarray, shape (3,)
    goal : ndarray, shape (2,)
        p_gi (m).
    theta_goal_threshold : float
        theta_gthr (rad), the half-width of the dead band.

    Returns
    -------
    BarrierValue
        With ``g_g = perp(p_gi - p_i) / ||p_gi - p_i||^2``:
        ``grad = (-eps_g g_g, eps_g)``.  At the goal -- within
        :data:`GOAL_RESOLUTION` of it -- eps_g = 0, g_g = 0.
    """
    pose = np.asarray(pose, dtype=float)
    offset = np.asarray(goal, dtype=float) - pose[:2]
    at_goal = math.hypot(float(offset[0]), float(offset[1])) <= GOAL_RESOLUTION
    eps, g = (0.0, np.zeros(2)) if at_goal else _heading_error(pose, goal)
    value = 0.5 * eps**2 - 0.5 * theta_goal_threshold**2
    return BarrierValue(value, np.array([-eps * g[0], -eps * g[1], eps]))
