"""Which violations are the implementation's own (falsify.gate.regressions)."""

from __future__ import annotations

import numpy as np
import pytest

import properties
import reference
from falsify.conformance import ConformanceReport, ConformanceStatus, NearTieBranch
from falsify.gate.regressions import bounds_finding, compare_verdicts
from reference.decisions import DecisionKind, DecisionRecord

IDS = ("safety.agents", "connectivity.proximity", "feasibility")


def verdict(pid: str, status: properties.Status, step: int | None = 12) -> properties.Verdict:
    witness = None if step is None else properties.Witness(step=step, t=step * 0.1)
    margin = -0.5 if status is properties.Status.VIOLATED else 0.5
    return properties.Verdict(pid, status, margin, f"{pid} says so", units="m", witness=witness)


def report(status: ConformanceStatus, taken_steps=()) -> ConformanceReport:
    record = DecisionRecord(DecisionKind.NEIGHBOUR, (0, 1), "within", False, (True,), 2e-9, 2.7e-9, "m", True)
    return ConformanceReport(status, "hierarchical[cvxpy]", 50, taken=tuple(NearTieBranch(k, record) for k in taken_steps))


VIOLATED = {pid: verdict(pid, properties.Status.VIOLATED) for pid in IDS}


def test_holding_properties_give_nothing():
    held = {pid: verdict(pid, properties.Status.HOLDS) for pid in IDS}
    assert compare_verdicts(held, lambda pid: "holds", "corpus", "c", IDS) == ([], [])


def test_a_violation_the_reference_shares_is_known():
    findings, known = compare_verdicts(VIOLATED, lambda pid: "violated", "corpus", "c", IDS)
    assert findings == [] and [k.name for k in known] == list(IDS)
    assert all(k.details["known"] == "reference" and k.step == 12 for k in known)


def test_a_violation_on_a_trajectory_that_does_not_conform_is_a_finding():
    for conformance in (None, report(ConformanceStatus.NONCONFORMING), report(ConformanceStatus.INCONCLUSIVE)):
        findings, known = compare_verdicts(VIOLATED, lambda pid: "holds", "properties", "g/0", IDS, conformance)
        assert known == [] and [f.name for f in findings] == list(IDS)
        assert findings[0].check == "properties" and findings[0].case == "g/0" and findings[0].details["margin"] == -0.5


def test_a_violation_on_a_conforming_trajectory_is_known_and_names_the_last_near_tie_before_it():
    findings, known = compare_verdicts(VIOLATED, lambda pid: "holds", "corpus", "c", IDS,
                                       report(ConformanceStatus.CONFORMS, taken_steps=(3, 9, 40)))
    assert findings == [] and len(known) == 3
    assert all("violation through a near-tie at step 9" in k.message for k in known)  # 40 is after the witness (12)
    assert known[0].details["known"] == "conforming"


def test_a_conforming_trajectory_without_near_ties_is_a_branch_of_the_dynamics():
    _, known = compare_verdicts(VIOLATED, lambda pid: "holds", "corpus", "c", IDS, report(ConformanceStatus.CONFORMS))
    assert all("conforms to the reference at every step" in k.message for k in known)


def test_not_applicable_and_unrequested_properties_are_ignored():
    verdicts = {"safety.agents": verdict("safety.agents", properties.Status.NOT_APPLICABLE),
                "goal-reaching": verdict("goal-reaching", properties.Status.VIOLATED)}
    assert compare_verdicts(verdicts, lambda pid: "holds", "corpus", "c", IDS) == ([], [])


def _scenario() -> reference.Scenario:
    return reference.scenario_from_json({
        "schema": "scenario/1", "name": "two", "params": {"v_max": 0.3, "omega_max": 2.0},
        "agents": [{"start": [0, 0, 0], "goal": [1, 0], "group": 0},
                   {"start": [0, 1, 0], "goal": [1, 1], "group": 0}], "obstacles": []})


def test_controls_within_the_box_are_no_bounds_finding():
    raw = np.zeros((4, 2, 2))
    raw[..., 0], raw[..., 1] = 0.3, -2.0
    assert bounds_finding(raw, _scenario(), "c", "corpus") is None
    assert bounds_finding(None, _scenario(), "c", "corpus") is None


def test_the_worst_excess_is_reported_with_its_step_and_agent():
    raw = np.zeros((4, 2, 2))
    raw[1, 0, 0] = 0.3 + 1e-3          # 1 mm/s too fast at step 1
    raw[3, 1, 1] = -(2.0 + 0.5)        # 0.5 rad/s too fast a turn at step 3, agent 1
    f = bounds_finding(raw, _scenario(), "c", "corpus")
    assert f is not None and f.name == "input-bounds" and f.step == 3 and "agent 1" in f.message
    raw[3, 1, 1] = -2.0 - 5e-10        # below the 1e-9 allowance: rounding, not a fault
    raw[1, 0, 0] = 0.3
    assert bounds_finding(raw, _scenario(), "c", "corpus") is None
