"""How ``differential.qp`` (falsify.gate.qp_check) decides a disagreement:
the tolerance exactly at its bound, the exact arbiter and the certificate
settling it in the implementation's favour, and what a finding records.

Every case is one fixed problem (the random problems of the check are
replaced by it: hypothesis draws it once, so there are two cases, ``qp/1``
and ``closed-loop/1``), so that each gap is known to the last bit: the
plug-in in the child process and the solvers here are the same
deterministic DAQP."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import strategies as st

import reference
from falsify.search.strategies import qp as qp_strategies
from reference.qp import SolveStatus
from reference.qp.arbiter import DAQPArbiter

from .test_qp_check import PLUGINS, _Collect, _crowded_problem, _obstacle_problem, diagnose_rows, differential_qp

OMEGA_UP = np.array([0.0, 0.01])          # the plug-in turn_rate_off's error


@pytest.fixture
def one_problem(monkeypatch):
    """The check's random problems are all the crowded problem."""
    problem = _crowded_problem()
    monkeypatch.setattr(qp_strategies, "local_qp_problems", lambda **_: st.just(problem))
    return problem


@pytest.fixture
def slow_reference():
    """The reference solver ``slow`` (the exact arbiter 0.02 m/s off in speed) for the test."""
    with reference.registered_solver("slow", _SlowReference) as name:
        yield name


@pytest.fixture
def broken_arbiter():
    """The arbiter ``daqp`` replaced by one that solves nothing, for the test."""
    with reference.registered_solver("daqp", _BrokenArbiter) as name:
        yield name


def _gap(problem) -> float:
    """|du| of turn_rate_off against DAQP, computed as the check computes it."""
    exact = reference.make_solver("daqp").solve(problem)
    return float(np.abs((exact.u + OMEGA_UP) - exact.u).max())


def _check(solver, problem, *, tolerance, reference_solver="daqp"):
    collect = _Collect()
    result = differential_qp(solver, [problem], budget=1, seed=3, reference_solver=reference_solver,
                             tolerance=tolerance, timeout=30.0, faults=collect.faults,
                             fault_finding=collect.fault_finding, say=collect.say)
    assert collect.faults == [] and result.name == "differential.qp"
    return result


def _settled(result) -> int:
    return int(result.note.split("; ")[1].split(" ")[0])


def test_a_control_exactly_at_the_tolerance_is_no_disagreement(one_problem):
    result = _check(f"{PLUGINS}:turn_rate_off", one_problem, tolerance=_gap(one_problem))
    assert result.findings == () and _settled(result) == 0 and result.cases == ("qp/1", "closed-loop/1")


def test_a_control_just_beyond_the_tolerance_is_a_finding(one_problem):
    result = _check(f"{PLUGINS}:turn_rate_off", one_problem, tolerance=np.nextafter(_gap(one_problem), 0.0))
    assert [(f.case, f.name) for f in result.findings] == [("qp/1", "u-mismatch"), ("closed-loop/1", "u-mismatch")]


class _SlowReference:
    """DAQP's answer with the speed 0.02 m/s low: a reference that is off."""

    def __init__(self) -> None:
        self.inner = DAQPArbiter()            # not the registry's "daqp", which some tests break

    def solve(self, problem):
        s = self.inner.solve(problem)
        return dataclasses.replace(s, u=s.u - np.array([0.02, 0.0]))


def test_an_implementation_exactly_at_the_tolerance_from_the_arbiter_is_settled_in_its_favour(one_problem,
                                                                                                slow_reference):
    """The reference is 0.02 off, the implementation exactly the tolerance off
    the exact arbiter: every case is a disagreement the arbiter settles."""
    result = _check(f"{PLUGINS}:turn_rate_off", one_problem, tolerance=_gap(one_problem), reference_solver="slow")
    assert result.findings == () and _settled(result) == 2


def test_an_arbiter_disagreement_is_reported_against_the_arbiter_not_the_reference(one_problem, slow_reference):
    """Reference 0.02 off in speed, implementation 0.01 off in turn rate: the
    finding quotes the arbiter's control, the one the implementation missed."""
    result = _check(f"{PLUGINS}:turn_rate_off", one_problem, tolerance=1e-4, reference_solver="slow")
    exact = reference.make_solver("daqp").solve(one_problem)
    finding = next(f for f in result.findings if f.case == "closed-loop/1")
    assert finding.name == "u-mismatch" and f"vs reference {exact.u.tolist()}" in finding.message
    assert "(|du| 0.01)" in finding.message


