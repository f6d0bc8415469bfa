"""Barrier and Lyapunov functions of Sec. III-B against their definitions and
against finite differences (values, gradients, time derivatives)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from reference import barriers as b
from reference.dynamics import arc
from reference.obstacles import Box, Circle, Polygon

H = 1e-6


def floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


poses = st.tuples(floats(-2, 2), floats(-2, 2), floats(-math.pi, math.pi)).map(np.array)
points = st.tuples(floats(-2, 2), floats(-2, 2)).map(np.array)


def numeric_grad(f, x, h=H):
    x = np.asarray(x, dtype=float)
    g = np.zeros_like(x)
    for k in range(len(x)):
        e = np.zeros_like(x)
        e[k] = h
        g[k] = (f(x + e) - f(x - e)) / (2 * h)
    return g


def heading_error(pose, target):
    q = np.asarray(target) - pose[:2]
    return (pose[2] - math.atan2(q[1], q[0]) + math.pi) % (2 * math.pi) - math.pi


# ---------------------------------------------------------------- values


def test_agent_distance_barrier_is_zero_exactly_at_two_d_m():
    pose = np.array([0.0, 0.0, 0.3])
    assert b.agent_distance_barrier(pose, np.array([0.2, 0.0]), 0.1).value == pytest.approx(0.0, abs=1e-15)
    assert b.agent_distance_barrier(pose, np.array([0.0, 0.3]), 0.1).value == pytest.approx(0.5 * 0.09 - 0.02)
    assert b.agent_distance_barrier(pose, np.array([0.1, 0.0]), 0.1).value == pytest.approx(0.005 - 0.02)


def test_connectivity_distance_barrier_sign_matches_the_edge():
    pose = np.array([1.0, 1.0, 0.0])
    assert b.connectivity_distance_barrier(pose, np.array([1.0, 2.7]), 1.7).value == pytest.approx(0.0, abs=1e-12)
    assert b.connectivity_distance_barrier(pose, np.array([1.0, 2.0]), 1.7).value == pytest.approx(0.5 * (2.89 - 1.0))
    assert b.connectivity_distance_barrier(pose, np.array([1.0, 3.0]), 1.7).value < 0


def test_obstacle_distance_barrier_uses_r_obs_equal_d_m():
    pose = np.array([0.0, 0.0, 0.0])
    assert b.obstacle_distance_barrier(pose, np.array([0.1, 0.0]), 0.1).value == pytest.approx(0.0, abs=1e-15)
    assert b.obstacle_distance_barrier(pose, np.array([0.0, -0.5]), 0.1).value == pytest.approx(0.125 - 0.005)


def test_heading_barriers_are_zero_at_the_threshold_and_wrap():
    thr = math.pi / 6
    pose = np.array([0.0, 0.0, thr])  # neighbour straight along +x: eps = thr
    assert b.agent_heading_barrier(pose, np.array([1.0, 0.0]), thr).value == pytest.approx(0.0, abs=1e-15)
    assert b.connectivity_heading_barrier(pose, np.array([1.0, 0.0]), thr).value == pytest.approx(0.0, abs=1e-15)
    # theta_i - theta_ij = 2 pi - 0.1 wraps to -0.1, not 2 pi - 0.1
    pose = np.array([0.0, 0.0, math.pi - 0.05])
    target = np.array([math.cos(-math.pi + 0.05), math.sin(-math.pi + 0.05)])
    eps = -0.1
    got = b.agent_heading_barrier(pose, target, thr)
    assert got.value == pytest.approx(0.5 * eps**2 - 0.5 * thr**2, abs=1e-12)
    assert got.grad[2] == pytest.approx(eps, abs=1e-12)
    # straight ahead: eps = 0, inside the unsafe cone
    ahead = b.agent_heading_barrier(np.array([0.0, 0.0, 0.0]), np.array([0.5, 0.0]), thr)
    assert ahead.value == pytest.approx(-0.5 * thr**2)
    assert np.allclose(ahead.grad, 0.0) and np.allclose(ahead.grad_neighbour, 0.0)


def test_goal_functions_and_their_degenerate_case_at_the_goal():
    pose = np.array([1.0, 2.0, 0.7])
    vp = b.goal_distance_lyapunov(pose, np.array([4.0, 6.0]))
    assert vp.value == pytest.approx(12.5)
    assert np.allclose(vp.grad, [-3.0, -4.0, 0.0])
    at = b.goal_heading_lyapunov(pose, pose[:2].copy(), 0.05)
    assert at.value == pytest.approx(-0.5 * 0.05**2)
    assert np.allclose(at.grad, 0.0)
    assert b.goal_distance_lyapunov(pose, pose[:2].copy()).value == 0.0


def test_obstacle_heading_inside_and_on_a_flat_face():
    pose = np.array([0.3, 0.2, 1.0])
    inside = b.obstacle_heading_barrier(pose, pose[:2].copy(), 0.0, math.pi / 6)
    assert inside.value == pytest.approx(-0.5 * (math.pi / 6) ** 2)
    assert np.allclose(inside.grad, 0.0)
    face = b.obstacle_heading_barrier(pose, np.array([0.3, 1.0]), math.inf, math.pi / 6)
    eps = 1.0 - math.pi / 2
    assert face.value == pytest.approx(0.5 * eps**2 - 0.5 * (math.pi / 6) ** 2)
    assert np.allclose(face.grad, [0.0, 0.0, eps])


def test_neighbour_velocity():
    assert np.allclose(b.neighbour_velocity(np.array([5.0, 5.0, math.pi / 2]), np.array([0.2, 1.0])), [0.0, 0.2])


# ------------------------------------------------- gradients by differences

PAIRWISE = [
    ("agent_distance", lambda pose, q: b.agent_distance_barrier(pose, q, 0.1)),
    ("agent_heading", lambda pose, q: b.agent_heading_barrier(pose, q, math.pi / 6)),
    ("connectivity_distance", lambda pose, q: b.connectivity_distance_barrier(pose, q, 1.7)),
    ("connectivity_heading", lambda pose, q: b.connectivity_heading_barrier(pose, q, math.pi / 2)),
    ("goal_distance", lambda pose, q: b.goal_distance_lyapunov(pose, q)),
    ("goal_heading", lambda pose, q: b.goal_heading_lyapunov(pose, q, 0.05)),
]


@pytest.mark.parametrize("name,fn", PAIRWISE, ids=[n for n, _ in PAIRWISE])
@given(pose=poses, other=points)
def test_pairwise_gradients_match_finite_differences(name, fn, pose, other):
    assume(np.linalg.norm(other - pose[:2]) > 0.05)
    assume(abs(abs(heading_error(pose, other)) - math.pi) > 1e-3)  # away from the wrap
    value = fn(pose, other)
    g_self = numeric_grad(lambda x: fn(x, other).value, pose)
    assert np.allclose(value.grad, g_self, rtol=1e-5, atol=1e-5), (value.grad, g_self)
    if name.startswith("goal"):
        assert np.allclose(value.grad_neighbour, 0.0)
    else:
        g_other = numeric_grad(lambda q: fn(pose, q).value, other)
        assert np.allclose(value.grad_neighbour, g_other, rtol=1e-5, atol=1e-5), (value.grad_neighbour, g_other)


OBSTACLES = [
    Circle((0.5, 0.4), 0.6),
    Box((-0.3, -0.2), (0.6, 0.5)),
    Polygon(((0.0, -0.5), (0.9, 0.1), (0.2, 0.8), (-0.6, 0.2))),
]


def _obstacle_fd_ok(obstacle, pose, barrier):
    def value_at(x):
        closest, rho = obstacle.closest_feature(x[:2])
        return barrier(x, closest[0], rho[0]).value

    closest, rho = obstacle.closest_feature(pose[:2])
    analytic = barrier(pose, closest[0], rho[0]).grad
    numeric = numeric_grad(value_at, pose)
    return analytic, numeric


@pytest.mark.parametrize("obstacle", OBSTACLES, ids=["circle", "box", "polygon"])
@given(pose=st.tuples(floats(-3, 3), floats(-3, 3), floats(-math.pi, math.pi)).map(np.array))
def test_obstacle_gradients_match_finite_differences_through_the_closest_point(obstacle, pose):
    """The envelope-theorem gradient of B_{l,p} and the curvature-based rate
    of theta_o in B_{l,theta} agree with differences of the true function
    (closest point recomputed at every perturbed position)."""
    closest, rho = obstacle.closest_feature(pose[:2])
    dist = float(np.linalg.norm(closest[0] - pose[:2]))
    assume(dist > 0.05)
    # stay away from the switch between a face and a corner, where theta_o is not differentiable
    shifted = [obstacle.closest_feature(pose[:2] + s)[1][0] for s in ([2e-4, 0], [-2e-4, 0], [0, 2e-4], [0, -2e-4])]
    assume(all((math.isinf(r) == math.isinf(rho[0])) for r in shifted))
    q = closest[0] - pose[:2]
    eps = (pose[2] - math.atan2(q[1], q[0]) + math.pi) % (2 * math.pi) - math.pi
    assume(abs(abs(eps) - math.pi) > 1e-3)

    analytic, numeric = _obstacle_fd_ok(obstacle, pose, lambda x, c, r: b.obstacle_distance_barrier(x, c, 0.1))
    assert np.allclose(analytic, numeric, rtol=1e-5, atol=1e-5), (analytic, numeric)
    analytic, numeric = _obstacle_fd_ok(obstacle, pose, lambda x, c, r: b.obstacle_heading_barrier(x, c, r, math.pi / 6))
    assert np.allclose(analytic, numeric, rtol=1e-4, atol=1e-5), (analytic, numeric)


@given(pose=poses, other=points, u=st.tuples(floats(-0.3, 0.3), floats(-2, 2)).map(np.array),
       nb=st.tuples(floats(-math.pi, math.pi), floats(-0.3, 0.3)))
def test_time_derivative_matches_the_unicycle_flow(pose, other, u, nb):
    """dB/dt = c_v v + c_omega omega + grad_{p_j} B . pdot_j equals the
    derivative of B along the exact flow of both agents."""
    assume(np.linalg.norm(other - pose[:2]) > 0.1)
    assume(abs(abs(heading_error(pose, other)) - math.pi) > 1e-2)
    heading_j, v_j = nb
    pdot = v_j * np.array([math.cos(heading_j), math.sin(heading_j)])
    h = 1e-5
    for name, fn in PAIRWISE:
        def along(t):
            x = arc(pose[None], u[None], t)[0]
            return fn(x, other + t * pdot).value if not name.startswith("goal") else fn(x, other).value

        numeric = (along(h) - along(-h)) / (2 * h)
        value = fn(pose, other)
        analytic = value.time_derivative(pose[2], u, pdot if not name.startswith("goal") else np.zeros(2))
        assert analytic == pytest.approx(numeric, rel=1e-4, abs=1e-6), name


def test_input_coefficients_of_a_known_case():
    """Head-on neighbour 0.3 m ahead: dB_{ij,p}/dt = -0.3 (v - v_j cos(pi))."""
    pose = np.array([0.0, 0.0, 0.0])
    value = b.agent_distance_barrier(pose, np.array([0.3, 0.0]), 0.1)
    c_v, c_omega = value.input_coefficients(0.0)
    assert (c_v, c_omega) == pytest.approx((-0.3, 0.0))
    assert value.neighbour_rate(np.array([-0.3, 0.0])) == pytest.approx(-0.09)
    assert value.time_derivative(0.0, np.array([0.3, 1.0]), np.array([-0.3, 0.0])) == pytest.approx(-0.18)


def test_nonpositive_curvature_outside_the_obstacle_is_refused():
    with pytest.raises(ValueError, match="curvature"):
        b.obstacle_heading_barrier(np.array([0.0, 0.0, 0.0]), np.array([1.0, 0.0]), 0.0, math.pi / 6)
