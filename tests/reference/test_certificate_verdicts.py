"""The certificate's verdict fields: what a rejected solution reports (no z,
bad shapes, non-finite values), how a solution of another shape is read, the
exact reason text of each failed check, and that each check passes with its
residual exactly at the threshold."""

from __future__ import annotations

import math

import numpy as np

from reference.qp.certificate import certify
from reference.qp.problem import LocalSolution, QPParams, SolveStatus

from .qp_cases import make_problem

# At the goal, heading +x, no neighbour, u_prev = (0.375, 0): z = (v, omega, delta_p, delta_theta) with rows
# 3h (-delta_p <= 0), 3i (-delta_theta <= 1/8), 3j[v] (-1/4 <= v <= 1/4), 3j[omega] (-2 <= omega <= 2).
# Optimum z* = (1/4, 0, 0, -1/8), y* = (1, 7/8, 1/8, 0): Q z + F + A^T y vanishes on each component.
PARAMS = QPParams(v_max=0.25, v_min=-0.25, theta_goal_threshold=0.5)
PROBLEM = make_problem([0.0, 0.0, 0.0], [0.0, 0.0], u_prev=[0.375, 0.0], params=PARAMS)
Z_OPT = np.array([0.25, 0.0, 0.0, -0.125])
Y_OPT = np.array([1.0, 0.875, 0.125, 0.0])
TOL = 2.0**-20


def solution(z, duals=None) -> LocalSolution:
    return LocalSolution(u=np.zeros(2), status=SolveStatus.OPTIMAL, z=z, duals=duals)


def assert_rejected_without_numbers(cert, reason: str) -> None:
    assert cert.ok is False
    assert cert.reason == reason
    assert [cert.primal_residual, cert.stationarity, cert.dual_sign, cert.complementarity] == [math.inf] * 4
    assert [cert.primal_tol, cert.stationarity_tol, cert.dual_tol] == [0.0, 0.0, 0.0]
    assert cert.duals is None
    assert cert.duals_estimated is False
    assert math.isnan(cert.objective)


def test_the_hand_solved_optimum_is_certified_with_its_duals():
    cert = certify(PROBLEM, solution(Z_OPT, Y_OPT))
    assert cert.ok is True and cert.reason == ""
    assert cert.duals_estimated is False
    assert np.array_equal(cert.duals, Y_OPT)
    assert [cert.primal_residual, cert.stationarity, cert.dual_sign, cert.complementarity] == [0.0] * 4


def test_a_missing_z_is_rejected_with_infinite_residuals_and_no_thresholds():
    assert_rejected_without_numbers(certify(PROBLEM, solution(None, Y_OPT)), "no decision vector z")


def test_a_z_of_the_wrong_size_is_rejected_with_both_sizes():
    assert_rejected_without_numbers(certify(PROBLEM, solution(Z_OPT[:3], Y_OPT)), "z has 3 entries, the layout has 4")


def test_a_non_finite_z_is_rejected():
    z = Z_OPT.copy()
    z[3] = -math.inf
    assert_rejected_without_numbers(certify(PROBLEM, solution(z, Y_OPT)), "z is not finite")


def test_a_z_with_missing_entries_is_not_finite_rather_than_an_error():
    z = [0.25, None, 0.0, -0.125]
    assert_rejected_without_numbers(certify(PROBLEM, solution(z, Y_OPT)), "z is not finite")


def test_duals_of_the_wrong_length_are_rejected_with_both_sizes():
    cert = certify(PROBLEM, solution(Z_OPT, np.r_[Y_OPT, 0.0]))
    assert_rejected_without_numbers(cert, "duals have 5 entries, QP (3) has 4 rows")


def test_non_finite_duals_are_rejected():
    y = Y_OPT.copy()
    y[1] = math.nan
    assert_rejected_without_numbers(certify(PROBLEM, solution(Z_OPT, y)), "duals are not finite")


def test_duals_with_missing_entries_are_not_finite_rather_than_an_error():
    y = [1.0, None, 0.125, 0.0]
    assert_rejected_without_numbers(certify(PROBLEM, solution(Z_OPT, y)), "duals are not finite")


def test_a_column_z_and_row_duals_are_read_as_vectors():
    cert = certify(PROBLEM, solution(Z_OPT.reshape(4, 1), Y_OPT.reshape(1, 4)))
    assert cert.ok is True
    assert cert.objective == -0.1796875
    assert np.array_equal(cert.duals, Y_OPT)


def test_every_failed_check_is_named_with_its_residual_and_threshold():
    """z = (1/4, 3, 0, -1/8), y = (-1/2, 7/8, 1/8, 1), tol 1e-6: omega = 3 is 1 past omega_max
    (threshold 1e-6 (1 + 3)); stationarity on omega 3 + 0 + 1 = 4 (threshold 1e-6 (1 + |Q z| = 3));
    y(3h) = -1/2 on a row with no lower bound (threshold 1e-6 (1 + 1)); complementarity of the omega
    row 1 * |2 - 3| / (1 + 1) = 1/2."""
    z = np.array([0.25, 3.0, 0.0, -0.125])
    y = np.array([-0.5, 0.875, 0.125, 1.0])
    cert = certify(PROBLEM, solution(z, y))
    assert cert.ok is False
    assert cert.reason == ("primal residual 1 > 4e-06; stationarity 4 > 4e-06; dual sign 0.5 > 2e-06; "
                           "complementarity 0.5 > 4e-06")
    assert [cert.primal_residual, cert.stationarity, cert.dual_sign, cert.complementarity] == [1.0, 4.0, 0.5, 0.5]


def test_a_multiplier_on_a_slack_box_row_is_named_by_both_checks_it_fails():
    """z* with y(3j[omega]) = 1: omega = 0 leaves slack 2 on its upper bound, 1 * 2 / (1 + 1) = 1;
    stationarity on omega is then 0 + 0 + 1 = 1 as well."""
    y = Y_OPT.copy()
    y[3] = 1.0
    cert = certify(PROBLEM, solution(Z_OPT, y))
    assert cert.reason == "stationarity 1 > 2e-06; complementarity 1 > 3e-06"


def test_a_primal_residual_exactly_at_its_threshold_passes():
    """v = 1/4 + 3 tol with tol = 2^-20: 3 tol over v_max, and the threshold is tol (1 + omega_max) = 3 tol.
    The v multiplier 1/8 - 3 tol keeps stationarity at 0."""
    z = np.array([0.25 + 3 * TOL, 0.0, 0.0, -0.125])
    y = np.array([1.0, 0.875, 0.125 - 3 * TOL, 0.0])
    cert = certify(PROBLEM, solution(z, y), tol=TOL)
    assert cert.primal_residual == 3 * TOL and cert.primal_tol == 3 * TOL
    assert cert.ok is True and cert.reason == ""
