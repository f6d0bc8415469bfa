"""The probes of ``continuity`` after the first screen: a solve failing inside a bisection, the threshold over the
final width on a sloped map, a change exactly at the threshold after bisection (goal or not), every jump at a goal
counted, single-precision solver output, solutions without a status, and the strict complementarity of each side
read from that side's problem.

Agents rest at binary positions (4, 3) and (5, 3); probes run at step 2 (t = 0.2 s) with the radius 2^-10 and the
resolution 2^-30, so that twenty halvings end on the planted steps exactly.
"""

from __future__ import annotations

import warnings
from types import SimpleNamespace

import numpy as np
import pytest

from falsify.continuity_qp import continuity
from properties import Options, Semantics, Status
from reference.qp import LocalSolution, SolveStatus

from .builders import scenario, still, trace

START = np.array([[4.0, 3.0, 0.0], [5.0, 3.0, 0.0]])
BINARY = dict(continuity_radius=2.0**-10, continuity_resolution=2.0**-30, continuity_random_directions=0)


def resting(goals=((9.0, 3.0), (9.0, 4.0))):
    return trace(scenario(START, goals=goals), still(3, 2))


def by_offset(v_of, **solution):
    """A solver with u = (v_of(agent, dx, dy, dtheta), 0), the offsets taken from the agent's resting pose."""

    def solve(problem):
        d = problem.pose - START[problem.agent]
        return LocalSolution(u=np.array([v_of(problem.agent, *d), 0.0]), status=SolveStatus.OPTIMAL, **solution)

    return solve


def test_a_solve_failing_inside_a_bisection_drops_that_direction_only():
    """Agent 0 jumps by 0.25 at dx = 2^-12 and its first midpoint (dx = 2^-11) fails: its other five directions and
    all six of agent 1 still count; solves: 2 x (1 + 6 + 6) + 1 midpoint."""
    plain = by_offset(lambda i, dx, dy, dth: 0.5 + 0.25 * (i == 0 and dx >= 2.0**-12))

    def solve(problem):
        d = problem.pose - START[problem.agent]
        if problem.agent == 0 and d.tolist() == [2.0**-11, 0.0, 0.0]:
            return LocalSolution(u=np.zeros(2), status=SolveStatus.ERROR)
        return plain(problem)

    v = continuity(solve).check(resting(), Options(continuity_points=((2, 0), (2, 1)), **BINARY))
    assert v.status is Status.HOLDS and v.margin == 1.0 and v.count == 0
    assert dict(v.details) == {"points": 2, "solves": 27, "failed_solves": 1, "base_failures": 0,
                               "max_reproduction_error": 0.5, "probes": 11, "jumps": 0}
    assert v.message == "no jump in 11 probes at 2 (step, agent) points (largest change/threshold 0)"


def test_a_jump_on_a_sloped_map_is_judged_against_the_slope_over_the_final_width():
    """u_v = 0.5 + 0.25 (dx + dy + dtheta) + 2^-5 [dx >= 3 2^-12]: every slope 0.25, so L = 0.25; the +x screen
    (2^-12 + 2^-5 > 100 L 2^-10 = 0.0244) bisects to [3 2^-12 - 2^-30, 3 2^-12], where the change 2^-5 + 2^-32
    is far above max(1e-3, 100 L 2^-30) = 1e-3: ratio 31.25 + 2^-32 / 1e-3."""
    p = 3 * 2.0**-12
    solve = by_offset(lambda i, dx, dy, dth: 0.5 + 0.25 * (dx + dy + dth) + 2.0**-5 * (dx >= p))
    v = continuity(solve).check(resting(), Options(continuity_points=((2, 0),), **BINARY))
    change = 2.0**-5 + 2.0**-32
    assert v.status is Status.VIOLATED and v.count == 1 and v.details["jumps"] == 1 and v.details["probes"] == 6
    assert v.margin == pytest.approx(1 - change / 1e-3, rel=1e-12)
    jump = dict(v.details["first_jump"])
    assert jump.pop("change") == pytest.approx(change, abs=1e-15)
    assert jump == {"direction": [1.0, 0.0, 0.0], "offset": p - 2.0**-30, "width": 2.0**-30,
                    "strict_complementarity": [None, None]}
    w = v.witness
    assert (w.step, w.t, w.agents, w.semantics) == (2, 0.2, (0,), Semantics.SAMPLE)


