import math

import numpy as np
import pytest

from properties import Options, Semantics, Status, check_no_deadlock, check_no_livelock, mean_speeds

from .builders import scenario, trace


def pair(goals=((5, 0), (5, 1))):
    return scenario([(0, 0, 0), (0, 1, 0)], goals=goals)


def speeds_trace(v0, v1, goals=((5, 0), (5, 1))):
    """Two agents with the given speed profiles (K,), driving straight along x."""
    u = np.zeros((len(v0), 2, 2))
    u[:, 0, 0], u[:, 1, 0] = v0, v1
    return trace(pair(goals), u)


def test_stop_away_from_the_goals_is_a_deadlock():
    v0 = np.r_[np.full(20, 0.2), np.zeros(60), np.full(20, 0.2)]
    v = check_no_deadlock(speeds_trace(v0, v0))
    assert v.status is Status.VIOLATED
    assert v.margin == pytest.approx(-1e-3)  # peak mean speed 0 in the window
    assert v.witness.step == 20 and v.witness.semantics is Semantics.WINDOW and v.witness.agents == (0, 1)
    assert v.details["first_deadlock_steps"] == [20, 79] and v.details["window_steps"] == 50


def test_crawling_just_above_the_threshold_is_no_deadlock():
    v0 = np.r_[np.full(20, 0.2), np.full(60, 0.0011)]
    v = check_no_deadlock(speeds_trace(v0, v0))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(1e-4)


def test_one_agent_moving_keeps_the_mean_above_the_threshold():
    v = check_no_deadlock(speeds_trace(np.zeros(60), np.full(60, 0.0021)))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(0.00105 - 1e-3)


def test_a_finished_team_is_not_deadlocked():
    v = check_no_deadlock(speeds_trace(np.zeros(80), np.zeros(80), goals=((0, 0), (0, 1))))
    assert v.status is Status.HOLDS and v.margin == math.inf


def test_short_trace_is_not_applicable_and_the_window_is_an_option():
    tr = speeds_trace(np.zeros(30), np.zeros(30))
    assert check_no_deadlock(tr).status is Status.NOT_APPLICABLE
    v = check_no_deadlock(tr, Options(deadlock_window=2.0))
    assert v.status is Status.VIOLATED and v.details["window_steps"] == 20


def test_speed_from_poses_sees_a_spinning_agent_as_stopped():
    u = np.zeros((60, 2, 2))
    u[:, 0] = (0.2, 2 * math.pi / 0.1)  # a full turn per period: the chord is zero
    tr = trace(pair(), u)
    assert mean_speeds(tr, "controls") == pytest.approx(np.full(60, 0.1))
    assert np.allclose(mean_speeds(tr, "poses"), 0.0, atol=1e-12)
    assert check_no_deadlock(tr).status is Status.HOLDS
    assert check_no_deadlock(tr, Options(speed_source="poses")).status is Status.VIOLATED


def test_circling_without_progress_is_a_livelock():
    # both agents circle with period 10 s (radius 0.3 / (2 pi / 10)): back where they were after 30 s
    omega = 2 * math.pi / 10.0
    u = np.zeros((400, 2, 2))
    u[:, :, 0], u[:, :, 1] = 0.1, omega
    v = check_no_livelock(trace(pair(), u))
    assert v.status is Status.VIOLATED
    assert v.margin == pytest.approx(-0.05, abs=1e-9)
    assert v.witness.semantics is Semantics.WINDOW and v.witness.step == 0
    assert v.witness.value == pytest.approx(0.0, abs=1e-9)  # no progress over exactly three turns


def test_driving_to_the_goal_is_no_livelock():
    u = np.zeros((400, 2, 2))
    u[:, :, 0] = 0.01  # 0.3 m in 30 s toward goals 5 m ahead, mean speed 0.01 < u_min: not "moving"
    assert check_no_livelock(trace(pair(), u)).margin == math.inf
    u[:, :, 0] = 0.03  # moving (>= u_min = 0.02) and progressing 0.9 m per window
    v = check_no_livelock(trace(pair(), u))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(0.9 - 0.05, abs=1e-9)
