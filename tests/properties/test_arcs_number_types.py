"""The arcs and their bounds are computed in double precision whatever number type the poses,
controls and times come in: extended-precision (``np.longdouble``) inputs are rounded to doubles,
integer controls are not multiplied or negated in wrapping 64-bit integers.  Where ``np.longdouble``
is ``np.float64`` the extended-precision cases hold trivially."""

from __future__ import annotations

import numpy as np
import pytest

from properties.arcs import accelerations, arc_poses, arc_positions, speeds

TINY = np.longdouble(2) ** -60  # lost when rounded to a double near 1


@pytest.mark.parametrize("which", ["poses", "controls", "s"])
def test_extended_precision_inputs_give_the_double_arc(which):
    """From (1, 0) heading east at 2 m/s for 1/2 s, straight: (2, 0), heading 0."""
    args = {"poses": np.array([[1.0, 0.0, 0.0]]), "controls": np.array([[2.0, 0.0]]), "s": np.array(0.5)}
    args[which] = np.asarray(args[which], dtype=np.longdouble) * (1 + TINY)
    p = arc_poses(args["poses"], args["controls"], args["s"])
    assert p.dtype == np.float64 and p.tolist() == [[2.0, 0.0, 0.0]]
    q = arc_positions(args["poses"], args["controls"], args["s"])
    assert q.dtype == np.float64 and q.tolist() == [[2.0, 0.0]]


def test_speed_of_integer_controls_is_the_float_magnitude():
    """|v| of v = -2**63 is 2**63, which a 64-bit integer cannot hold."""
    u = np.array([[-3, 1], [-2**63, 0]], dtype=np.int64)
    s = speeds(u)
    assert s.dtype == np.float64 and s.tolist() == [3.0, 2.0**63]


def test_acceleration_of_integer_controls_is_the_float_product():
    """|v omega| of v = omega = 2**32 is 2**64, exact as a double and 0 in wrapping 64-bit integers."""
    u = np.array([[-3, 2], [2**32, 2**32]], dtype=np.int64)
    a = accelerations(u)
    assert a.dtype == np.float64 and a.tolist() == [6.0, 2.0**64]


def test_extended_precision_controls_give_double_bounds():
    u = np.array([[-0.5, 4.0]], dtype=np.longdouble) * (1 + TINY)
    assert speeds(u).dtype == accelerations(u).dtype == np.float64
    assert speeds(u).tolist() == [0.5] and accelerations(u).tolist() == [2.0]
