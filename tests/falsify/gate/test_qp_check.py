"""``differential.qp`` (falsify.gate.qp_check): naming the constraint rows in which two
solutions of QP (3) differ, and the check of an implementation over single problems."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

import reference
from falsify.gate.checks import Finding
from falsify.gate.qp_check import _row_name, diagnose_rows, differential_qp, sample_problems
from reference.qp.build import local_problems
from reference.qp.certificate import DenseQP, dense_qp


def _crowded_problem():
    """Agent 1 of three in a row 0.25 m apart, neighbours on both sides."""
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "row", "params": {},
        "agents": [{"start": [0, 0, 0], "goal": [2, 0], "group": 0},
                   {"start": [0.25, 0, 0], "goal": [2, 0.3], "group": 0},
                   {"start": [0.5, 0, 0], "goal": [2, 0.6], "group": 0}], "obstacles": []})
    problems = local_problems(s, s.starts, np.zeros((3, 2)), np.zeros((3, 2)), s.goals)
    return problems[1]


def test_equal_solutions_differ_in_no_row():
    problem = _crowded_problem()
    exact = reference.make_solver("daqp").solve(problem)
    assert diagnose_rows(problem, exact.z, exact.z) == []


def test_a_violated_row_is_named_with_the_neighbour_it_is_about():
    problem = _crowded_problem()
    exact = reference.make_solver("daqp").solve(problem)
    layout = problem.layout
    z = exact.z.copy()
    k = layout.block("alpha_agent_p").start + 1          # the alpha of (3d) for neighbour slot 1
    z[k] -= 1e3                                          # B > 0: the row's left side drops far below its bound
    rows = diagnose_rows(problem, z, exact.z)
    assert rows == [f"3d[1] (agent {int(problem.neighbour_ids[1])})"]


def test_missing_or_misshapen_solutions_give_no_rows():
    problem = _crowded_problem()
    exact = reference.make_solver("daqp").solve(problem)
    assert diagnose_rows(problem, None, exact.z) == []
    assert diagnose_rows(problem, exact.z[:-1], exact.z) == []


def test_sampling_is_seeded_and_keeps_the_pool_order():
    pool = list(range(50))
    a, b = sample_problems(pool, 10, seed=3), sample_problems(pool, 10, seed=3)
    assert a == b and a == sorted(a) and len(set(a)) == 10
    assert sample_problems(pool[:5], 10, seed=3) == pool[:5]


# -- the check over problems ------------------------------------------------------

PLUGINS = "tests.falsify.gate.qp_plugins"


def _obstacle_problem():
    """Agent 0 of two, 0.3 m left of a box: one obstacle row, one neighbour row."""
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "box", "params": {},
        "agents": [{"start": [3.0, 1.0, 0.0], "goal": [3.0, 3.0], "group": 0},
                   {"start": [2.6, 1.0, 0.0], "goal": [2.6, 3.0], "group": 0}],
        "obstacles": [{"kind": "box", "min": [3.3, 0.75], "max": [3.8, 1.25]}]})
    return local_problems(s, s.starts, np.zeros((2, 2)), np.zeros((2, 2)), s.goals)[0]


class _Collect:
    def __init__(self) -> None:
        self.said: list[str] = []
        self.faults: list[Finding] = []

    def say(self, text: str) -> None:
        self.said.append(text)

    @staticmethod
    def fault_finding(fault, case: str) -> Finding:
        return Finding("containment", fault.kind.value, case, fault.message)


def _run(solver: str, problems, *, budget: int = 1, reference_solver: str = "daqp", collect: _Collect | None = None):
    collect = collect or _Collect()
    return differential_qp(solver, problems, budget=budget, seed=3, reference_solver=reference_solver, tolerance=1e-4,
                           timeout=30.0, faults=collect.faults, fault_finding=collect.fault_finding, say=collect.say)


def _tagged(problem, agent: int):
    return dataclasses.replace(problem, agent=agent)


def test_a_zero_budget_runs_nothing_and_says_so():
    collect = _Collect()
    result = _run("daqp", [_crowded_problem()], budget=0, collect=collect)
    assert (result.name, result.cases, result.findings, result.note) == ("differential.qp", (), (), "not run: --budget 0")
    assert collect.said == ["differential.qp"] and collect.faults == []


def test_a_solver_that_cannot_be_built_is_a_contained_fault():
    collect = _Collect()
    result = _run(f"{PLUGINS}:missing_factory", [_crowded_problem()], collect=collect)
    assert result.cases == () and result.findings == () and result.note == "the solver could not be started"
    (fault,) = collect.faults
    assert fault.case == "differential.qp" and fault.name == "raised" and "cannot be built" in fault.message


def test_the_exact_solver_agrees_with_itself_on_every_case():
    result = _run("daqp", [_crowded_problem(), _obstacle_problem()])
    assert result.cases == tuple(f"qp/{k}" for k in range(1, 11)) + ("closed-loop/1", "closed-loop/2")
    assert result.findings == ()
    assert result.note.startswith("10 random problems and 2 closed-loop states; 0 disagreements")


def test_disagreements_the_exact_arbiter_settles_are_counted_not_reported():
    """A reference solver 0.01 m/s slow on the problems tagged agent 7 only: the
    implementation (exact) is right on both of them."""
    class SlowOnSeven:
        def __init__(self):
            self.inner = reference.make_solver("daqp")

        def solve(self, problem):
            s = self.inner.solve(problem)
            return dataclasses.replace(s, u=s.u - [0.01, 0.0]) if problem.agent == 7 else s

    with reference.registered_solver("slow-on-seven", SlowOnSeven):
        problems = [_tagged(_crowded_problem(), 7), _tagged(_obstacle_problem(), 7), _obstacle_problem()]
        result = _run("daqp", problems, reference_solver="slow-on-seven")
        assert result.findings == ()
        assert "; 2 disagreements with the reference settled" in result.note


def test_mirrored_barriers_are_reported_with_the_problem_and_the_rows_that_differ():
    problem = _obstacle_problem()
    result = _run("tests.falsify.gate_plugins:wrong_sign_solver", [problem])
    closed = [f for f in result.findings if f.case == "closed-loop/1"]
    assert len(closed) == 1 and closed[0].name == "u-mismatch" and closed[0].check == "differential.qp"
    got = reference.make_solver("daqp").solve(problem)
    assert closed[0].details["problem"] == problem.to_json()
    rows = closed[0].details["rows"]
    assert rows and all(r.split(" ")[0] in dense_qp(problem).labels for r in rows)
    assert f"vs reference {got.u.tolist()}" in closed[0].message and "rows that differ: " in closed[0].message


def test_at_most_ten_findings_are_kept_while_every_case_is_counted():
    problems = [_crowded_problem()] * 14
    result = _run(f"{PLUGINS}:always_infeasible", problems)
    assert len(result.cases) == 24 and len(result.findings) == 10
    assert all(f.name == "status-mismatch" and f.message == "status infeasible vs reference optimal"
               for f in result.findings if f.case.startswith("closed-loop/"))


def test_a_right_control_with_a_wrong_solution_fails_the_certificate():
    result = _run(f"{PLUGINS}:bad_multiplier_variable", [_obstacle_problem()])
    closed = [f for f in result.findings if f.case == "closed-loop/1"]
    assert [(f.check, f.name) for f in closed] == [("differential.qp", "certificate")]
    assert closed[0].message.startswith("solution fails the certificate check")


def test_an_obstacle_row_is_named_with_its_obstacle():
    problem = _obstacle_problem()
    exact = reference.make_solver("daqp").solve(problem)
    z = exact.z.copy()
    z[problem.layout.block("alpha_obs_p").start] -= 1e3   # B > 0: row (3b) of obstacle slot 0 drops below its bound
    assert diagnose_rows(problem, z, exact.z) == [f"3b[0] (obstacle {int(problem.obstacle_ids[0])})"]


# -- the thresholds of diagnose_rows, on a two-row QP whose numbers are exact in binary --

TOL = 2.0 ** -20   # row scales: tol (1 + |finite bound|): 2^-20 for the lower bound 0, 2^-19 for the upper bound 1


@pytest.fixture
def two_rows(monkeypatch):
    """``lower <= z <= upper`` with row 0 ("3h") bounded below by 0 and row 1
    ("3i") above by 1."""
    qp = DenseQP(Q=np.eye(2), F=np.zeros(2), A=np.eye(2), lower=np.array([0.0, -np.inf]),
                 upper=np.array([np.inf, 1.0]), labels=("3h", "3i"))
    monkeypatch.setattr("reference.qp.certificate.dense_qp", lambda problem: qp)
    return _crowded_problem()


def test_a_row_within_a_thousand_scales_of_its_bound_is_active(two_rows):
    exact = np.array([0.5, 0.0])
    assert diagnose_rows(two_rows, np.array([1000 * TOL, 0.0]), exact, tol=TOL) == ["3h"]
    assert diagnose_rows(two_rows, np.array([1000.5 * TOL, 0.0]), exact, tol=TOL) == []
    assert diagnose_rows(two_rows, np.array([0.5, 1 - 2000 * TOL]), exact, tol=TOL) == ["3i"]
    assert diagnose_rows(two_rows, np.array([0.5, 1 - 2001 * TOL]), exact, tol=TOL) == []


def test_a_violation_is_measured_against_the_row_own_bound(two_rows):
    """1.5 2^-20 above the upper bound 1 is within the row's scale 2^-19: not a
    violation; both solutions hold the row active, so no row differs."""
    assert diagnose_rows(two_rows, np.array([0.5, 1 + 1.5 * TOL]), np.array([0.5, 1.0]), tol=TOL) == []
    assert diagnose_rows(two_rows, np.array([0.5, 1 + 2.5 * TOL]), np.array([0.5, 1.0]), tol=TOL) == ["3i"]
    assert diagnose_rows(two_rows, np.array([-1.5 * TOL, 0.0]), np.array([0.5, 0.0]), tol=TOL) == ["3h"]


@pytest.fixture
def five_rows(monkeypatch):
    """Rows "3h" 0 <= z0, "3i" z1 <= 1, "3j[v]" 3 <= z2, "3j[omega]" z3 <= 0 and "3d[0]" z4 >= 0 (neighbour slot 0
    is agent 7). Scales tol (1 + |finite bound|): TOL, 2 TOL, 4 TOL, TOL, TOL."""
    inf = np.inf
    qp = DenseQP(Q=np.eye(5), F=np.zeros(5), A=np.eye(5), lower=np.array([0.0, -inf, 3.0, -inf, 0.0]),
                 upper=np.array([inf, 1.0, inf, 0.0, inf]), labels=("3h", "3i", "3j[v]", "3j[omega]", "3d[0]"))
    monkeypatch.setattr("reference.qp.certificate.dense_qp", lambda problem: qp)
    return SimpleNamespace(obstacle_ids=np.array([]), neighbour_ids=np.array([7]))


INSIDE = np.array([0.5, 0.5, 3.5, -0.5, 0.5])   # every row inactive


def _at(**rows):
    z = INSIDE.copy()
    for k, v in rows.items():
        z[int(k[1:])] = v
    return z


def test_a_violation_exactly_at_the_scale_is_none(five_rows):
    """z0 = -TOL is TOL below its bound 0: at the scale, not beyond it; both solutions hold the row active."""
    assert diagnose_rows(five_rows, _at(r0=-TOL), _at(r0=0.0), tol=TOL) == []
    assert diagnose_rows(five_rows, _at(r0=-2 * TOL), _at(r0=0.0), tol=TOL) == ["3h"]


def test_each_row_scale_comes_from_its_own_finite_bound(five_rows):
    """3 - 3 TOL is within row 2's scale 4 TOL; 1.5 TOL above row 3's bound 0 exceeds its scale TOL."""
    assert diagnose_rows(five_rows, _at(r2=3 - 3 * TOL), _at(r2=3.0), tol=TOL) == []
    assert diagnose_rows(five_rows, _at(r3=1.5 * TOL), _at(r3=0.0), tol=TOL) == ["3j[omega]"]


def test_activity_is_measured_from_the_bound_itself(five_rows):
    """z2 = 3 + 500 (4 TOL): within a thousand scales of its lower bound 3, so active; the exact z2 = 3.5 is not."""
    assert diagnose_rows(five_rows, _at(r2=3 + 2000 * TOL), INSIDE, tol=TOL) == ["3j[v]"]


def test_a_row_that_differs_is_named_with_its_agent(five_rows):
    assert diagnose_rows(five_rows, _at(r4=0.0), INSIDE, tol=TOL) == ["3d[0] (agent 7)"]


def test_the_default_tolerance_is_one_micro_unit(five_rows):
    """1e-5 below the bound 0 of row 0 is a violation at the default tol 1e-6 (scale 1e-6)."""
    assert diagnose_rows(five_rows, _at(r0=-1e-5), _at(r0=0.0)) == ["3h"]


def test_solutions_of_the_wrong_length_give_no_rows(five_rows):
    short = INSIDE[:-1]
    assert diagnose_rows(five_rows, short, short) == []
    assert diagnose_rows(five_rows, INSIDE, short) == []


@pytest.mark.parametrize("label, name", [
    ("3b[1]", "3b[1] (obstacle 9)"), ("3c[0]", "3c[0] (obstacle 4)"), ("3d[1]", "3d[1] (agent 2)"),
    ("3e[0]", "3e[0] (agent 7)"), ("3f[1]", "3f[1] (agent 2)"), ("3g[0]", "3g[0] (agent 7)"),
    ("3b[2]", "3b[2]"), ("3h", "3h"), ("A7[alpha_conn_p][1]", "A7[alpha_conn_p][1]"),
])
def test_a_row_label_names_the_obstacle_or_neighbour_of_its_slot(label, name):
    problem = SimpleNamespace(obstacle_ids=np.array([4, 9]), neighbour_ids=np.array([7, 2]))
    assert _row_name(problem, label) == name


def test_a_control_wrong_in_one_component_is_not_settled_by_the_other():
    """The turn rate 0.01 rad/s off and the speed exact: the exact arbiter disagrees on u, so it is a finding."""
    result = _run(f"{PLUGINS}:turn_rate_off", [_crowded_problem()])
    assert result.findings and all(f.name == "u-mismatch" and "(|du| 0.01)" in f.message for f in result.findings)


def test_a_solver_that_hangs_is_stopped_at_the_timeout_and_recorded_per_case():
    collect = _Collect()
    result = differential_qp(f"{PLUGINS}:hangs", [_crowded_problem()], budget=1, seed=3, reference_solver="daqp",
                             tolerance=1e-4, timeout=0.5, faults=collect.faults, fault_finding=collect.fault_finding,
                             say=collect.say)
    assert collect.faults and collect.faults[0].name == "timeout" and collect.faults[0].case == "qp/1"
    assert "no answer within 0.5 s" in collect.faults[0].message       # the timeout given, not a default
    assert result.findings == () and result.known == ()


def test_checks_that_did_not_run_name_themselves_and_know_nothing():
    zero = _run("daqp", [_crowded_problem()], budget=0)
    broken = _run(f"{PLUGINS}:missing_factory", [_crowded_problem()])
    assert [(r.name, r.known) for r in (zero, broken)] == [("differential.qp", ()), ("differential.qp", ())]
