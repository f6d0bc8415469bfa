"""Where sinc(a) = sin(a) / a of the arc switches to its series: the quotient at |a| = 1e-4 and
above (a = omega s / 2 exactly 1e-4 for omega = 2e-4 rad/s, s = 1 s), the series only below."""

from __future__ import annotations

import math

import numpy as np
import pytest

from properties.arcs import arc_poses


@pytest.mark.parametrize("omega", [2e-4, -2e-4])
def test_at_the_threshold_the_arc_takes_the_quotient(omega):
    """From the origin heading east at 1 m/s for 1 s: chord sin(a) / a along the heading a."""
    a = 0.5 * omega
    assert abs(a) == 1e-4
    p = arc_poses(np.array([0.0, 0.0, 0.0]), np.array([1.0, omega]), 1.0)
    sinc = math.sin(a) / a
    assert p.tolist() == [sinc * math.cos(a), sinc * math.sin(a), omega]


def test_just_below_the_threshold_the_arc_takes_the_series():
    """The largest double below 1e-4: 1 - a^2/6 (+ a^4/120, below the last digit)."""
    a = float(np.nextafter(1e-4, 0.0))
    p = arc_poses(np.array([0.0, 0.0, 0.0]), np.array([1.0, 2 * a]), 1.0)
    series = 1.0 - a * a / 6.0
    assert p[:2].tolist() == [series * math.cos(a), series * math.sin(a)]