def _at_the_threshold(goals=((9.0, 3.0), (9.0, 4.0))):
    """u = (0.5 + 2^-10 [dx >= 2^-12], 2^-11 [dx >= 3 2^-12]) with continuity_jump = 2^-10 and no slope: the +x
    screen (|(2^-10, 2^-11)| > 2^-10) bisects; the first half holds the larger change (2^-10 >= 2^-11), and the
    bracket closes on [2^-12 - 2^-30, 2^-12] with a change of exactly 2^-10, the threshold."""

    def solve(problem):
        dx = problem.pose[0] - START[problem.agent, 0]
        u = np.array([0.5 + 2.0**-10 * (dx >= 2.0**-12), 2.0**-11 * (dx >= 3 * 2.0**-12)])
        return LocalSolution(u=u, status=SolveStatus.OPTIMAL, info={"strict_complementarity": True})

    return continuity(solve).check(resting(goals), Options(continuity_points=((2, 0),), continuity_jump=2.0**-10,
                                                           **BINARY))


def test_a_change_exactly_at_the_threshold_after_bisection_is_not_a_jump():
    v = _at_the_threshold()
    assert v.status is Status.HOLDS and v.margin == 0.0 and v.details["jumps"] == 0
    assert v.message == "no jump in 6 probes at 1 (step, agent) points (largest change/threshold 1)"
    assert v.witness.value == 2.0**-10 and v.witness.step == 2
    assert v.witness.note == ("u changes by 0.0009766 over 9.31e-10 along direction (1, 0, 0) at offset 0.0002441 "
                              "(threshold 0.000977); strict complementarity on the two sides: unknown, unknown")


def test_a_change_at_the_threshold_through_the_goal_is_no_excluded_jump():
    """The same bracket with agent 0's goal at its upper end: not a jump, so nothing to exclude -- the probe counts."""
    v = _at_the_threshold(goals=((4.0 + 2.0**-12, 3.0), (9.0, 4.0)))
    assert v.status is Status.HOLDS and v.margin == 0.0
    assert "jumps_at_goal" not in v.details and "jumps_at_neighbour_change" not in v.details
    assert v.message == "no jump in 6 probes at 1 (step, agent) points (largest change/threshold 1)"


def test_every_jump_at_a_goal_is_counted_and_the_other_directions_are_still_probed():
    """Both agents' goals 2^-12 ahead along +x and u jumping by 0.25 there: one excluded bracket per point (offset
    2^-12 - 2^-30, width 2^-30); the five other directions of each point see no change."""
    goals = ((4.0 + 2.0**-12, 3.0), (5.0 + 2.0**-12, 3.0))

    def solve(problem):
        return LocalSolution(u=np.array([0.5 + 0.25 * (problem.pose[0] >= problem.goal[0]), 0.0]),
                             status=SolveStatus.OPTIMAL)

    v = continuity(solve).check(resting(goals), Options(continuity_points=((2, 0), (2, 1)), **BINARY))
    assert v.status is Status.HOLDS and v.margin == 1.0
    assert v.details["jumps_at_goal"] == 2 and v.details["probes"] == 12 and v.details["jumps"] == 0
    assert v.message == ("no jump in 12 probes at 2 (step, agent) points (largest change/threshold 0); 2 on lines "
                         "through the agent's goal -- outside Theorem 1's claim")
    w = v.witness
    assert (w.step, w.agents, w.value) == (2, (0,), 0.25)
    assert w.note == ("u changes by 0.25 over 9.31e-10 along direction (1, 0, 0) at offset 0.0002441 "
                      "(threshold inf); strict complementarity on the two sides: unknown, unknown")


