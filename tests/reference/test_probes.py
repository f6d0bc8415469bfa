"""Readings of ||p_dot_i|_p|| (reference.probes): the rollout and the
free-space measure, with hand-derived values; the free-space tests go
through the DecisionLog."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from reference.decisions import DecisionKind, DecisionLog
from reference.probes import free_space_speed, rollout_speed
from reference.qp.build import local_problems

from .qp_cases import free_path

WALL = (reference.Box((0.6, -0.5), (1.0, 0.5)),)   # its face 0.6 m ahead of the origin
D_M, V_MAX = 0.1, 0.3
PARAMS = reference.Params(safety_distance=D_M, v_max=V_MAX)
FINE = reference.Params(safety_distance=0.125, v_max=V_MAX)


def test_free_space_is_the_share_of_the_segment_clear_of_the_wall():
    """Toward (1, 0): a sample at x keeps 0.6 - x from the wall, so it is clear
    while 0.6 - x >= d_m, up to x = 0.5 -- half the segment: 0.15 m/s."""
    assert free_space_speed(0, 0, np.zeros(2), np.array([1.0, 0.0]), WALL, np.empty((0, 2)), PARAMS) == \
        pytest.approx(0.15, abs=1e-12)
    # away from the wall: clear all the way
    assert free_space_speed(0, 0, np.zeros(2), np.array([-1.0, 0.0]), WALL, np.empty((0, 2)), PARAMS) == V_MAX
    assert free_space_speed(0, 0, np.zeros(2), np.zeros(2), WALL, np.empty((0, 2)), PARAMS) == 0.0


def test_free_space_counts_neighbours_at_two_d_m():
    """A neighbour at (0.5, 0): samples within 2 d_m = 0.2 of it are blocked,
    from x = 0.3 on: 0.3 of the unit segment, 0.09 m/s."""
    speed = free_space_speed(0, 0, np.zeros(2), np.array([1.0, 0.0]), (), np.array([[0.5, 0.0]]), PARAMS)
    assert speed == pytest.approx(0.09, abs=1e-12)


def test_the_blocking_sample_is_a_decision_of_the_log():
    """A disc of radius 0.25 at (0.5, 0.375) touches the d_m = 0.125 margin of
    the segment (0, 0) -> (1, 0) at x = 0.5 only (0.375 - 0.25 = d_m, exact in
    binary).  Samples every d_m / 2: 16 of them, x = 0.5 is sample 7, a
    near-tie taken as clear -- nothing else blocks, v_max.  Forced blocked,
    the free share ends at the last clear sample, x = 7/16: 0.3 * 0.4375."""
    touching = (reference.Circle((0.5, 0.375), 0.25),)
    goal, none = np.array([1.0, 0.0]), np.empty((0, 2))
    log = DecisionLog()
    assert free_space_speed(4, 2, np.zeros(2), goal, touching, none, FINE, log) == V_MAX
    (tie,) = log.near_ties
    assert (tie.kind, tie.subject, tie.test, tie.chosen, tie.alternatives, tie.margin) == \
        (DecisionKind.TEMP_GOAL, (4, 2, 7), "free_space", True, (False,), 0.0)
    forced = DecisionLog(forced={tie.key: False})
    assert free_space_speed(4, 2, np.zeros(2), goal, touching, none, FINE, forced) == 0.3 * 0.4375


def test_rollout_of_a_constant_input_is_the_chord_of_its_arc():
    """u = (0.2, 1) held for K = 5 periods of 0.1 s: an arc of radius 0.2 m
    and angle 0.5 rad, chord 2 (0.2) sin(0.25); u = (0.2, 0): 0.2 m/s."""
    problem = free_path()
    seen = []

    def solve(u):
        def f(p):
            seen.append((p.pose.copy(), p.u_prev.copy()))
            return np.array(u)
        return f

    chord = 2 * 0.2 * math.sin(0.25)
    assert rollout_speed(problem, solve([0.2, 1.0]), (), 5, 0.1) == pytest.approx(chord / 0.5, rel=1e-12)
    assert len(seen) == 5 and np.allclose(seen[1][1], [0.2, 1.0])      # u_prev follows the rollout
    assert seen[1][0][2] == pytest.approx(problem.pose[2] + 0.1)        # and so does the pose
    assert rollout_speed(problem, solve([0.2, 0.0]), (), 3, 0.1) == pytest.approx(0.2, rel=1e-12)
    with pytest.raises(ValueError, match="probe_steps"):
        rollout_speed(problem, solve([0.2, 0.0]), (), 0, 0.1)


def test_rollout_follows_the_obstacle_geometry():
    """The agent drives +x at 0.1 m/s toward the wall: after one period the
    closest point stays (0.6, 0), the distance shrinks by 0.01 m."""
    scenario = reference.Scenario("wall", reference.Params(),
                                  (reference.Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0),), WALL)
    (problem,) = local_problems(scenario, scenario.starts, np.zeros((1, 2)), np.zeros((1, 2)), scenario.goals)
    distances = []

    def solve(p):
        distances.append(float(np.linalg.norm(p.obstacle_points[0] - p.pose[:2])))
        return np.array([0.1, 0.0])

    rollout_speed(problem, solve, scenario.obstacles, 3, 0.1)
    assert distances == pytest.approx([0.6, 0.59, 0.58], abs=1e-12)


def test_the_controller_probes_free_space_through_its_log():
    scenario = reference.Scenario("wall", reference.Params(),
                                  (reference.Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0),), WALL)
    controller = reference.make_controller("hierarchical", scenario, probe_rule="free_space")
    base = local_problems(scenario, scenario.starts, np.zeros((1, 2)), np.zeros((1, 2)), scenario.goals)
    log = DecisionLog()
    probe = controller._probe(base, log)
    assert probe(0, np.array([1.0, 0.0])) == pytest.approx(0.15, abs=1e-12)
    assert probe(0, np.array([1.0, 0.0])) == pytest.approx(0.15, abs=1e-12)
    assert sorted(r.subject for r in log.near_ties) == [(0, 0, 9), (0, 1, 9)]   # one probe count per call
    # (sample 9 at x = 0.5: the wall's margin, 0.6 - 0.5 - d_m, is zero up to rounding)
