"""The solution-map plot of a continuity jump (reports.solution_map)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from reference.qp.arbiter import DAQPArbiter
from reports import solution_map, solution_map_png


def _turn_around_trace() -> reference.Trace:
    s = reference.Scenario("turn", reference.Params(max_steps=5),
                           (reference.Agent((0.0, 0.0, math.pi), (1.0, 0.0), 0),), ())
    return reference.simulate(s, reference.make_controller("cbfqp", s), steps=3)


def test_the_map_crosses_the_jump_and_is_smooth_elsewhere():
    trace = _turn_around_trace()
    s, u = solution_map(trace, 0, 0, (0.0, 1.0, 0.0), DAQPArbiter(), half_width=1e-3, samples=41)
    assert s.shape == (41,) and u.shape == (41, 2) and np.isfinite(u).all()
    left, right = u[s < 0, 1], u[s > 0, 1]
    assert np.sign(left).max() == np.sign(left).min() != np.sign(right).min() == np.sign(right).max()
    assert np.abs(np.diff(left)).max() < 0.01 and np.abs(np.diff(right)).max() < 0.01   # continuous on each side
    assert abs(right.mean() - left.mean()) > 1.0


def test_png_and_bad_direction():
    trace = _turn_around_trace()
    png = solution_map_png(trace, 0, 0, (0, 1, 0), DAQPArbiter(), half_width=1e-3, samples=11)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="direction"):
        solution_map(trace, 0, 0, (0, 0, 0), DAQPArbiter(), half_width=1e-3)