class _BrokenArbiter:
    """An arbiter that solves nothing."""

    def solve(self, problem):
        return reference.qp.LocalSolution(u=np.full(2, np.nan), status=SolveStatus.ERROR)


def test_an_optimum_the_certificate_accepts_is_settled_when_the_arbiter_fails(one_problem, slow_reference,
                                                                              broken_arbiter):
    """The implementation is exact, the reference 0.02 off and the arbiter
    broken: the certificate (written apart from every solver) settles it."""
    result = _check(f"{PLUGINS}:exact", one_problem, tolerance=1e-4, reference_solver="slow")
    assert result.findings == () and _settled(result) == 2


def test_the_certificate_settles_nothing_for_a_control_that_is_not_its_optimum(one_problem, slow_reference,
                                                                               broken_arbiter):
    """turn_rate_off returns the exact z (which the certificate accepts) with a
    control 0.01 rad/s off it: with the arbiter broken, the control is what
    the loop applies, so the gap to the reference is a finding."""
    result = _check(f"{PLUGINS}:turn_rate_off", one_problem, tolerance=1e-4, reference_solver="slow")
    assert [(f.case, f.name) for f in result.findings] == [("qp/1", "u-mismatch"), ("closed-loop/1", "u-mismatch")]
    assert _settled(result) == 0 and "(|du| 0.02)" in result.findings[1].message


def test_without_the_arbiter_a_wrong_optimum_is_measured_against_the_reference(one_problem, slow_reference,
                                                                               broken_arbiter):
    """The arbiter broken and the implementation's answer failing the
    certificate (its turn rate 0.01 off): the gap is to the reference's control."""
    result = _check(f"{PLUGINS}:turn_rate_off_in_z", one_problem, tolerance=1e-4, reference_solver="slow")
    finding = next(f for f in result.findings if f.case == "closed-loop/1")
    assert finding.name == "u-mismatch" and "(|du| 0.02)" in finding.message


def test_a_status_mismatch_records_the_check_case_statuses_and_problem(one_problem):
    result = _check(f"{PLUGINS}:always_infeasible", one_problem, tolerance=1e-4)
    finding = next(f for f in result.findings if f.case == "qp/1")
    assert (finding.check, finding.name, finding.case, finding.step) == ("differential.qp", "status-mismatch",
                                                                         "qp/1", None)
    assert finding.message == "status infeasible vs reference optimal"
    assert finding.details == {"problem": one_problem.to_json()}


def test_a_control_mismatch_without_differing_rows_ends_with_its_gap(one_problem, slow_reference):
    """turn_rate_off keeps the exact z: no row differs, and the message says nothing of rows."""
    result = _check(f"{PLUGINS}:turn_rate_off", one_problem, tolerance=1e-4, reference_solver="slow")
    finding = next(f for f in result.findings if f.case == "closed-loop/1")
    assert finding.message.endswith("(|du| 0.01)") and finding.details["rows"] == []


def test_the_rows_that_differ_are_listed_in_the_message_comma_separated():
    problem = _obstacle_problem()
    result = differential_qp("tests.falsify.gate_plugins:wrong_sign_solver", [problem], budget=1, seed=3,
                             reference_solver="daqp", tolerance=1e-4, timeout=30.0, faults=[],
                             fault_finding=_Collect.fault_finding, say=lambda _: None)
    finding = next(f for f in result.findings if f.case == "closed-loop/1")
    rows = finding.details["rows"]
    assert len(rows) >= 2 and finding.message.endswith("; rows that differ: " + ", ".join(rows))


def test_a_certificate_finding_carries_the_problem():
    problem = _obstacle_problem()
    result = differential_qp(f"{PLUGINS}:bad_multiplier_variable", [problem], budget=1, seed=3,
                             reference_solver="daqp", tolerance=1e-4, timeout=30.0, faults=[],
                             fault_finding=_Collect.fault_finding, say=lambda _: None)
    finding = next(f for f in result.findings if f.case == "closed-loop/1")
    assert finding.name == "certificate" and finding.details == {"problem": problem.to_json()}


def test_a_candidate_solution_with_any_non_finite_entry_names_no_rows():
    problem = _crowded_problem()
    exact = reference.make_solver("daqp").solve(problem)
    z = exact.z.copy()
    z[-1] = np.nan
    assert diagnose_rows(problem, z, exact.z) == []
