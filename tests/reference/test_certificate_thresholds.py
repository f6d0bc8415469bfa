"""The certificate's thresholds, exactly as docs/formalization.md §Certificate
states them: ``tol (1 + scale)`` with the scale the largest of its terms --
each term in turn the largest -- and no floor of 1 on a scale below 1.

All numbers are binary fractions and tol = 2^-20, so every threshold is exact."""

from __future__ import annotations

import dataclasses

import numpy as np

from reference.qp.certificate import certify
from reference.qp.problem import LocalSolution, QPParams, SolveStatus

from .qp_cases import make_problem

# At the goal, heading +x, no neighbour: z = (v, omega, delta_p, delta_theta) with rows 3h (-delta_p <= 0),
# 3i (-delta_theta <= 1/8), 3j[v] (-1/4 <= v <= 1/4), 3j[omega] (-omega_max <= omega <= omega_max);
# Q = I and F = (-v_prev, -omega_prev, 1, 1).
PARAMS = QPParams(v_max=0.25, v_min=-0.25, theta_goal_threshold=0.5)
TOL = 2.0**-20
Z_OPT = np.array([0.25, 0.0, 0.0, -0.125])
Y_OPT = np.array([1.0, 0.875, 0.125, 0.0])


def certificate(z, y, *, u_prev=(0.375, 0.0), params=PARAMS):
    problem = make_problem([0.0, 0.0, 0.0], [0.0, 0.0], u_prev=u_prev, params=params)
    z = np.asarray(z, dtype=float)
    return certify(problem, LocalSolution(u=z[:2], status=SolveStatus.OPTIMAL, z=z, duals=np.asarray(y, float)),
                   tol=TOL)


def test_the_primal_scale_is_not_floored_at_one():
    """omega_max = 1/2: the largest |bound| is 1/2 and the largest |A z| is v = 1/4."""
    cert = certificate(Z_OPT, Y_OPT, params=dataclasses.replace(PARAMS, omega_max=0.5))
    assert cert.ok
    assert cert.primal_tol == 1.5 * TOL


def test_the_primal_scale_is_the_largest_row_value_when_it_exceeds_every_bound():
    """omega = 3 (1 outside omega_max = 2): |A z| = 3 beats every |bound| <= 2."""
    cert = certificate([0.25, 3.0, 0.0, -0.125], Y_OPT, u_prev=(0.375, 3.0))
    assert cert.primal_residual == 1.0
    assert cert.primal_tol == 4 * TOL


def test_the_stationarity_scale_can_be_the_largest_Qz():
    """omega = 3/2 off its optimum 0: |Q z| = 3/2 beats |F| = 1 and |A^T y| = 1; stationarity 3/2."""
    cert = certificate([0.25, 1.5, 0.0, -0.125], Y_OPT)
    assert cert.stationarity == 1.5
    assert cert.stationarity_tol == 2.5 * TOL


def test_the_stationarity_scale_can_be_the_largest_F():
    """omega_prev = 3/2 with omega = 0: |F| = 3/2 beats |Q z| = 1/4 and |A^T y| = 1."""
    cert = certificate(Z_OPT, Y_OPT, u_prev=(0.375, 1.5))
    assert cert.stationarity == 1.5
    assert cert.stationarity_tol == 2.5 * TOL


def test_the_stationarity_scale_can_be_the_largest_ATy():
    """y(3j[omega]) = 3/2: |A^T y| = 3/2 beats |Q z| = 1/4 and |F| = 1."""
    cert = certificate(Z_OPT, [1.0, 0.875, 0.125, 1.5])
    assert cert.stationarity == 1.5
    assert cert.stationarity_tol == 2.5 * TOL


def test_the_stationarity_scale_is_at_least_the_unit_delta_weight_of_F():
    cert = certificate(Z_OPT, Y_OPT)
    assert cert.ok
    assert cert.stationarity_tol == 2 * TOL


def test_the_dual_threshold_grows_with_the_largest_multiplier():
    """y(3j[omega]) = 3/2 on an omega at 0 with omega_prev = 3/2: stationarity holds, and the
    threshold is tol (1 + 3/2)."""
    cert = certificate(Z_OPT, [1.0, 0.875, 0.125, 1.5], u_prev=(0.375, 1.5))
    assert cert.dual_tol == 2.5 * TOL


def test_the_dual_scale_is_not_floored_at_one():
    """y = (1/2, 1/4, 1/8, 0), not optimal: only max |y| = 1/2 enters, threshold tol (1 + 1/2)."""
    cert = certificate(Z_OPT, [0.5, 0.25, 0.125, 0.0])
    assert cert.dual_tol == 1.5 * TOL
