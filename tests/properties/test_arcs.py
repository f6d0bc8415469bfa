import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference
from properties.arcs import accelerations, arc_poses, arc_positions, speeds

finite = st.floats(-5, 5, allow_nan=False)


def test_straight_line_and_half_circle():
    p = arc_poses(np.array([[0.0, 0.0, 0.0]]), np.array([[2.0, 0.0]]), 0.5)
    assert np.allclose(p, [[1.0, 0.0, 0.0]])
    # half a turn of radius 1 from the origin heading east ends at (0, 2) heading west
    q = arc_poses(np.array([[0.0, 0.0, 0.0]]), np.array([[math.pi, math.pi]]), 1.0)
    assert np.allclose(q, [[0.0, 2.0, math.pi]], atol=1e-12)


def test_tiny_turn_rate_is_continuous():
    a = arc_positions(np.array([[0.0, 0.0, 0.3]]), np.array([[1.0, 1e-9]]), 0.1)
    b = arc_positions(np.array([[0.0, 0.0, 0.3]]), np.array([[1.0, 0.0]]), 0.1)
    assert np.allclose(a, b, atol=1e-12)


@given(x=finite, y=finite, th=st.floats(-4, 4), v=st.floats(-3, 3), w=st.floats(-20, 20), s=st.floats(0, 0.5))
def test_agrees_with_the_reference_integrator(x, y, th, v, w, s):
    ours = arc_poses(np.array([[x, y, th]]), np.array([[v, w]]), s)
    theirs = reference.arc(np.array([[x, y, th]]), np.array([[v, w]]), s)
    assert np.allclose(ours, theirs, atol=1e-9)


@given(v=st.floats(-3, 3), w=st.floats(-20, 20))
def test_speed_and_acceleration_bound_the_arc(v, w):
    pose, u = np.array([0.1, -0.2, 0.7]), np.array([v, w])
    s = np.linspace(0, 0.2, 2001)
    pts = arc_positions(np.broadcast_to(pose, (len(s), 3)), np.broadcast_to(u, (len(s), 2)), s)
    step = np.linalg.norm(np.diff(pts, axis=0), axis=1) / np.diff(s)
    assert np.all(step <= speeds(u) + 1e-6)
    second = np.linalg.norm(pts[2:] - 2 * pts[1:-1] + pts[:-2], axis=1) / np.diff(s)[0] ** 2
    assert np.all(second <= accelerations(u) * (1 + 1e-4) + 1e-6)


def test_small_turns_follow_the_chord_formula_to_the_last_digits():
    # omega s / 2 below 1e-4 takes the series of sin(a) / a; the chord length v s sinc(a) against the
    # closed form 2 (v / omega) sin(omega s / 2), both to a few units in the last place
    v, s = 1.0, 1.0
    for omega in (1e-4, 1.8e-4, -1.8e-4, 1.9998e-4):
        a = omega * s / 2
        p = arc_positions(np.array([[3.0, -2.0, 0.0]]), np.array([[v, omega]]), s)[0]
        chord = 2 * v / omega * math.sin(a)
        assert math.hypot(p[0] - 3.0, p[1] + 2.0) == pytest.approx(chord, rel=4e-16, abs=0)
        assert math.atan2(p[1] + 2.0, p[0] - 3.0) == pytest.approx(a, rel=1e-12)


def test_speeds_and_accelerations_of_several_controls():
    u = np.array([[[0.5, -2.0], [-0.25, 4.0]], [[0.0, 3.0], [2.0, 0.0]]])
    assert speeds(u).tolist() == [[0.5, 0.25], [0.0, 2.0]]
    assert accelerations(u).tolist() == [[1.0, 1.0], [0.0, 0.0]]
