"""The unicycle under a held input, written here independently of
``reference.dynamics`` (docs/architecture.md, independent oracles).

With (v, omega) held from the pose (x, y, theta), after s seconds::

    x(s)     = x + v s sinc(omega s / 2) cos(theta + omega s / 2)
    y(s)     = y + v s sinc(omega s / 2) sin(theta + omega s / 2)
    theta(s) = theta + omega s

with sinc(a) = sin(a) / a (1 at 0).  Along the arc the speed is |v| and the
acceleration has norm |v omega| (uniform circular motion), which are the
Lipschitz and curvature constants of the certified between-samples bounds.
"""

from __future__ import annotations

import numpy as np

__all__ = ["arc_positions", "arc_poses", "speeds", "accelerations"]


def _sinc(a: np.ndarray) -> np.ndarray:
    """sin(a) / a with the removable singularity filled (a in radians)."""
    a = np.asarray(a, dtype=float)
    small = np.abs(a) < 1e-4
    safe = np.where(small, 1.0, a)
    # Taylor: 1 - a^2/6 + a^4/120 is exact to double precision for |a| < 1e-4
    return np.where(small, 1.0 - a * a / 6.0 + a**4 / 120.0, np.sin(safe) / safe)


def arc_poses(poses: np.ndarray, controls: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Poses after holding ``controls`` for ``s`` seconds from ``poses``.

    Parameters
    ----------
    poses : ndarray, shape (..., 3)
        x, y (m), theta (rad).
    controls : ndarray, shape (..., 2)
        v (m/s), omega (rad/s), broadcast against ``poses``.
    s : float or ndarray, shape (...)
        Elapsed time (s), broadcast against the leading dimensions.

    Returns
    -------
    ndarray, shape (..., 3)
        Theta is not wrapped.
    """
    poses = np.asarray(poses, dtype=float)
    controls = np.asarray(controls, dtype=float)
    s = np.asarray(s, dtype=float)
    v, omega = controls[..., 0], controls[..., 1]
    half = 0.5 * omega * s
    chord = v * s * _sinc(half)
    heading = poses[..., 2] + half
    return np.stack(
        (poses[..., 0] + chord * np.cos(heading), poses[..., 1] + chord * np.sin(heading), poses[..., 2] + omega * s),
        axis=-1,
    )


def arc_positions(poses: np.ndarray, controls: np.ndarray, s: np.ndarray | float) -> np.ndarray:
    """Positions (..., 2) after holding ``controls`` for ``s`` seconds (see :func:`arc_poses`)."""
    return arc_poses(poses, controls, s)[..., :2]


def speeds(controls: np.ndarray) -> np.ndarray:
    """|p'| = |v| (m/s) along the arc of each held control, shape (...)."""
    return np.abs(np.asarray(controls, dtype=float)[..., 0])


def accelerations(controls: np.ndarray) -> np.ndarray:
    """||p''|| = |v omega| (m/s^2) along the arc of each held control, shape (...)."""
    c = np.asarray(controls, dtype=float)
    return np.abs(c[..., 0] * c[..., 1])
