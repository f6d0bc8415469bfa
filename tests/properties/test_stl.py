"""STL requirements (``properties.stl``) and the signals they read (``properties.signals``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rtamt", reason="STL requirements need rtamt (Python < 3.13)")

import properties
from properties import Status
from properties.signals import SignalError, is_signal_name, trace_signals
from properties.stl import Requirement, RequirementError, load_requirements, parse_requirements, register_requirements
from reference import Circle

from .builders import scenario, trace


def _leaving(steps: int = 10):
    """Three agents on the x axis at 0, 0.5 and 1.0 m; agent 2 drives off along +x at 0.3 m/s."""
    u = np.zeros((steps, 3, 2))
    u[:, 2, 0] = 0.3
    return trace(scenario([(0.0, 0.0, 0.0), (0.5, 0.0, 0.0), (1.0, 0.0, 0.0)],
                          obstacles=[Circle((0.5, 1.0), 0.25)]), u)


def test_the_group_stays_within_1_5_m_robustness_by_hand() -> None:
    # the widest pair is (0, 2): 1.0 m + 0.3 m/s * 1 s = 1.3 m at the last sample
    (req,) = parse_requirements("close := always (d_0_1 <= 1.5 and d_0_2 <= 1.5 and d_1_2 <= 1.5)")
    verdict = req.check(_leaving())
    assert verdict.status is Status.HOLDS and verdict.property_id == "stl.close"
    assert verdict.margin == pytest.approx(1.5 - 1.3, abs=1e-12) and verdict.robustness == verdict.margin
    # the same requirement at 1.2 m is violated by 0.1 m
    (tight,) = parse_requirements("tight := always (d_0_2 <= 1.2)")
    violated = tight.check(_leaving())
    assert violated.status is Status.VIOLATED and violated.margin == pytest.approx(-0.1, abs=1e-12)


def test_time_bounds_are_in_seconds() -> None:
    # x_2 = 1.0 + 0.3 t: at most 1.15 m within 0.5 s, 1.3 m within 1 s
    (soon,) = parse_requirements("soon := eventually[0:0.5] (x_2 >= 1.2)")
    (later,) = parse_requirements("later := eventually[0:1] (x_2 >= 1.2)")
    assert soon.check(_leaving()).margin == pytest.approx(1.15 - 1.2, abs=1e-12)
    assert later.check(_leaving()).margin == pytest.approx(1.3 - 1.2, abs=1e-12)


def test_signals_by_hand() -> None:
    tr = _leaving(steps=2)
    s = trace_signals(tr, ["d_1_2", "o_1_0", "dmin", "omin", "speed", "v_2", "goal_0", "bottleneck_0", "bottleneck"])
    np.testing.assert_allclose(s["d_1_2"], [0.5, 0.53, 0.56])
    np.testing.assert_allclose(s["o_1_0"], 0.75)  # 1 m below the disc's centre, radius 0.25
    np.testing.assert_allclose(s["dmin"], 0.5)
    np.testing.assert_allclose(s["omin"], [0.75, 0.75, 0.75])
    np.testing.assert_allclose(s["speed"], 0.1)  # (0 + 0 + 0.3) / 3, the last control held at t_K
    np.testing.assert_allclose(s["v_2"], 0.3)
    np.testing.assert_allclose(s["goal_0"], math.hypot(10.0, 10.0))
    np.testing.assert_allclose(s["bottleneck_0"], [0.5, 0.53, 0.56])
    np.testing.assert_allclose(s["bottleneck"], s["bottleneck_0"])


def test_a_signal_this_trace_lacks_makes_the_requirement_not_applicable() -> None:
    (req,) = parse_requirements("far := always (d_0_7 >= 0.2)")
    verdict = req.check(_leaving())
    assert verdict.status is Status.NOT_APPLICABLE and "'d_0_7' is not in this trace" in verdict.message
    with pytest.raises(SignalError, match="'d_2_1'"):
        trace_signals(_leaving(), ["d_2_1"])  # pairs are named i < j
    assert is_signal_name("d_2_1") and not is_signal_name("distance")


@pytest.mark.parametrize("text, message", [
    ("oops", "line 1: expected 'name := formula'"),
    ("a := always (d_0_1 <=", "line 1: requirement 'a': .*Syntax ERROR"),
    ("# comment\n\nb := always (q >= 1)", "line 3: requirement 'b': 'q' is no signal"),
    ("1x := always (dmin >= 0)", "requirement name '1x'"),
    ("c := always (dmin >= 0)\nc := always (omin >= 0)", "line 2: requirement 'c' is defined twice"),
    ("# nothing", "no requirement"),
])
def test_bad_requirements_name_the_line_and_the_problem(text: str, message: str) -> None:
    with pytest.raises(RequirementError, match=message):
        parse_requirements(text, "spec.stl")


def test_a_file_that_cannot_be_read(tmp_path) -> None:
    with pytest.raises(RequirementError, match="cannot read the requirements file"):
        load_requirements(tmp_path / "missing.stl")
    (tmp_path / "r.stl").write_text("gap := always (dmin >= 0.2)\n")
    assert load_requirements(tmp_path / "r.stl") == (Requirement("gap", "always (dmin >= 0.2)"),)


def test_registered_requirements_are_checked_by_id_like_the_built_in_properties() -> None:
    req = Requirement("test-registered-gap", "always (dmin >= 0.45)")
    before = properties.property_ids()
    with properties.temporarily_registered():
        assert register_requirements([req, req]) == ("stl.test-registered-gap",) * 2
        assert properties.property_ids() == (*before, "stl.test-registered-gap")  # twice the same: one registration
        safety, gap = properties.check_trace(_leaving(), ["safety.agents", "stl.test-registered-gap"])
        assert gap.holds and gap.margin == pytest.approx(0.05, abs=1e-12)
        assert safety.margin == pytest.approx(0.5 - 0.2, abs=1e-8)
        with pytest.raises(RequirementError, match="another definition"):
            register_requirements([Requirement("test-registered-gap", "always (dmin >= 0.3)")])
    assert properties.property_ids() == before
