"""The KKT residuals and the Farkas check of padded QP blocks, on small QPs
solved by hand.

The blocks use the smallest pattern (no obstacle, neighbour or connected
slot): z = (v, omega, delta_p, delta_theta) and four rows with the pattern's
entries -- row 0 on (v, delta_p), row 1 on (v, omega, delta_theta), row 2 on v,
row 3 on omega -- whose values are chosen freely here.  Sign convention:
``P z + q + A^T y = 0``, y >= 0 at an active upper bound, y <= 0 at a lower.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference.qp.kkt import KKTResiduals, KKTTolerances, farkas_certificate_ok, kkt_residuals
from reference.qp.osqp_assembly import Padding, QPBatch, pattern_for

INF = math.inf
PATTERN = pattern_for(Padding(0, 0, 0))


def batch(blocks: list[dict]) -> QPBatch:
    """A QPBatch of dense blocks {P, q, A (4x4), l, u[, row_mask, var_mask]} on PATTERN."""
    rows, cols = PATTERN.row_of, PATTERN.col_of
    data = []
    for b in blocks:
        A = np.asarray(b["A"], float)
        outside = np.ones_like(A, bool)
        outside[rows, cols] = False
        assert not A[outside].any(), "entry outside the pattern"
        data.append(A[rows, cols])

    def stack(key, default):
        return np.array([np.asarray(b.get(key, default), dtype=type(default[0])) for b in blocks])

    return QPBatch(pattern=PATTERN, P=stack("P", [1.0] * 4), q=stack("q", [0.0] * 4), A=np.array(data),
                   l=stack("l", [-INF] * 4), u=stack("u", [INF] * 4), var_mask=stack("var_mask", [True] * 4),
                   row_mask=stack("row_mask", [True] * 4), counts=np.zeros((len(blocks), 3), int))


# Block UPPER: min 1/2 (2 v^2 + w^2 + 4 dp^2 + dt^2) - 4 v
#   s.t. 2 v - 2 dp <= 2 (row 0), w - dt <= 3 (row 1), -1 <= v <= 1.5 (row 2), -1 <= w <= 1 (row 3).
# Row 0 active: 2 v - 4 + 2 y0 = 0, 4 dp - 2 y0 = 0, 2 v - 2 dp = 2  =>  y0 = 2/3, v = 4/3, dp = 1/3.
UPPER = dict(P=[2.0, 1.0, 4.0, 1.0], q=[-4.0, 0.0, 0.0, 0.0],
             A=[[2.0, 0, -2.0, 0], [0, 1.0, 0, -1.0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]],
             l=[-INF, -INF, -1.0, -1.0], u=[2.0, 3.0, 1.5, 1.0])
Z_UPPER = np.array([4 / 3, 0.0, 1 / 3, 0.0])
Y_UPPER = np.array([2 / 3, 0.0, 0.0, 0.0])

# Block LOWER: min 1/2 (v^2 + 2 w^2 + dp^2 + dt^2) + 2 w  s.t. 4 v >= 2 (row 2), -5 <= w <= 5 (row 3),
# rows 0 and 1 slack.  Row 2 active at its lower bound: v = 1/2, v + 4 y2 = 0 => y2 = -1/8; w = -1.
LOWER = dict(P=[1.0, 2.0, 1.0, 1.0], q=[0.0, 2.0, 0.0, 0.0],
             A=[[0, 0, -1.0, 0], [0, 1.0, 0, -1.0], [4.0, 0, 0, 0], [0, 1.0, 0, 0]],
             l=[-INF, -10.0, 2.0, -5.0], u=[5.0, 10.0, 8.0, 5.0])
Z_LOWER = np.array([0.5, -1.0, 0.0, 0.0])
Y_LOWER = np.array([0.0, 0.0, -0.125, 0.0])


def residuals(blocks, z, y, **kw) -> KKTResiduals:
    return kkt_residuals(batch(blocks), np.atleast_2d(z), np.atleast_2d(y), **kw)


def test_the_hand_solved_optima_have_zero_residuals():
    res = residuals([UPPER, LOWER], [Z_UPPER, Z_LOWER], [Y_UPPER, Y_LOWER])
    assert res.primal == pytest.approx([0, 0], abs=1e-15)
    assert res.dual == pytest.approx([0, 0], abs=1e-15)
    assert res.complementarity == pytest.approx([0, 0], abs=1e-15)
    assert res.passed(KKTTolerances()).tolist() == [True, True]


def test_an_upper_row_violation_is_measured_in_units_of_z():
    eps = 1e-3
    z = Z_UPPER + [eps, 0, 0, 0]  # 2 v - 2 dp = 2 + 2 eps: 2 eps over a row of norm 2
    res = residuals([UPPER], z, Y_UPPER)
    assert res.primal[0] == pytest.approx(eps, rel=1e-9)
    assert res.dual[0] == pytest.approx(2 * eps, rel=1e-9)  # P_v eps
    assert res.complementarity[0] == pytest.approx(2 / 3 * 2 * eps, rel=1e-9)  # y0 * slack


def test_a_lower_row_violation_in_a_later_block_is_measured_there():
    eps = 2e-3
    z = np.array([Z_UPPER, Z_LOWER - [eps, 0, 0, 0]])  # 4 v = 2 - 4 eps: 4 eps over a row of norm 4
    res = residuals([UPPER, LOWER], z, [Y_UPPER, Y_LOWER])
    assert res.primal[0] == pytest.approx(0, abs=1e-15)
    assert res.primal[1] == pytest.approx(eps, rel=1e-9)
    assert res.dual[1] == pytest.approx(eps, rel=1e-9)
    assert res.complementarity[1] == pytest.approx(0.125 * 4 * eps, rel=1e-9)
    assert res.passed(KKTTolerances()).tolist() == [True, False]


def test_the_largest_row_and_variable_decide():
    # four violated rows (2/3, 1, 0.5 and 3 in units of z) and two stationarity errors
    z = np.array([2.0, 4.0, 1 / 3, 0.0])
    res = residuals([UPPER], z, Y_UPPER)
    assert res.primal[0] == pytest.approx(3.0)  # w = 4 > 1 on row 3, the largest of 1/3, 1, 0.5, 3
    stat = np.array(UPPER["P"]) * z + UPPER["q"] + np.array(UPPER["A"]).T @ Y_UPPER
    assert res.dual[0] == pytest.approx(np.abs(stat).max())
    assert np.abs(stat).argmax() == 1  # omega: 4, not v (4/3) or dp


def test_a_multiplier_of_the_wrong_sign_counts_in_full():
    y = -Y_UPPER  # row 0 has no lower bound: |y0| is the residual, whatever the slack
    res = residuals([UPPER], Z_UPPER, y)
    assert res.complementarity[0] == pytest.approx(2 / 3)
    assert res.dual[0] == pytest.approx(8 / 3)  # v: 8/3 - 4 - 4/3; dp: 4/3 + 4/3
    y = Y_LOWER.copy()
    y[0] = 0.25  # row 0 of LOWER has an upper bound 5 and slack 5: 0.25 * 5
    assert residuals([LOWER], Z_LOWER, y).complementarity[0] == pytest.approx(1.25)


def test_a_multiplier_on_a_slack_row_is_weighted_by_its_slack():
    y = Y_UPPER + [0, 0, 0, 0.5]  # omega = 0, u = 1: slack 1 on the upper side
    assert residuals([UPPER], Z_UPPER, y).complementarity[0] == pytest.approx(0.5)
    y = Y_UPPER + [0, 0, 0, -0.25]  # l = -1: slack 1 on the lower side
    assert residuals([UPPER], Z_UPPER, y).complementarity[0] == pytest.approx(0.25)
    y = Y_UPPER + [0, 0, -0.5, 0]  # v = 4/3, l = -1: slack 7/3
    assert residuals([UPPER], Z_UPPER, y).complementarity[0] == pytest.approx(0.5 * 7 / 3)


def test_held_rows_excuse_only_their_own_bound():
    y = Y_UPPER + [0, 0, 0, 0.5]
    none = residuals([UPPER], Z_UPPER, y)
    held = np.zeros((1, 4), int)
    assert residuals([UPPER], Z_UPPER, y, held=held).complementarity[0] == pytest.approx(none.complementarity[0])
    held[0, 3] = 1  # row 3 held at its upper bound: its upper slack counts as zero
    assert residuals([UPPER], Z_UPPER, y, held=held).complementarity[0] == pytest.approx(0, abs=1e-15)
    held[0, 3] = -1  # held at the other bound: the upper slack still counts
    assert residuals([UPPER], Z_UPPER, y, held=held).complementarity[0] == pytest.approx(0.5)
    y_lo = Y_UPPER + [0, 0, 0, -0.25]
    assert residuals([UPPER], Z_UPPER, y_lo, held=held).complementarity[0] == pytest.approx(0, abs=1e-15)
    held[0, 3] = 1
    assert residuals([UPPER], Z_UPPER, y_lo, held=held).complementarity[0] == pytest.approx(0.25)
    # a wrong-signed multiplier on a held row still fails
    held = np.array([[1, 0, 0, 0]])
    assert residuals([UPPER], Z_UPPER, -Y_UPPER, held=held).complementarity[0] == pytest.approx(2 / 3)


def test_inactive_rows_and_variables_are_ignored():
    block = dict(UPPER, row_mask=[True, False, True, True], u=[2.0, -7.0, 1.5, 1.0])  # row 1 violated by 7
    y = Y_UPPER + [0, 3.0, 0, 0]  # and a multiplier on it: only stationarity sees it (A^T y)
    res = residuals([block], Z_UPPER, y)
    assert res.primal[0] == pytest.approx(0, abs=1e-15)
    assert res.complementarity[0] == pytest.approx(0, abs=1e-15)
    assert res.dual[0] == pytest.approx(3.0)  # omega: +3 and dt: -3
    block = dict(UPPER, var_mask=[True, True, True, False])
    z = Z_UPPER + [0, 0, 0, 5.0]  # dt off its optimum 0 (stationarity 5) but inactive; row 1 still sees it
    res = residuals([block], z, Y_UPPER)
    assert res.dual[0] == pytest.approx(0, abs=1e-15)
    assert res.primal[0] == pytest.approx(0, abs=1e-15)  # w - dt = -5 <= 3


def test_non_finite_points_fail_only_their_block():
    for bad_z, bad_y in ((True, False), (False, True)):
        z = np.array([Z_UPPER, Z_LOWER])
        y = np.array([Y_UPPER, Y_LOWER])
        (z if bad_z else y)[1, 2] = math.nan
        res = residuals([UPPER, LOWER], z, y)
        assert np.isnan([res.primal[1], res.dual[1], res.complementarity[1]]).all()
        assert res.passed(KKTTolerances()).tolist() == [True, False]
        assert res.score(KKTTolerances())[0] < 1 and not res.score(KKTTolerances())[1] <= 1


def test_passed_is_inclusive_at_each_tolerance():
    tol = KKTTolerances(primal=1e-8, dual=1e-7, complementarity=1e-9)
    res = KKTResiduals(primal=np.array([1e-8, 1.01e-8, 0, 0, 0]), dual=np.array([1e-7, 0, 1.01e-7, 0, 0]),
                       complementarity=np.array([1e-9, 0, 0, 1.01e-9, math.nan]))
    assert res.passed(tol).tolist() == [True, False, False, False, False]


def test_score_is_the_worst_residual_over_its_tolerance():
    tol = KKTTolerances(primal=1e-8, dual=1e-7, complementarity=1e-9)
    res = KKTResiduals(primal=np.array([3e-8, 1e-9, 0.0]), dual=np.array([1e-7, 4e-7, 0.0]),
                       complementarity=np.array([2e-9, 1e-9, 5e-9]))
    assert res.score(tol) == pytest.approx([3.0, 4.0, 5.0])
    assert (res.score(tol) <= 1).tolist() == res.passed(tol).tolist()


def test_updated_replaces_the_indexed_entries_only():
    a = KKTResiduals(primal=np.array([1.0, 2.0, 3.0]), dual=np.array([4.0, 5.0, 6.0]),
                     complementarity=np.array([7.0, 8.0, 9.0]))
    b = KKTResiduals(primal=np.array([-1.0, -3.0]), dual=np.array([-4.0, -6.0]), complementarity=np.array([-7.0, -9.0]))
    c = a.updated(np.array([0, 2]), b)
    assert c.primal.tolist() == [-1.0, 2.0, -3.0]
    assert c.dual.tolist() == [-4.0, 5.0, -6.0]
    assert c.complementarity.tolist() == [-7.0, 8.0, -9.0]
    assert a.primal.tolist() == [1.0, 2.0, 3.0]  # not modified in place


# Block INFEASIBLE: 2 v >= 1 (row 0, no upper bound) and v <= 0 (row 2).  dy = (-1, 0, 2, 0):
# A^T dy = 2 (-1) + 1 (2) = 0 on v, and u^T dy+ - l^T dy- = 0 * 2 - 1 * 1 = -1 < 0.
INFEASIBLE = dict(A=[[2.0, 0, 0, 0], [0, 1.0, 0, -1.0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]],
                  l=[1.0, -INF, -1.0, -1.0], u=[INF, INF, 0.0, 1.0])
DY = np.array([-1.0, 0.0, 2.0, 0.0])


def test_farkas_accepts_a_certificate_at_any_scale_in_any_block():
    b = batch([UPPER, INFEASIBLE])
    assert farkas_certificate_ok(b, 1, DY)
    assert farkas_certificate_ok(b, 1, 1e3 * DY)
    assert farkas_certificate_ok(b, 1, 1e-4 * DY)
    assert not farkas_certificate_ok(b, 0, DY)  # block 0 is feasible: A^T dy != 0 there


def test_farkas_rejects_non_certificates():
    b = batch([INFEASIBLE])
    assert not farkas_certificate_ok(b, 0, np.zeros(4))
    assert not farkas_certificate_ok(b, 0, [math.nan, 0, 2, 0])
    assert not farkas_certificate_ok(b, 0, [math.inf, 0, 2, 0])
    assert not farkas_certificate_ok(b, 0, [-1.0, 0, 1.0, 0])  # A^T dy = -1 on v
    assert not farkas_certificate_ok(b, 0, [1.0, 0, -2.0, 0])  # points at row 0's infinite upper bound
    assert not farkas_certificate_ok(b, 0, [-1.0, 0.5, 2.0, 0])  # row 1 has no finite bound at all
    feasible = batch([dict(INFEASIBLE, u=[INF, INF, 1.0, 1.0])])  # v <= 1: support 1 * 1 - 1 * 0.5 > 0
    assert not farkas_certificate_ok(feasible, 0, DY)
    assert not farkas_certificate_ok(batch([dict(INFEASIBLE, u=[INF, INF, 0.5, 1.0])]), 0, DY)  # support 0


def test_farkas_ignores_inactive_rows():
    b = batch([dict(INFEASIBLE, row_mask=[True, False, True, True])])
    assert farkas_certificate_ok(b, 0, DY + [0, 5.0, 0, 0])  # row 1 is masked out
    assert not farkas_certificate_ok(batch([INFEASIBLE]), 0, DY + [0, 5.0, 0, 0])


def test_farkas_tolerances_are_relative_to_the_largest_coefficient():
    b = batch([INFEASIBLE])
    # dy = (-1, 0, 2 + d, 0) scaled by 1 / (2 + d): A^T dy = d / (2 + d) on v, against 1e-6 * max|A| = 2e-6
    assert farkas_certificate_ok(b, 0, [-1.0, 0, 2.0 + 3e-6, 0])
    assert not farkas_certificate_ok(b, 0, [-1.0, 0, 2.0 + 5e-6, 0])
    assert farkas_certificate_ok(b, 0, [-1.0, 0, 2.0 + 5e-6, 0], tol=1e-5)
    # a tiny component toward an infinite bound is within the tolerance
    assert farkas_certificate_ok(b, 0, [-1.0, 1e-7, 2.0, 0])
    # support -1e-6 (relative): u = 0.5 - 0.5e-6... accepted only when below -tol
    edge = batch([dict(INFEASIBLE, u=[INF, INF, 0.5 - 2e-6, 1.0])])  # support (0.5 - 2e-6) - 0.5 = -2e-6
    assert farkas_certificate_ok(edge, 0, DY)
    assert not farkas_certificate_ok(edge, 0, DY, tol=3e-6)


def test_farkas_rejects_a_certificate_that_points_at_one_infinite_bound():
    # rows 1 (w - dt >= 0, dt inactive) and 3 (w >= -1, no upper bound) cancel on w with dy1 = -1,
    # dy3 = +1: A^T dy = 0 and the support is still -1/2, but dy3 > 0 points at u3 = +inf
    block = dict(INFEASIBLE, l=[1.0, 0.0, -1.0, -1.0], u=[INF, 5.0, 0.0, INF], var_mask=[True, True, True, False])
    b = batch([block])
    assert farkas_certificate_ok(b, 0, [-1.0, -1.0, 2.0, 0.0]) is False
    assert farkas_certificate_ok(b, 0, DY) is True


def test_farkas_is_exact_at_its_tolerances():
    tol = 2.0**-20  # binary, so that the residuals below hit it exactly
    b = batch([INFEASIBLE])
    # a component toward either of row 1's infinite bounds of exactly tol (after scaling by 2) is allowed
    for sign in (1.0, -1.0):
        assert farkas_certificate_ok(b, 0, DY + [0, sign * 2 * tol, 0, 0], tol=tol)
        assert not farkas_certificate_ok(b, 0, DY + [0, sign * 4 * tol, 0, 0], tol=tol)
    # A^T dy = 2 tol = tol * max|A| on omega (row 3, finite bounds): accepted, inclusive
    assert farkas_certificate_ok(b, 0, DY + [0, 0, 0, 4 * tol], tol=tol)
    assert not farkas_certificate_ok(b, 0, DY + [0, 0, 0, 5 * tol], tol=tol)
    # support exactly -tol is not a certificate (strict), just below it is
    assert not farkas_certificate_ok(batch([dict(INFEASIBLE, u=[INF, INF, 0.5 - tol, 1.0])]), 0, DY, tol=tol)
    assert farkas_certificate_ok(batch([dict(INFEASIBLE, u=[INF, INF, 0.5 - 2 * tol, 1.0])]), 0, DY, tol=tol)


def test_farkas_tolerance_on_a_tiny_component_toward_an_infinite_bound():
    # support -1.5e-6 (u2 = 0.5 - 1.5e-6): a 1e-6 component toward row 1's infinite bounds adds nothing
    b = batch([dict(INFEASIBLE, u=[INF, INF, 0.5 - 1.5e-6, 1.0])])
    assert farkas_certificate_ok(b, 0, DY + [0, 2e-6, 0, 0])
    # support -0.5e-6: not a certificate, whichever way the tiny component points
    b = batch([dict(INFEASIBLE, u=[INF, INF, 0.5 - 0.5e-6, 1.0])])
    assert not farkas_certificate_ok(b, 0, DY + [0, -2e-6, 0, 0])
    assert not farkas_certificate_ok(b, 0, DY + [0, 2e-6, 0, 0])


def test_farkas_scale_of_the_stationarity_tolerance_is_at_least_one():
    # all coefficients 1 (v >= 0.5 and v <= 0): A^T dy = d / (1 + d) on v for dy = (-1, 0, 1 + d, 0)
    unit = dict(INFEASIBLE, A=[[1.0, 0, 0, 0], [0, 1.0, 0, -1.0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]],
                l=[0.5, -INF, -1.0, -1.0])
    b = batch([unit])
    assert farkas_certificate_ok(b, 0, [-1.0, 0, 1.0 + 0.5e-6, 0])
    assert not farkas_certificate_ok(b, 0, [-1.0, 0, 1.0 + 1.5e-6, 0])
    # small coefficients do not tighten it: A / 4 with the same dy, A^T dy = d / 4 / (1 + d)
    quarter = dict(unit, A=(np.array(unit["A"]) / 4).tolist(), l=[0.125, -INF, -1.0, -1.0])
    assert farkas_certificate_ok(batch([quarter]), 0, [-1.0, 0, 1.0 + 3e-6, 0])


def test_farkas_is_scale_free_for_tiny_certificates():
    b = batch([INFEASIBLE])
    assert farkas_certificate_ok(b, 0, 1e-7 * DY)  # support -1e-7 before scaling, -1/2 after


def test_row_violations_are_scaled_by_the_row_norm_below_one_and_not_for_an_empty_row():
    # row 0 of UPPER halved: v - dp <= 1 with coefficients 1/2 (0.5 v - 0.5 dp <= 0.5); z violates it by
    # 2 eps in v - dp, i.e. eps in 0.5 v - 0.5 dp, which is 2 eps in units of z
    eps = 1e-3
    half = dict(UPPER, A=[[0.5, 0, -0.5, 0], [0, 1.0, 0, -1.0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]], u=[0.5, 3.0, 1.5, 1.0])
    assert residuals([half], Z_UPPER + [2 * eps, 0, 0, 0], 2 * Y_UPPER).primal[0] == pytest.approx(2 * eps, rel=1e-9)
    # a row with no coefficient and bounds 0.25 <= 0 z <= 1: violated by 0.25 whatever z is
    empty = dict(UPPER, A=[[2.0, 0, -2.0, 0], [0, 0.0, 0, 0.0], [1.0, 0, 0, 0], [0, 1.0, 0, 0]],
                 l=[-INF, 0.25, -1.0, -1.0], u=[2.0, 1.0, 1.5, 1.0])
    assert residuals([empty], Z_UPPER, Y_UPPER).primal[0] == pytest.approx(0.25)


def test_held_zero_rows_keep_the_lower_slack_too():
    y = Y_UPPER + [0, 0, 0, -0.25]
    held = np.zeros((1, 4), int)
    assert residuals([UPPER], Z_UPPER, y, held=held).complementarity[0] == pytest.approx(0.25)
    held[0, 3] = 1
    assert residuals([UPPER], Z_UPPER, y, held=held).complementarity[0] == pytest.approx(0.25)


def test_an_infinite_point_fails_without_a_warning():
    z = np.array([Z_UPPER, Z_LOWER])
    z[0, 0] = -math.inf  # v: A z of row 0 (no lower bound) is -inf, and l - A z = -inf + inf
    res = residuals([UPPER, LOWER], z, [Y_UPPER, Y_LOWER])  # RuntimeWarnings from reference are errors
    assert np.isnan([res.primal[0], res.dual[0], res.complementarity[0]]).all()
    assert res.passed(KKTTolerances()).tolist() == [False, True]
