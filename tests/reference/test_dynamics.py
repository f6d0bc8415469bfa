"""The exact arc integration against a fine numerical integration."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from reference import arc, clip_controls, integrate, wrap_angle
from reference.dynamics import normalized_sinc


def _ode(t, z, v, w):
    return [v * np.cos(z[2]), v * np.sin(z[2]), w]


@given(
    st.floats(-3, 3), st.floats(-3, 3), st.floats(-np.pi, np.pi),
    st.floats(-1, 1), st.one_of(st.just(0.0), st.floats(-1e-9, 1e-9), st.floats(-3, 3)),
    st.floats(0.01, 1.0),
)
def test_arc_matches_fine_integration(x, y, theta, v, w, dt) -> None:
    exact = integrate(np.array([[x, y, theta]]), np.array([[v, w]]), dt)[0]
    fine = solve_ivp(_ode, (0, dt), [x, y, theta], args=(v, w), rtol=1e-12, atol=1e-12, method="DOP853").y[:, -1]
    np.testing.assert_allclose(exact[:2], fine[:2], atol=1e-9)
    assert abs(wrap_angle(exact[2] - fine[2])) < 1e-9


def test_euler_with_many_steps_converges_to_the_arc() -> None:
    pose, u, dt = np.array([[0.0, 0.0, 0.3]]), np.array([[0.5, 1.7]]), 0.1
    exact = arc(pose, u, dt)[0]
    errors = []
    for n in (10, 100, 1000):
        z = pose[0].copy()
        for _ in range(n):
            z = z + (dt / n) * np.array([u[0, 0] * np.cos(z[2]), u[0, 0] * np.sin(z[2]), u[0, 1]])
        errors.append(np.linalg.norm(z[:2] - exact[:2]))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-5
    # first-order method: tenfold steps, about tenfold smaller error
    assert 5 < errors[1] / errors[2] < 20


def test_arc_vectorized_times_and_straight_line() -> None:
    pose = np.array([[1.0, 2.0, 0.0]])
    out = arc(pose, np.array([[2.0, 0.0]]), np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(out[:, 0, :], [[1, 2, 0], [2, 2, 0], [3, 2, 0]])


def test_full_circle_returns_to_start() -> None:
    pose = np.array([[0.5, -0.5, 1.0]])
    out = arc(pose, np.array([[1.0, 2 * np.pi]]), 1.0)
    np.testing.assert_allclose(out[0, :2], pose[0, :2], atol=1e-12)


def test_clip_and_wrap() -> None:
    np.testing.assert_allclose(clip_controls(np.array([[1.0, -5.0], [-0.1, 0.5]]), 0.3, 2.0), [[0.3, -2.0], [-0.1, 0.5]])
    assert wrap_angle(np.pi) == -np.pi
    np.testing.assert_allclose(wrap_angle(np.array([3 * np.pi / 2, -3 * np.pi / 2])), [-np.pi / 2, np.pi / 2])


@given(st.lists(st.one_of(st.floats(-1e3, 1e3), st.just(0.0), st.floats(-1e-300, 1e-300)), min_size=1, max_size=20))
def test_normalized_sinc_is_numpys_bit_for_bit(values):
    s = np.asarray(values, dtype=float)
    assert normalized_sinc(s).tobytes() == np.sinc(s).tobytes()


@given(st.integers(0, 2**32 - 1), st.integers(0, 6), st.booleans())
def test_arc_is_the_stacked_closed_form_bit_for_bit(seed, n, many):
    rng = np.random.default_rng(seed)
    poses = rng.uniform(-3, 3, (n, 3))
    controls = np.column_stack((rng.uniform(-0.3, 0.3, n), rng.choice([0.0, 1e-9, 2.0, -1.3], n)))
    tau = rng.uniform(0, 0.5, 4) if many else 0.1
    t = np.asarray(tau).reshape(-1, 1) if many else np.asarray(tau)
    v, omega = controls[:, 0], controls[:, 1]
    half = omega * t / 2
    chord = v * t * np.sinc(half / np.pi)
    heading = poses[:, 2] + half
    want = np.stack((poses[:, 0] + chord * np.cos(heading), poses[:, 1] + chord * np.sin(heading),
                     poses[:, 2] + omega * t), axis=-1)
    got = arc(poses, controls, tau)
    assert got.shape == want.shape and got.tobytes() == want.tobytes()
