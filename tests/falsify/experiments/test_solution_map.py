"""The solutions of a continuity jump's QP along a line through the state (falsify.experiments.solution_map)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from falsify.experiments.solution_map import SolutionMap, solution_map
from reference.qp.arbiter import DAQPArbiter


def turn_around_trace() -> reference.Trace:
    """One agent facing away from its goal: its QP's omega* jumps as the pose crosses the goal's line."""
    s = reference.Scenario("turn", reference.Params(max_steps=5),
                           (reference.Agent((0.0, 0.0, math.pi), (1.0, 0.0), 0),), ())
    return reference.simulate(s, reference.make_controller("cbfqp", s), steps=3)


def test_the_map_crosses_the_jump_and_is_smooth_elsewhere():
    trace = turn_around_trace()
    m = solution_map(trace, 0, 0, (0.0, 1.0, 0.0), DAQPArbiter(), half_width=1e-3, samples=41)
    s, u = m.offsets, m.u
    assert s.shape == (41,) and u.shape == (41, 2) and np.isfinite(u).all()
    left, right = u[s < 0, 1], u[s > 0, 1]
    assert np.sign(left).max() == np.sign(left).min() != np.sign(right).min() == np.sign(right).max()
    assert np.abs(np.diff(left)).max() < 0.01 and np.abs(np.diff(right)).max() < 0.01   # continuous on each side
    assert abs(right.mean() - left.mean()) > 1.0


def test_the_record_names_the_state_the_unit_direction_and_the_bounds():
    trace = turn_around_trace()
    m = solution_map(trace, 1, 0, (0.0, 3.0, 4.0), DAQPArbiter(), half_width=1e-3, samples=5)
    assert isinstance(m, SolutionMap) and (m.step, m.agent) == (1, 0)
    assert m.direction == pytest.approx([0.0, 0.6, 0.8])
    p = trace.scenario.params
    assert (m.v_max, m.omega_max) == (p.v_max, p.omega_max)


def test_a_bad_direction_is_refused():
    trace = turn_around_trace()
    with pytest.raises(ValueError, match="direction"):
        solution_map(trace, 0, 0, (0, 0, 0), DAQPArbiter(), half_width=1e-3)
