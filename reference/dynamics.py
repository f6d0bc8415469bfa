"""Unicycle dynamics of Sec. III-B, integrated exactly under a held input.

x' = v cos(theta), y' = v sin(theta), theta' = omega.  With (v, omega) held
over [0, tau] the solution is an arc of a circle (a segment when omega = 0):

    x(tau)     = x + v tau sinc(omega tau / 2) cos(theta + omega tau / 2)
    y(tau)     = y + v tau sinc(omega tau / 2) sin(theta + omega tau / 2)
    theta(tau) = theta + omega tau

with sinc(s) = sin(s) / s, which is exact and has no 1/omega singularity.
"""

from __future__ import annotations

import numpy as np

__all__ = ["wrap_angle", "clip_controls", "integrate", "arc", "normalized_sinc"]

_EPS = float(np.finfo(float).eps)


def wrap_angle(theta: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-pi, pi)."""
    return (np.asarray(theta) + np.pi) % (2 * np.pi) - np.pi


def clip_controls(controls: np.ndarray, v_max: float, omega_max: float) -> np.ndarray:
    """Controls (N, 2) clipped to |v| <= v_max, |omega| <= omega_max."""
    controls = np.asarray(controls, dtype=float)
    return np.column_stack(
        (np.clip(controls[:, 0], -v_max, v_max), np.clip(controls[:, 1], -omega_max, omega_max))
    )


def arc(poses: np.ndarray, controls: np.ndarray, tau: np.ndarray | float) -> np.ndarray:
    """Poses after holding ``controls`` for ``tau`` seconds.

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
        x, y (m), theta (rad).
    controls : ndarray, shape (N, 2)
        v (m/s), omega (rad/s).
    tau : float or ndarray, shape (T,)
        Elapsed time(s) in s.

    Returns
    -------
    ndarray, shape (N, 3) for scalar ``tau``, else (T, N, 3)
        Theta is not wrapped, so that the result is continuous in ``tau``.
    """
    poses = np.asarray(poses, dtype=float)
    controls = np.asarray(controls, dtype=float)
    tau_arr = np.asarray(tau, dtype=float)
    t = tau_arr.reshape(-1, 1) if tau_arr.ndim else tau_arr
    x, y, theta = poses[:, 0], poses[:, 1], poses[:, 2]
    v, omega = controls[:, 0], controls[:, 1]
    half = omega * t / 2
    chord = v * t * normalized_sinc(half / np.pi)
    heading = theta + half
    end_x, end_y, end_theta = x + chord * np.cos(heading), y + chord * np.sin(heading), theta + omega * t
    out = np.empty(end_x.shape + (3,))
    out[..., 0], out[..., 1], out[..., 2] = end_x, end_y, end_theta
    return out


def normalized_sinc(s: np.ndarray) -> np.ndarray:
    """``np.sinc(s)`` = sin(pi s) / (pi s) of a float array, with NumPy's own
    arithmetic (pi s replaced by machine epsilon where it is 0), without its
    per-call dtype lookup."""
    y = np.pi * np.asarray(s, dtype=float)
    y = np.where(y, y, _EPS)
    return np.sin(y) / y


def integrate(poses: np.ndarray, controls: np.ndarray, dt: float) -> np.ndarray:
    """One sampling period of the exact unicycle flow, theta wrapped to [-pi, pi).

    Parameters
    ----------
    poses : ndarray, shape (N, 3)
    controls : ndarray, shape (N, 2)
    dt : float
        Sampling period (s).

    Returns
    -------
    ndarray, shape (N, 3)
    """
    nxt = arc(poses, controls, dt)
    nxt[:, 2] = wrap_angle(nxt[:, 2])
    return nxt