def test_single_precision_controls_are_compared_in_double_precision():
    """u_v = float32(0.1), then float32(0.3) from dx = 2^-12: the change is their exact difference in double,
    0.30000001192092896 - 0.10000000149011612."""

    def solve(problem):
        dx = problem.pose[0] - START[problem.agent, 0]
        v = np.float32(0.3) if dx >= 2.0**-12 else np.float32(0.1)
        return LocalSolution(u=np.array([v, 0.0], dtype=np.float32), status=SolveStatus.OPTIMAL)

    v = continuity(solve).check(resting(), Options(continuity_points=((2, 0),), **BINARY))
    change = float(np.float32(0.3)) - float(np.float32(0.1))
    assert v.status is Status.VIOLATED and v.witness.value == change and v.details["first_jump"]["change"] == change
    assert v.details["max_reproduction_error"] == float(np.float32(0.1))


def test_a_solution_without_an_ok_status_counts_as_solved():
    """Only a status whose ``ok`` is False marks a failed solve: no status, or a status without ``ok``, is a solution."""
    for extra in ({}, {"status": "optimal"}):
        def solve(problem, extra=extra):
            return SimpleNamespace(u=np.array([0.5, 0.0]), **extra)

        v = continuity(solve).check(resting(), Options(continuity_points=((2, 1),), **BINARY))
        assert v.status is Status.HOLDS and v.margin == 1.0
        assert (v.details["solves"], v.details["failed_solves"], v.details["probes"]) == (13, 0, 6)


def test_without_any_slope_no_median_of_nothing_is_taken():
    """Every slope probe (2^-30 away) fails: L is 0 outright, with no warning about an empty median."""

    def solve(problem):
        d = np.abs(problem.pose - START[problem.agent]).max()
        if 0 < d < 2.0**-20:
            return LocalSolution(u=np.zeros(2), status=SolveStatus.ERROR)
        return LocalSolution(u=np.array([0.5, 0.0]), status=SolveStatus.OPTIMAL)

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        v = continuity(solve).check(resting(), Options(continuity_points=((2, 0),), **BINARY))
    assert v.status is Status.HOLDS and v.details["failed_solves"] == 6 and v.details["probes"] == 6


def _jump_with_duals(rows):
    """u_v jumps by 0.25 at dx = 2^-12; z = (x) on the row z >= x, active on both sides; the dual is -1 before the
    jump (strict) and 0 after it (weak)."""

    def solve(problem):
        jumped = problem.pose[0] - START[problem.agent, 0] >= 2.0**-12
        return LocalSolution(u=np.array([0.75 if jumped else 0.5, 0.0]), status=SolveStatus.OPTIMAL,
                             z=np.array([problem.pose[0]]), duals=np.array([0.0 if jumped else -1.0]))

    return continuity(solve, rows=rows).check(resting(), Options(continuity_points=((2, 0),), **BINARY))


def test_each_side_of_a_jump_is_judged_on_its_own_problems_rows():
    def rows(problem):
        return np.array([[1.0]]), np.array([problem.pose[0]]), np.array([np.inf])

    v = _jump_with_duals(rows)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.details["first_jump"]["strict_complementarity"] == [True, False]
    assert v.details["jumps_with_strict_complementarity"] == 0
    assert v.message == ("1 jumps of the QP solution map found; first at step 2, agent 0: u changes by 0.25 "
                         "over 9.31e-10")
    assert v.witness.note.endswith("(threshold 0.001); strict complementarity on the two sides: holds, fails")


def test_a_jump_without_rows_says_strict_complementarity_is_unknown():
    v = _jump_with_duals(lambda problem: None)
    assert v.details["first_jump"]["strict_complementarity"] == [None, None]
    assert v.message == ("1 jumps of the QP solution map found; first at step 2, agent 0: u changes by 0.25 "
                         "over 9.31e-10 (strict complementarity unknown)")
