"""The solver-independent certificate: it accepts Clarabel's solutions and
rejects perturbed ones by the right amounts."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, note, settings

from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.qp.certificate import DEFAULT_TOL, certify, dense_qp, row_labels
from reference.qp.cvxpy_ref import CvxpyReferenceSolver
from reference.qp.problem import LocalSolution, QPParams, SolveStatus

from .qp_cases import connectivity_edge, head_on, make_problem

SOLVER = CvxpyReferenceSolver()


_SAME = object()


def with_z(solution: LocalSolution, z, duals=_SAME) -> LocalSolution:
    return dataclasses.replace(solution, z=np.asarray(z, dtype=float), u=np.asarray(z[:2]),
                               duals=solution.duals if duals is _SAME else duals)


def test_row_order_and_count_follow_the_spec():
    problem = make_problem([0.0, 0.0, 0.0], [1.0, 0.0], neighbours=[[0.5, 0.0, 0.0], [0.0, 0.6, 0.0]],
                           n_connected=1, obstacle_points=[[0.0, -0.5]], curvature=[math.inf])
    assert row_labels(problem) == ("3b[0]", "3c[0]", "3d[0]", "3d[1]", "3e[0]", "3e[1]", "3f[0]", "3g[0]",
                                   "3h", "3i", "3j[v]", "3j[omega]")
    bounded = dataclasses.replace(problem, params=QPParams(alpha_min=0.0))
    labels = row_labels(bounded)
    assert len(labels) == 12 + bounded.layout.alphas.stop - bounded.layout.alphas.start
    assert labels[12] == "A7[alpha_obs_p][0]" and labels[-1] == "A7[alpha_conn_theta][0]"
    qp = dense_qp(problem)
    assert qp.A.shape == (12, problem.layout.size)
    # (3d) row 0: (d . e) v + B alpha >= d . pdot with d = (-0.5, 0), B = 0.125 - 0.02
    row = qp.A[2]
    assert row[0] == pytest.approx(-0.5) and row[problem.layout.block("alpha_agent_p").start] == pytest.approx(0.105)
    assert qp.lower[2] == 0.0 and qp.upper[2] == math.inf
    assert qp.upper[8] == pytest.approx(-0.5)  # (3h): -lambda_p V_p = -1/2


def test_accepts_clarabel_on_hand_cases_with_tiny_residuals():
    for problem in (head_on(), connectivity_edge()):
        sol = SOLVER.solve(problem)
        cert = certify(problem, sol)
        assert cert.ok and not cert.duals_estimated, cert.reason
        assert cert.primal_residual < 1e-9
        assert cert.stationarity < 1e-8
        assert cert.complementarity < 1e-8
        assert cert.dual_sign == 0.0
        assert cert.objective == pytest.approx(sol.objective)


def test_rejects_a_perturbed_alpha_by_the_exact_violation():
    problem = head_on()
    sol = SOLVER.solve(problem)
    k = problem.layout.block("alpha_agent_p").start
    z = sol.z.copy()
    z[k] -= 1e-2  # (3d) is active with coefficient B = 0.025 on this alpha
    cert = certify(problem, with_z(sol, z))
    assert not cert.ok
    assert cert.primal_residual == pytest.approx(0.025 * 1e-2, rel=1e-6)
    assert cert.stationarity == pytest.approx(problem.params.weight_alpha * 1e-2, rel=1e-5)
    assert "primal residual" in cert.reason and "stationarity" in cert.reason


def test_rejects_a_perturbed_input_by_stationarity():
    problem = connectivity_edge()
    sol = SOLVER.solve(problem)
    z = sol.z.copy()
    z[1] += 1e-3  # omega: inside the box, on no active row
    cert = certify(problem, with_z(sol, z))
    assert not cert.ok
    assert cert.stationarity == pytest.approx(problem.params.weight_omega * 1e-3, rel=1e-3)
    assert cert.stationarity > 100 * cert.stationarity_tol


def test_rejects_wrong_signed_and_misplaced_multipliers():
    problem = head_on()
    sol = SOLVER.solve(problem)
    labels = row_labels(problem)
    y = sol.duals.copy()
    y[labels.index("3d[0]")] *= -1  # a ">=" row with y > 0
    cert = certify(problem, with_z(sol, sol.z, duals=y))
    assert not cert.ok
    assert cert.dual_sign == pytest.approx(abs(sol.duals[labels.index("3d[0]")]), rel=1e-9)
    y = sol.duals.copy()
    y[labels.index("3j[v]")] = 1.0  # v = -0.094 is far from v_max = 0.3
    cert = certify(problem, with_z(sol, sol.z, duals=y))
    assert not cert.ok
    assert cert.complementarity == pytest.approx(0.5 * (0.3 - sol.u[0]), rel=1e-6)  # y s / (1 + y), y = 1


def test_bad_shapes_and_missing_z_are_rejected_with_a_reason():
    problem = head_on()
    sol = SOLVER.solve(problem)
    assert not certify(problem, dataclasses.replace(sol, z=None)).ok
    assert "no decision vector" in certify(problem, dataclasses.replace(sol, z=None)).reason
    assert "entries" in certify(problem, dataclasses.replace(sol, z=sol.z[:-1])).reason
    assert "duals" in certify(problem, dataclasses.replace(sol, duals=sol.duals[:-1])).reason
    z = sol.z.copy()
    z[0] = math.nan
    assert "not finite" in certify(problem, with_z(sol, z)).reason


def test_estimated_multipliers_certify_a_primal_only_answer():
    problem = head_on()
    sol = SOLVER.solve(problem)
    cert = certify(problem, dataclasses.replace(sol, duals=None))
    assert cert.ok and cert.duals_estimated
    assert np.allclose(cert.duals, sol.duals, atol=1e-6)
    z = sol.z.copy()
    z[0] += 1e-3  # v off the optimum: no nonnegative multipliers explain it
    cert = certify(problem, dataclasses.replace(with_z(sol, z), duals=None))
    assert not cert.ok and cert.duals_estimated
    assert cert.stationarity > 1e-5


def test_tolerance_is_relative_and_stated():
    problem = head_on()
    sol = SOLVER.solve(problem)
    cert = certify(problem, sol)
    assert cert.primal_tol == pytest.approx(DEFAULT_TOL * (1 + max(np.max(np.abs(dense_qp(problem).A @ sol.z)), 4.5)))
    assert not certify(problem, sol, tol=1e-20).ok  # nothing is exact at 1e-20


@settings(max_examples=50)
@given(local_qp_problems(params=qp_params(), max_violation=0.005))
def test_clarabel_optima_are_certified_with_and_without_their_duals(problem):
    sol = SOLVER.solve(problem)
    note(f"{sol.status} {dict(sol.info)}")
    assume(sol.status is SolveStatus.OPTIMAL)
    with_duals = certify(problem, sol)
    assert with_duals.ok, with_duals.reason
    assert with_duals.primal_residual <= 1e-2 * with_duals.primal_tol  # Clarabel runs at 1e-10
    estimated = certify(problem, dataclasses.replace(sol, duals=None))
    if np.max(np.abs(sol.duals)) <= 1e6:
        # (with a barrier numerically at zero the exact multipliers grow like
        # 1 / B and NNLS cannot reproduce them: a documented limitation)
        assert estimated.ok, estimated.reason
    z = sol.z.copy()
    z[0] += 1e-2 if z[0] < 0 else -1e-2  # move v by 1 cm/s inside the box
    off = certify(problem, with_z(sol, z))
    assert not off.ok, "a 1 cm/s change of v must not be certified optimal"


def test_estimated_multipliers_report_the_better_of_the_two_active_sets():
    # alpha of the (3d) row raised by 4e-3: the row is 0.025 x 4e-3 = 1e-4 slack, outside the strict
    # active set (slack <= 10 tol) but inside the wide one (<= 1e3 tol).  Without (3d) no multipliers
    # explain stationarity (residual ~5); with it stationarity nearly holds and complementarity fails by
    # y s / (1 + y) ~ s = 1e-4 (|y| ~ 59): the second, better set is reported
    problem = head_on()
    sol = SOLVER.solve(problem)
    z = sol.z.copy()
    z[problem.layout.block("alpha_agent_p").start] += 4e-3
    cert = certify(problem, dataclasses.replace(with_z(sol, z), duals=None))
    assert not cert.ok and cert.duals_estimated
    assert cert.stationarity < 1e-2 and "stationarity" in cert.reason
    assert cert.complementarity == pytest.approx(1e-4, rel=0.03) and "complementarity" in cert.reason
    assert cert.duals[row_labels(problem).index("3d[0]")] < -50  # the (3d) row carries the multiplier
