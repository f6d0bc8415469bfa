import numpy as np
import pytest

from properties import Semantics, Status, check_dynamics, check_input_bounds

from .builders import scenario, trace


def one(u):
    return trace(scenario([(0, 0, 0)], goals=[(5, 5)]), np.asarray(u, float).reshape(-1, 1, 2))


def test_controls_at_the_bounds_hold_with_margin_zero():
    v = check_input_bounds(one([[0.3, 0.0], [-0.3, 2.0], [0.1, -2.0]]))
    assert v.status is Status.HOLDS and v.margin == 0.0


def test_margin_is_the_relative_slack():
    v = check_input_bounds(one([[0.15, 0.0], [0.0, 1.5]]))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(0.25)  # omega uses 75% of its bound


def test_one_percent_over_is_violated():
    v = check_input_bounds(one([[0.1, 0.0], [0.303, 0.0], [0.0, -2.1]]))
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(-0.05) and v.count == 2
    assert v.witness.step == 1 and v.witness.agents == (0,) and v.witness.value == pytest.approx(0.303)
    assert v.witness.semantics is Semantics.SAMPLE and "v = 0.303" in v.witness.note
    assert v.worst.step == 2 and v.worst.value == pytest.approx(-2.1)


def test_rounding_within_the_tolerance_holds():
    v = check_input_bounds(one([[0.3 * (1 + 1e-12), 0.0]]))
    assert v.status is Status.HOLDS and v.margin == 0.0


def test_dynamics_consistency():
    tr = one([[0.3, 1.0], [0.2, -1.0]])
    v = check_dynamics(tr)
    assert v.status is Status.HOLDS and v.margin == pytest.approx(1e-6, abs=1e-12)
    poses = tr.poses.copy()
    poses[2, 0, 1] += 1e-5
    bad = trace(tr.scenario, tr.controls, poses=poses)
    v = check_dynamics(bad)
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(1e-6 - 1e-5, rel=1e-6)
    assert v.witness.step == 2 and v.witness.t == pytest.approx(0.2)  # the sample whose pose is off
