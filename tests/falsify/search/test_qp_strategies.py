"""The local-QP strategies generate valid, consistent instances and reach the
boundary and degenerate cases they promise."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import Phase, find, given, settings
from hypothesis import strategies as st

from falsify.search.strategies import qp as qp_strategies
from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.obstacles import obstacle_from_json
from reference.params import Params
from reference.qp.problem import QPParams


@settings(max_examples=60)
@given(local_qp_problems(params=qp_params(), max_violation=0.01))
def test_generated_problems_are_well_formed(problem):
    n, m, c = problem.n_neighbours, problem.n_obstacles, problem.n_connected
    assert problem.pose.shape == (3,) and -math.pi <= problem.pose[2] < math.pi
    assert problem.neighbour_poses.shape == (n, 3) and problem.neighbour_controls.shape == (n, 2)
    assert problem.obstacle_points.shape == (m, 2) and problem.obstacle_curvature.shape == (m,)
    assert 0 <= c <= n and len(set(problem.neighbour_ids.tolist())) == n and problem.agent not in problem.neighbour_ids
    p = problem.params
    d_nb = np.linalg.norm(problem.neighbour_poses[:, :2] - problem.pose[:2], axis=1)
    assert np.all(d_nb >= Params.agent_clearance_for(p.safety_distance) - 0.01 - 1e-12) and np.all(d_nb <= p.connect_radius + 0.01 + 1e-12)
    assert np.all(np.abs(problem.neighbour_controls[:, 0]) <= p.v_max)
    d_ob = np.linalg.norm(problem.obstacle_points - problem.pose[:2], axis=1)
    assert np.all(d_ob >= p.safety_distance - 0.01 - 1e-9) and np.all(d_ob <= p.connect_radius + 1e-9)
    # the centre of curvature lies beyond the closest point (convex obstacles)
    assert np.all(problem.obstacle_curvature >= d_ob * (1 - 1e-9))
    assert p.v_min <= problem.u_prev[0] <= p.v_max and abs(problem.u_prev[1]) <= p.omega_max


@settings(max_examples=60)
@given(st.data())
def test_obstacles_are_valid_convex_shapes_whose_closest_point_is_the_drawn_one(data):
    position = np.array([data.draw(st.floats(-2, 2)), data.draw(st.floats(-2, 2))])
    heading = data.draw(st.floats(-math.pi, math.pi))
    obstacle = data.draw(qp_strategies._obstacle(position, heading, QPParams(), 0.0, 1.7))
    obstacle_from_json(obstacle.to_json(), "generated")  # convexity and shape validation
    closest, rho = obstacle.closest_feature(position)
    dist = float(np.linalg.norm(closest[0] - position))
    assert 0.1 - 1e-9 <= dist <= 1.7 + 1e-9
    assert rho[0] >= dist * (1 - 1e-9)


def _find(condition, **kwargs):
    # generation only: the point is that the case is reachable, not its minimal form
    return find(local_qp_problems(**kwargs), condition,
                settings=settings(max_examples=5000, database=None, phases=(Phase.generate,)))


def test_reaches_a_neighbour_exactly_on_the_safety_boundary_straight_ahead():
    def hit(p):
        if p.n_neighbours == 0:
            return False
        q = p.neighbour_poses[0, :2] - p.pose[:2]
        on_boundary = abs(np.linalg.norm(q) - 0.2) < 1e-12
        ahead = abs((math.atan2(q[1], q[0]) - p.pose[2] + math.pi) % (2 * math.pi) - math.pi) < 1e-6
        return on_boundary and ahead

    assert hit(_find(hit))


def test_reaches_the_connectivity_boundary_behind_a_connected_neighbour():
    def hit(p):
        if p.n_connected == 0:
            return False
        q = p.neighbour_poses[0, :2] - p.pose[:2]
        behind = abs(abs((math.atan2(q[1], q[0]) - p.pose[2] + math.pi) % (2 * math.pi) - math.pi) - math.pi) < 1e-6
        return abs(np.linalg.norm(q) - 1.7) < 1e-3 and behind

    assert hit(_find(hit))


def test_reaches_vertices_flat_faces_and_the_goal():
    vertex = _find(lambda p: p.n_obstacles > 0 and math.isclose(
        p.obstacle_curvature[0], float(np.linalg.norm(p.obstacle_points[0] - p.pose[:2])), rel_tol=1e-12))
    assert vertex.n_obstacles > 0
    face = _find(lambda p: p.n_obstacles > 0 and math.isinf(p.obstacle_curvature[0]))
    assert math.isinf(face.obstacle_curvature[0])
    at_goal = _find(lambda p: np.array_equal(p.goal, p.pose[:2]))
    assert np.array_equal(at_goal.goal, at_goal.pose[:2])
    inside = _find(lambda p: p.n_neighbours > 0 and np.linalg.norm(p.neighbour_poses[0, :2] - p.pose[:2]) < 0.2,
                   max_violation=0.005)
    assert np.linalg.norm(inside.neighbour_poses[0, :2] - inside.pose[:2]) >= 0.195 - 1e-12


@settings(max_examples=5)
@given(many=local_qp_problems(min_neighbours=9, max_neighbours=9, min_obstacles=5, max_obstacles=5, min_connected=9),
       empty=local_qp_problems(max_neighbours=0, max_obstacles=0))
def test_counts_respect_the_bounds(many, empty):
    assert (many.n_neighbours, many.n_obstacles, many.n_connected) == (9, 5, 9)
    assert many.layout.size == 2 + 2 * 5 + 2 * 9 + 2 * 9 + 2
    assert empty.n_neighbours == 0 and empty.n_obstacles == 0 and empty.layout.size == 4


@pytest.mark.parametrize("kwargs", [
    {"min_neighbours": 3, "max_neighbours": 2},
    {"min_obstacles": -1},
    {"min_connected": 5, "max_neighbours": 2},
    {"min_connected": 2, "max_connected": 1},
    {"max_violation": -0.1},
])
def test_bad_bounds_are_refused(kwargs):
    with pytest.raises(ValueError):
        local_qp_problems(**kwargs)


@settings(max_examples=40)
@given(local_qp_problems(min_neighbours=6, max_neighbours=9, max_obstacles=0))
def test_neighbours_are_mutually_safe(problem):
    q = problem.neighbour_poses[:, :2]
    d = np.linalg.norm(q[:, None] - q[None], axis=-1)
    d[np.arange(len(q)), np.arange(len(q))] = np.inf
    assert d.min() >= 0.2 - 1e-9
