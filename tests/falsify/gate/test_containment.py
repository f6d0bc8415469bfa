"""The decision check shared by the in-process and the external candidates
(``falsify.gate.containment.decision_from_json``): any JSON answer is a
decision or a fault at its step, never another exception."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from falsify.gate import ContainedFault, FaultKind
from falsify.gate.containment import decision_from_json

JSON = st.recursive(st.none() | st.booleans() | st.integers(-5, 5) | st.floats(allow_nan=True) | st.text(max_size=3),
                    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=2), inner, max_size=3),
                    max_leaves=8)
FIELDS = ("controls", "goals", "maintained_edges", "leaders", "qp_status", "qp", "events", "columns")


@settings(max_examples=300, deadline=None)
@given(st.dictionaries(st.sampled_from(FIELDS), JSON))
def test_any_answer_is_a_decision_or_a_fault(answer) -> None:
    try:
        decision = decision_from_json(answer, 2, 7)
    except ContainedFault as exc:
        assert exc.fault.step == 7 and exc.fault.kind in (FaultKind.BAD_SHAPE, FaultKind.NOT_FINITE)
    else:
        assert decision.controls.shape == (2, 2) and np.isfinite(decision.controls).all()


def test_a_well_formed_answer_keeps_every_field() -> None:
    d = decision_from_json({"controls": [[0.1, -0.2], [0.0, 0.3]], "goals": [[1, 2], [3, 4]],
                            "maintained_edges": [[0, 1]], "leaders": [-1, 0], "qp_status": ["optimal", "infeasible"],
                            "qp": [{"agent": 0, "status": "optimal"}], "events": [{"kind": "auction"}],
                            "columns": {"temp_goal_x": [0.5, math.nan], "wrong_length": [1.0]}}, 2, 0)
    assert d.controls.tolist() == [[0.1, -0.2], [0.0, 0.3]] and d.goals.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    assert d.maintained_edges.tolist() == [[0, 1]] and d.leaders.tolist() == [-1, 0]
    assert d.qp_status == ("optimal", "infeasible") and d.qp == ({"agent": 0, "status": "optimal"},)
    assert d.events == ({"kind": "auction"},) and list(d.columns) == ["temp_goal_x"]


@pytest.mark.parametrize("answer,kind,words", [
    ({}, FaultKind.BAD_SHAPE, "no controls"),
    ({"controls": [[0.0, math.inf], [0.0, 0.0]]}, FaultKind.NOT_FINITE, "is not finite"),
    ({"controls": [[0.0, 0.0], [0.0, 0.0]], "maintained_edges": [0, 1, 2]}, FaultKind.BAD_SHAPE, "expected (E, 2)"),
])
def test_a_bad_answer_names_what_is_wrong(answer, kind, words) -> None:
    with pytest.raises(ContainedFault) as caught:
        decision_from_json(answer, 2, 3)
    assert caught.value.fault.kind is kind and words in caught.value.fault.message


class _Warming:
    """A solver plug-in that counts its warm-ups and solves nothing."""

    warmed = 0

    def warm(self) -> None:
        type(self).warmed += 1

    def solve(self, problem):  # pragma: no cover - never reached here
        raise AssertionError


def test_a_started_plug_in_is_warmed_before_its_first_step(monkeypatch) -> None:
    """The OSQP build's kernel compiles at start-up, under the init timeout, not in the first
    step's: a cold compile cache is not a hanging step."""
    import reference
    import reference.qp.compiled as compiled
    from falsify.controllers import ControllerSpec
    from falsify.gate import containment

    warmed: list[str] = []
    monkeypatch.setattr(compiled, "warm", lambda: warmed.append("kernel") or 0.0)
    for name in ("osqp", "exact", "osqp-numpy", "daqp"):
        containment._build_solver({"solver": name})
    assert warmed == ["kernel", "kernel"]                   # the build with its kernel and the exact path only
    scenario = reference.builtin_scenario("crossing")
    for solver in ("osqp", "daqp"):
        containment._build_controller({"scenario": scenario.to_json(),
                                       "controller": ControllerSpec("hierarchical", solver).to_json()})
    assert warmed == ["kernel"] * 3
    monkeypatch.setitem(reference.registry._SOLVERS, "warming-test", _Warming)
    containment._build_solver({"solver": "warming-test"})
    assert _Warming.warmed == 1
