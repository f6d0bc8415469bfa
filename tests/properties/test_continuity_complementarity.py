"""Strict complementary slackness and the goal exclusion, on hand-made rows and points: the rows read from the
problem itself, single-precision solver output compared in double precision, a diverged solution decided
without a floating-point warning, and the goal tolerance of the exclusion taken inclusively."""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np

from properties import strict_complementarity
from properties.continuity import _excluded_jump, _through_goal

# rows: z0 <= 1 (active at z0 = 1), z1 >= 2 (active at z1 = 2), z0 + z1 <= 10 (slack 7)
ROWS = (np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([-np.inf, 2.0, -np.inf]), np.array([1.0, np.inf, 10.0]))


def _solution(z, y):
    return SimpleNamespace(z=z, duals=y)


def test_the_rows_are_those_of_the_problem_asked_about():
    """rows(problem) gets the problem: here a bound v <= v_max read from it, active at z = v_max with a zero dual."""
    def rows(problem):
        return np.array([[1.0]]), np.array([-np.inf]), np.array([problem.v_max])

    assert strict_complementarity(SimpleNamespace(v_max=0.25), _solution(np.array([0.25]), np.array([0.0])), rows) \
        == (False, (0,))
    assert strict_complementarity(SimpleNamespace(v_max=0.5), _solution(np.array([0.25]), np.array([0.0])), rows) \
        == (True, ())


def test_single_precision_duals_are_compared_with_the_threshold_in_double_precision():
    """dual_tol (1 + max|y|) = 2 (2^-20 + 0.75 2^-43) = 2^-19 + 0.75 2^-42; row 1's |y| = 2^-19 + 2^-42 (a float32)
    is above it -- though the threshold rounded to float32 would be 2^-19 + 2^-42 itself."""
    y = np.array([1.0, -(2.0**-19 + 2.0**-42), 0.0], dtype=np.float32)
    got = strict_complementarity(None, _solution(np.array([1.0, 2.0]), y), lambda p: ROWS,
                                 dual_tol=2.0**-20 + 0.75 * 2.0**-43)
    assert got == (True, ())


def test_single_precision_z_is_multiplied_by_the_rows_in_double_precision():
    """A = 3 and z = float32(0.1) = 0.100000001490116...: A z = 0.300000004470348... exactly in double, the lower
    bound; in single precision it would round to 0.300000011920929 (7.45e-9 of slack, inactive at 2^-40)."""
    rows = (np.array([[3.0]], dtype=np.float32), np.array([3 * float(np.float32(0.1))]), np.array([np.inf]))
    got = strict_complementarity(None, _solution(np.array([0.1], dtype=np.float32), np.array([0.0])),
                                 lambda p: rows, active_tol=2.0**-40)
    assert got == (False, (0,))


def test_a_diverged_z_is_decided_without_a_floating_point_warning():
    """z = -inf on the row z <= 1 (no lower bound): infinitely slack, not active -- and -inf - (-inf), the absent
    lower side, raises no warning."""
    rows = (np.array([[1.0]]), np.array([-np.inf]), np.array([1.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = strict_complementarity(None, _solution(np.array([-np.inf]), np.array([0.0])), lambda p: rows)
    assert got == (True, ())


def _at(x, y, goal):
    return SimpleNamespace(pose=np.array([x, y, 0.0]), goal=np.asarray(goal, float))


def test_a_goal_exactly_at_the_width_plus_the_rounding_tolerance_is_on_the_segment():
    """Segment (3, 4)-(7, 4), goal (5, 4.5): 0.5 m from the segment, exactly width + 1e-12 for width 0.5 - 1e-12."""
    width = 0.5 - 1e-12
    assert width + 1e-12 == 0.5
    assert _through_goal(_at(3.0, 4.0, (5.0, 4.5)), _at(7.0, 4.0, (5.0, 4.5)), width)
    assert not _through_goal(_at(3.0, 4.0, (5.0, 4.5)), _at(7.0, 4.0, (5.0, 4.5)), 0.5 - 2e-12)


def test_sides_that_describe_only_some_of_their_sets_are_not_compared():
    """Both sides name their neighbours (different ones) but neither its obstacles nor its connected count: the sets
    are compared only when all three are described on both sides."""
    pa = SimpleNamespace(pose=np.array([4.0, 3.0, 0.0]), goal=np.array([9.0, 9.0]), neighbour_ids=np.array([1]))
    pb = SimpleNamespace(pose=np.array([4.0 + 2.0**-30, 3.0, 0.0]), goal=np.array([9.0, 9.0]),
                         neighbour_ids=np.array([], dtype=int))
    assert _excluded_jump(pa, pb, 2.0**-30) is None
    full = dict(obstacle_ids=np.array([], dtype=int), n_connected=0)
    assert _excluded_jump(SimpleNamespace(**vars(pa), **full), SimpleNamespace(**vars(pb), **full), 2.0**-30) \
        == "jumps_at_neighbour_change"


def test_a_row_without_bounds_is_never_active():
    """A heading row out of the barrier scope (A38) is written with both bounds infinite: its slack is infinite,
    so its zero multiplier does not break strict complementarity."""
    rows = (np.array([[1.0, 0.0], [0.0, 1.0]]), np.array([-np.inf, 0.0]), np.array([np.inf, 1.0]))
    assert strict_complementarity(None, _solution(np.array([0.3, 0.5]), np.array([0.0, 0.0])), lambda p: rows) \
        == (True, ())
    assert strict_complementarity(None, _solution(np.array([0.3, 1.0]), np.array([0.0, 0.0])), lambda p: rows) \
        == (False, (1,))
