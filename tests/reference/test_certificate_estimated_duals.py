"""Multipliers estimated for a primal-only answer (docs/formalization.md
§Certificate, "Without multipliers"): the strict nearly-active set takes a
row whose slack is exactly ``10 tol (1 + |bound|)`` and not one a little more
slack, on either side; a row active at both bounds keeps its multiplier; and
of two failing estimates the one with the smaller worst residual/threshold
ratio is reported, the strict one on a tie.

Every case is the agent at its goal heading +x, so that (3h) is
``-delta_p <= 0`` (y = 1 at delta_p = 0) and (3i) ``-delta_theta <= 1/8``
(theta_gthr = 1/2; y = 7/8 at delta_theta = -1/8), with v_max = -v_min = 1/4,
Q = I and tol = 2^-20 unless stated: binary numbers, so the slacks below sit
exactly on the thresholds."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reference.qp.certificate import certify, row_labels
from reference.qp.problem import LocalSolution, QPParams, SolveStatus

from .qp_cases import make_problem

TOL = 2.0**-20
PARAMS = QPParams(v_max=0.25, v_min=-0.25, theta_goal_threshold=0.5)
STRICT_EDGE = 12.5 * TOL  # 10 tol (1 + |v_max|)


def at_goal(u_prev, params=PARAMS, **kw):
    return make_problem([0.0, 0.0, 0.0], [0.0, 0.0], u_prev=u_prev, params=params, **kw)


def estimate(problem, z, tol=TOL):
    z = np.asarray(z, dtype=float)
    return certify(problem, LocalSolution(u=z[:2], status=SolveStatus.OPTIMAL, z=z), tol=tol)


def with_mirror(v: float, side: float):
    """v near the bound ``side * 1/4`` that u_prev = (side * 3/8, 0) pushes it to (multiplier
    side * (1/8 + s) at slack s), and a neighbour at 2 d_m = 5/4 exactly (B = 0), ahead (side = +1)
    or behind (-1), moving along x at v_j = v + side * 400 tol: its (3d) row
    ``-side 5/4 v >= -side 5/4 v_j`` is ``side * v <= side * v_j`` with slack 500 tol, inside the
    wide active set only.  Its column is 5/4 times the box row's, so NNLS prefers it when both are
    in the set, and it then fails complementarity: (1/10) 500 tol / (1 + 1/10) ~ 45 tol against
    tol (1 + omega_max) = 3 tol."""
    params = dataclasses.replace(PARAMS, safety_distance=0.625)
    problem = at_goal([side * 0.375, 0.0], params, neighbours=[[side * 1.25, 0.0, 0.0]],
                      controls=[[v + side * 400 * TOL, 0.0]])
    problem = dataclasses.replace(problem, agent_heading_active=np.array([False]))
    return problem, np.array([v, 0.0, 1.0, 1.0, 0.0, -0.125])


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_box_row_with_slack_exactly_at_the_strict_edge_is_in_the_strict_set(side):
    problem, z = with_mirror(side * (0.25 - STRICT_EDGE), side)
    labels = row_labels(problem)
    cert = estimate(problem, z)
    assert cert.ok and cert.duals_estimated
    assert cert.duals[labels.index("3j[v]")] == pytest.approx(side * (0.125 + STRICT_EDGE), rel=1e-12)
    assert cert.duals[labels.index("3d[0]")] == 0.0
    assert cert.duals[labels.index("3h")] == pytest.approx(1.0, rel=1e-12)
    assert cert.duals[labels.index("3i")] == pytest.approx(0.875, rel=1e-12)


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_a_box_row_just_past_the_strict_edge_waits_for_the_wide_set(side):
    """slack 13 tol: the strict set misses the v row (stationarity 1/8 off); the wide set
    explains v by the (3d) row, y = -(1/8 + 13 tol) / (5/4) (its lower bound is active whichever
    side v is on), and fails complementarity."""
    problem, z = with_mirror(side * (0.25 - 13 * TOL), side)
    labels = row_labels(problem)
    cert = estimate(problem, z)
    assert not cert.ok and cert.duals_estimated
    assert cert.reason.startswith("complementarity ")
    assert cert.duals[labels.index("3d[0]")] == pytest.approx(-(0.125 + 13 * TOL) / 1.25, rel=1e-9)
    assert cert.duals[labels.index("3j[v]")] == 0.0
    assert cert.complementarity == pytest.approx(0.1 * 500 * TOL / 1.1, rel=1e-3)
    assert cert.stationarity < 1e-15


def test_a_row_active_at_both_bounds_keeps_its_multiplier():
    """v_min = v_max = 1/4 and v_prev = 3/8: the v row is active on both sides, NNLS puts 1/8 on
    its upper side and 0 on its lower, and the row's multiplier is their sum 1/8."""
    params = dataclasses.replace(PARAMS, v_min=0.25)
    cert = estimate(at_goal([0.375, 0.0], params), [0.25, 0.0, 0.0, -0.125])
    assert cert.ok and cert.duals_estimated
    assert cert.duals == pytest.approx([1.0, 0.875, 0.125, 0.0], rel=1e-12)


def test_a_tie_in_the_worst_ratio_keeps_the_strict_estimate():
    """omega = 3 = omega_prev, 1 past omega_max: a primal ratio 1 / (4 tol) in both estimates.
    v = 1/4 - 13 tol is out of the strict set (stationarity 1/8 + 13 tol, ratio ~ 1 / (32 tol))
    and in the wide one, which fixes stationarity; the worst ratios tie, so the strict estimate --
    no multiplier on v -- is reported."""
    v = 0.25 - 13 * TOL
    problem = at_goal([0.375, 3.0])
    cert = estimate(problem, [v, 3.0, 0.0, -0.125])
    assert not cert.ok and cert.duals_estimated
    assert cert.primal_residual == 1.0 and cert.primal_tol == 4 * TOL
    assert cert.stationarity == 0.125 + 13 * TOL
    assert cert.duals[row_labels(problem).index("3j[v]")] == 0.0
    assert cert.reason.startswith("primal residual 1 > ") and "; stationarity 0.125 > " in cert.reason


def test_a_wide_estimate_with_a_worse_complementarity_is_not_reported():
    """tol = 2^-8, v = 0 with v_prev = 1/8 (multiplier 1/8 on v_max at slack 1/4: outside the strict
    set 10 tol 5/4 ~ 0.049, inside the wide one), omega = omega_prev = 1/4 with weight 64 (so
    |Q z| = |F| = 16 and the stationarity threshold is 17 tol).  Strict: stationarity 1/8, ratio
    (1/8) / (17 tol) ~ 1.9.  Wide: complementarity (1/8)(1/4) / (9/8) = 1/36 against
    tol (1 + omega_max = 1/2), ratio ~ 4.7.  The strict estimate is reported."""
    tol = 2.0**-8
    params = dataclasses.replace(PARAMS, omega_max=0.5, weight_omega=64.0)
    problem = at_goal([0.125, 0.25], params)
    cert = estimate(problem, [0.0, 0.25, 0.0, -0.125], tol=tol)
    assert not cert.ok and cert.duals_estimated
    assert cert.stationarity == 0.125 and cert.stationarity_tol == 17 * tol
    assert cert.complementarity == 0.0
    assert cert.duals[row_labels(problem).index("3j[v]")] == 0.0
    assert cert.reason == "stationarity 0.125 > 0.0664"
