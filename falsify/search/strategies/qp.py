"""Hypothesis strategies for one agent's local QP (3) instance (``LocalProblem``).

For differential and robustness tests of QP (3) solvers (the cvxpy
reference, the OSQP build, plug-ins).  Every problem is geometrically
consistent: each obstacle is a real :class:`reference.Circle`, ``Box`` or
``Polygon`` placed so that its closest point to the agent lies at a chosen
distance and bearing, and ``obstacle_points`` / ``obstacle_curvature`` come
from that obstacle's own ``closest_feature``.

The generated instances concentrate on the hard cases:

* neighbours on the safety boundary ``||p_i - p_j|| = 2 d_m`` (+ up to 1 mm)
  and on the connectivity boundary ``R_c`` (- up to 1 mm), obstacles on
  ``d_m`` (+ up to 1 mm), with ``max_violation`` metres of penetration
  allowed past each boundary (sampling overshoot);
* near-degenerate geometry: neighbours and obstacles within 1 urad of the
  heading line, ahead or behind (``eps`` near 0 or at the wrap ``+-pi``),
  box corners and polygon vertices (curvature distance = distance),
  flat faces (curvature +inf), the agent at or within 1 mm of its goal;
* zero or many neighbours and obstacles, connected and unconnected ones.

Neighbours are mutually at least ``2 d_m - max_violation`` apart (a later
neighbour that would overlap an earlier one is turned along its circle, then
pushed outward); obstacles may overlap each other and the neighbours, which
changes nothing in agent i's QP.

Everything is drawn from bounded primitives (floats in fixed ranges,
``sampled_from`` modes), so a failing example shrinks to the agent at the
origin heading along +x, neighbours and obstacles exactly on a boundary,
straight ahead, with default parameters.

Public API: :func:`local_qp_problems`, :func:`qp_params`.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import strategies as st

from reference.obstacles import Box, Circle, Polygon
from reference.params import Params
from reference.qp.problem import LocalProblem, QPParams

__all__ = ["local_qp_problems", "qp_params"]

_TINY_ANGLE = 1e-6  # rad: "almost on the heading line"
_BOUNDARY_GAP = 1e-3  # m: "near a boundary"


def _floats(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(min_value=lo, max_value=hi, allow_nan=False, allow_infinity=False)


def qp_params() -> st.SearchStrategy[QPParams]:
    """QP (3) constants: the defaults, or varied gains and weights.

    Varied draws take ``lambda_p, lambda_theta`` in [0.1, 3] 1/s, weights in
    [0.1, 10], ``theta_threshold`` in [0.05, 1] rad, ``v_min`` in
    {-v_max, 0}, and, half the time, finite alpha bounds (A7) with
    ``alpha_min`` in [-1, 0] and ``alpha_max`` in [1, 20].  Shrinks to
    ``QPParams()``.
    """

    @st.composite
    def varied(draw: st.DrawFn) -> QPParams:
        d = QPParams()
        bounded = draw(st.booleans())
        return QPParams(
            v_min=draw(st.sampled_from((-d.v_max, 0.0))),
            lambda_p=draw(_floats(0.1, 3.0)),
            lambda_theta=draw(_floats(0.1, 3.0)),
            theta_threshold=draw(_floats(0.05, 1.0)),
            weight_v=draw(_floats(0.1, 10.0)),
            weight_omega=draw(_floats(0.1, 10.0)),
            weight_alpha=draw(_floats(0.1, 10.0)),
            weight_delta=draw(_floats(0.1, 10.0)),
            alpha_min=draw(_floats(-1.0, 0.0)) if bounded else -math.inf,
            alpha_max=draw(_floats(1.0, 20.0)) if bounded else math.inf,
        )

    return st.one_of(st.just(QPParams()), varied())


@st.composite
def _bearing(draw: st.DrawFn, heading: float) -> float:
    """Any direction, or within 1 urad of the heading line (ahead or behind)."""
    mode = draw(st.sampled_from(("ahead", "any", "behind")))
    if mode == "any":
        return draw(_floats(-math.pi, math.pi))
    offset = draw(_floats(-_TINY_ANGLE, _TINY_ANGLE))
    return heading + offset + (math.pi if mode == "behind" else 0.0)


@st.composite
def _distance(draw: st.DrawFn, boundaries: tuple[tuple[str, float, float], ...], lo: float, hi: float,
              max_violation: float) -> float:
    """A distance in [lo, hi], or on one of ``boundaries`` ((name, value, side):
    side +1 = the safe side is beyond, -1 = the safe side is below)."""
    mode = draw(st.sampled_from(tuple(name for name, _, _ in boundaries) + ("free",)))
    if mode == "free":
        return draw(_floats(lo, hi))
    _, value, side = next(b for b in boundaries if b[0] == mode)
    gap = draw(_floats(-max_violation, _BOUNDARY_GAP)) if max_violation > 0 else draw(_floats(0.0, _BOUNDARY_GAP))
    return value + side * gap


def _unit(angle: float) -> np.ndarray:
    return np.array([math.cos(angle), math.sin(angle)])


@st.composite
def _obstacle(draw: st.DrawFn, position: np.ndarray, heading: float, params: QPParams, max_violation: float,
              reach: float):
    """A convex obstacle whose closest point to ``position`` is at a drawn
    distance and bearing (exact constructions, no root finding)."""
    d_m = params.safety_distance
    dist = draw(_distance((("safety", d_m, 1.0),), d_m, reach, max_violation))
    dist = max(dist, 1e-6)  # the agent stays outside the obstacle itself
    u = _unit(draw(_bearing(heading)))
    p_o = position + dist * u  # the closest point
    kind = draw(st.sampled_from(("circle", "box_corner", "polygon_edge", "polygon_vertex")))
    size = draw(_floats(0.05, 1.0))
    if kind == "circle":
        return Circle(tuple((p_o + size * u).tolist()), size)
    if kind == "box_corner":
        # corner at p_o, the box extending away from the agent: p - p_o lies
        # in the corner's normal cone, so p_o is the closest point (rho = dist)
        far = p_o + np.where(u >= 0, 1.0, -1.0) * np.array([size, draw(_floats(0.05, 1.0))])
        return Box(tuple(np.minimum(p_o, far).tolist()), tuple(np.maximum(p_o, far).tolist()))
    sides = draw(st.integers(3, 6))
    back = math.atan2(-u[1], -u[0])  # direction from the centre back to the agent
    if kind == "polygon_vertex":
        centre = p_o + size * u
        angles = back + 2 * math.pi * np.arange(sides) / sides
        vertices = centre + size * np.column_stack((np.cos(angles), np.sin(angles)))
        vertices[0] = p_o  # exactly, so that the vertex is recognised as the closest feature
    else:
        centre = p_o + size * math.cos(math.pi / sides) * u
        angles = back + math.pi / sides + 2 * math.pi * np.arange(sides) / sides
        vertices = centre + size * np.column_stack((np.cos(angles), np.sin(angles)))
    return Polygon(tuple(tuple(v) for v in vertices.tolist()))


def _separated(position: np.ndarray, dist: float, bearing: float, others: list, separation: float,
               reach: float) -> np.ndarray:
    """The neighbour position at ``dist`` and ``bearing``, turned along its
    circle (then pushed outward) until it is ``separation`` away from the
    neighbours already placed: the agents around agent i are mutually safe."""
    placed = np.array([o[:2] for o in others]).reshape(-1, 2)

    def free(q: np.ndarray) -> bool:
        return not len(placed) or float(np.min(np.linalg.norm(placed - q, axis=1))) >= separation

    radius = dist
    while True:
        step = 2 * math.asin(min(1.0, separation / (2 * radius))) + 1e-9
        for k in range(int(2 * math.pi / step) + 1):
            q = position + radius * _unit(bearing + k * step)
            if free(q):
                return q
        radius += separation
        if radius > reach + 10 * separation:  # cannot happen for the counts drawn here
            raise AssertionError("no room for another neighbour")


def local_qp_problems(
    *,
    min_neighbours: int = 0,
    max_neighbours: int = 6,
    min_connected: int = 0,
    max_connected: int | None = None,
    min_obstacles: int = 0,
    max_obstacles: int = 4,
    params: QPParams | st.SearchStrategy[QPParams] | None = None,
    max_violation: float = 0.0,
    heading_masks: bool = False,
) -> st.SearchStrategy[LocalProblem]:
    """Valid, geometrically consistent ``LocalProblem`` instances (QP (3)).

    Parameters
    ----------
    min_neighbours, max_neighbours : int
        Size n of N_i (neighbours within R_c of the agent).
    min_connected, max_connected : int
        Size c of N~_i, the first c neighbours (clipped to n; default up to n).
    min_obstacles, max_obstacles : int
        Size m of M_i (obstacles whose closest point is within R_c).
    params : QPParams or strategy of QPParams, optional
        Default ``QPParams()``; pass :func:`qp_params` to vary the gains.
    max_violation : float
        How far (m) a neighbour or obstacle may be past its safety or
        connectivity boundary (0: all barriers start >= 0).
    heading_masks : bool
        Draw which heading rows (3c), (3e) are in scope (A38); default all.

    Returns
    -------
    SearchStrategy of LocalProblem
        Agent ``0`` at a pose in [-2, 2]^2 x [-pi, pi]; neighbours ``1..n``
        with poses and controls (``|v_j| <= v_max``, ``|omega_j| <= omega_max``);
        ``u_prev`` inside the input box.
    """
    if not 0 <= min_neighbours <= max_neighbours:
        raise ValueError(f"need 0 <= min_neighbours <= max_neighbours, got {min_neighbours}, {max_neighbours}")
    if not 0 <= min_obstacles <= max_obstacles:
        raise ValueError(f"need 0 <= min_obstacles <= max_obstacles, got {min_obstacles}, {max_obstacles}")
    if min_connected < 0 or (max_connected is not None and max_connected < min_connected):
        raise ValueError(f"need 0 <= min_connected <= max_connected, got {min_connected}, {max_connected}")
    if min_connected > max_neighbours:
        raise ValueError(f"min_connected {min_connected} exceeds max_neighbours {max_neighbours}")
    if max_violation < 0:
        raise ValueError(f"max_violation must be >= 0, got {max_violation}")
    params_strategy = st.just(QPParams()) if params is None else (st.just(params) if isinstance(params, QPParams) else params)

    @st.composite
    def build(draw: st.DrawFn) -> LocalProblem:
        p = draw(params_strategy)
        x, y = draw(_floats(-2.0, 2.0)), draw(_floats(-2.0, 2.0))
        theta = draw(_floats(-math.pi, math.pi))
        theta = float((theta + math.pi) % (2 * math.pi) - math.pi)
        position = np.array([x, y])
        reach = p.connect_radius

        goal_distance = draw(st.one_of(st.just(0.0), _floats(0.0, _BOUNDARY_GAP), _floats(0.0, 4.0)))
        goal = position + goal_distance * _unit(draw(_bearing(theta)))

        n = draw(st.integers(min_neighbours, max_neighbours))
        r_safe = Params.agent_clearance_for(p.safety_distance)
        nb_poses, nb_controls = [], []
        for _ in range(n):
            dist = draw(_distance((("safety", r_safe, 1.0), ("connectivity", reach, -1.0)),
                                  r_safe, reach, max_violation))
            dist = min(max(dist, 1e-6), reach + max_violation)
            q = _separated(position, dist, draw(_bearing(theta)), nb_poses, r_safe - max_violation, reach)
            toward = math.atan2(position[1] - q[1], position[0] - q[0])
            heading_j = draw(st.one_of(st.just(toward), _floats(-math.pi, math.pi)))
            nb_poses.append([q[0], q[1], float((heading_j + math.pi) % (2 * math.pi) - math.pi)])
            nb_controls.append([draw(st.one_of(st.just(0.0), _floats(-p.v_max, p.v_max))),
                                draw(st.one_of(st.just(0.0), _floats(-p.omega_max, p.omega_max)))])
        hi_c = n if max_connected is None else min(max_connected, n)
        c = draw(st.integers(min(min_connected, hi_c), hi_c))

        m = draw(st.integers(min_obstacles, max_obstacles))
        obstacles = [draw(_obstacle(position, theta, p, max_violation, reach)) for _ in range(m)]
        points, rho = np.empty((m, 2)), np.empty(m)
        for k, obstacle in enumerate(obstacles):
            closest, curvature = obstacle.closest_feature(position)
            points[k], rho[k] = closest[0], curvature[0]

        u_prev = np.array([draw(st.one_of(st.just(0.0), _floats(p.v_min, p.v_max))),
                           draw(st.one_of(st.just(0.0), _floats(-p.omega_max, p.omega_max)))])
        masks = {}
        if heading_masks:
            masks = {"obstacle_heading_active": np.array(draw(st.lists(st.booleans(), min_size=m, max_size=m)), bool),
                     "agent_heading_active": np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)), bool)}
        return LocalProblem(
            agent=0,
            pose=np.array([x, y, theta]),
            goal=goal,
            u_prev=u_prev,
            neighbour_ids=np.arange(1, n + 1, dtype=int),
            neighbour_poses=np.array(nb_poses, dtype=float).reshape(-1, 3),
            neighbour_controls=np.array(nb_controls, dtype=float).reshape(-1, 2),
            n_connected=int(c),
            obstacle_ids=np.arange(m, dtype=int),
            obstacle_points=points,
            obstacle_curvature=rho,
            params=p,
            **masks,
        )

    return build()
