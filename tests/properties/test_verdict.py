import math

import pytest

from properties import Semantics, Status, Verdict, Witness


def test_sign_of_margin_must_match_status():
    with pytest.raises(ValueError):
        Verdict("x", Status.VIOLATED, 0.0, "no")
    with pytest.raises(ValueError):
        Verdict("x", Status.HOLDS, -1e-12, "no")
    assert Verdict("x", Status.HOLDS, 0.0, "ok").holds


def test_not_applicable_has_nan_margin_and_no_witness():
    v = Verdict.not_applicable("feasibility", "no qp.csv", "count", reason="x")
    assert v.status is Status.NOT_APPLICABLE and math.isnan(v.margin) and v.witness is None
    assert not v.applicable and not v.holds and not v.violated
    assert v.to_json()["margin"] is None and v.to_json()["details"] == {"reason": "x"}


def test_json_encodes_infinities_and_witness():
    w = Witness(step=3, t=0.35, agents=(1, 2), value=0.1, semantics=Semantics.BETWEEN_SAMPLES, note="n")
    v = Verdict("safety.agents", Status.HOLDS, math.inf, "ok", w, w, "m")
    out = v.to_json()
    assert out["margin"] == "inf" and out["step"] == 3 and out["agents"] == [1, 2]
    assert out["semantics"] == "between_samples" and out["witness"]["t"] == 0.35
    assert "between samples" in w.describe() and "agents 1,2" in w.describe()


def test_details_are_read_only():
    v = Verdict("x", Status.HOLDS, 1.0, "ok", details={"a": 1})
    with pytest.raises(TypeError):
        v.details["a"] = 2  # type: ignore[index]
