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


# -- every field of the verdicts, away from the origin, dt = 0.5 s, exact boundaries ----------------
# Speeds 0.125 m/s for 0.5 s periods: every position is a binary fraction, every distance exact.

FAR = [(40.0, 10.0, 0.0), (40.0, 11.5, 0.0)]


def team(v, goals=((60.0, 10.0), (60.0, 11.5)), goals_over_time=None, u_omega=0.0):
    """Two agents heading +x from FAR with speed profile v (K,) (both the same), dt = 0.5 s."""
    v = np.asarray(v, float)
    u = np.zeros((len(v), 2, 2))
    u[:, :, 0] = v[:, None]
    u[:, :, 1] = u_omega
    s = scenario(FAR, goals=goals, dt=0.5)
    return trace(s, u, goals=goals_over_time)


def test_a_deadlock_reports_its_first_window_its_extent_and_every_field():
    # moving 6 periods, stopped 13 (periods 6..18), moving 6: windows of 10 periods, dead for j = 6..9
    v = np.r_[np.full(6, 0.125), np.zeros(13), np.full(6, 0.125)]
    d = check_no_deadlock(team(v))
    assert d.status is Status.VIOLATED and d.property_id == "no-deadlock" and d.units == "m/s"
    assert d.count == 4 and d.margin == -1e-3
    w = d.witness
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (6, 3.0, (0, 1), 0.0, Semantics.WINDOW)
    assert "stopped for 6.5 s" in w.note  # t_19 - t_6
    assert d.worst.step == 6 and d.worst.t == 3.0 and "steps 6..15" in d.worst.note
    assert d.details == {"window_steps": 10, "speed_threshold": 1e-3, "speed_source": "controls",
                         "min_mean_speed": 0.0, "deadlocked_windows": 4, "first_deadlock_steps": [6, 18]}
    assert "from step 6 (t=3 s) to step 18" in d.message and "2 agent(s)" in d.message


def test_a_deadlock_ends_where_the_team_moves_or_finishes():
    # the stop of periods 6..18 ends at step 16 when both agents are at their goals from sample 17 on
    goals = np.broadcast_to(np.array([[60.0, 10.0], [60.0, 11.5]]), (26, 2, 2)).copy()
    v = np.r_[np.full(6, 0.125), np.zeros(13), np.full(6, 0.125)]
    tr = team(v)
    goals[17:] = tr.poses[17:, :, :2]
    d = check_no_deadlock(team(v, goals_over_time=goals))
    assert d.details["first_deadlock_steps"] == [6, 15] and d.count == 1
    # a mean speed exactly at the threshold is not stopped: the stop ends at period 18 all the same
    d = check_no_deadlock(team(v), Options(deadlock_speed=0.125))
    assert d.details["first_deadlock_steps"] == [6, 18] and d.count == 4


def test_a_deadlock_window_needs_an_agent_away_at_every_sample():
    # stopped throughout; away at samples 0..11 only: windows j = 0, 1 (samples j..j+10) qualify
    v = np.zeros(20)
    goals = np.broadcast_to(np.array([[60.0, 10.0], [60.0, 11.5]]), (21, 2, 2)).copy()
    goals[12:] = np.array(FAR)[:, :2]
    d = check_no_deadlock(team(v, goals_over_time=goals))
    assert d.status is Status.VIOLATED and d.count == 2 and d.details["first_deadlock_steps"] == [0, 10]


def test_a_goal_exactly_at_the_tolerance_is_reached():
    goals = (FAR[0][0] + 0.375, FAR[0][1] + 0.5), (FAR[1][0] - 0.375, FAR[1][1] - 0.5)  # 0.625 m away
    d = check_no_deadlock(team(np.zeros(20), goals=goals), Options(goal_tolerance=0.625))
    assert d.status is Status.HOLDS and d.margin == math.inf and d.units == "m/s" and d.property_id == "no-deadlock"
    assert d.details == {"window_steps": 10, "speed_threshold": 1e-3, "speed_source": "controls", "min_mean_speed": 0.0}
    assert "nothing can be deadlocked" in d.message
    assert check_no_deadlock(team(np.zeros(20), goals=goals), Options(goal_tolerance=0.6)).count == 11


def test_no_deadlock_reports_the_lowest_peak():
    v = np.r_[np.full(10, 0.25), np.full(10, 0.125), np.full(5, 0.25)]
    d = check_no_deadlock(team(v))
    assert d.status is Status.HOLDS and d.count == 0 and d.units == "m/s" and d.property_id == "no-deadlock"
    assert d.margin == 0.125 - 1e-3 and d.witness == d.worst
    assert (d.worst.step, d.worst.t, d.worst.value) == (10, 5.0, 0.125) and "steps 10..19" in d.worst.note
    assert d.details["deadlocked_windows"] == 0 and "lowest peak 0.125 m/s" in d.message


def test_window_lengths_in_steps():
    assert check_no_deadlock(team(np.zeros(10))).details["window_steps"] == 10  # exactly one window
    assert check_no_deadlock(team(np.zeros(10))).status is Status.VIOLATED
    short = check_no_deadlock(team(np.zeros(9)))
    assert short.status is Status.NOT_APPLICABLE and short.units == "m/s" and short.details["window_steps"] == 10
    assert check_no_deadlock(team(np.zeros(1))).details["window_steps"] == 10
    assert check_no_deadlock(team(np.zeros(3)), Options(deadlock_window=0.2)).details["window_steps"] == 1
    still_one = trace(scenario(FAR, goals=((60.0, 10.0), (60.0, 11.5))), poses=np.array([FAR]))
    assert check_no_deadlock(still_one).details["window_steps"] == 1  # one sample: n_steps + 1
    assert check_no_livelock(still_one).details["window_steps"] == 1


def test_mean_speeds_default_to_the_held_controls():
    tr = team(np.full(4, 0.25), u_omega=math.pi / 0.5)  # half a turn per period: the chord is shorter
    assert mean_speeds(tr).tolist() == [0.25] * 4
    assert all(mean_speeds(tr, "poses") < 0.2)


def back_and_forth():
    """8 periods forward, then two cycles of 4 forward and 4 back: the mean distance to the goals
    (20 m ahead) shrinks by 0.0625 m per forward period and is back after each cycle."""
    return np.r_[np.full(8, 0.125), np.tile(np.r_[np.full(4, 0.125), np.full(4, -0.125)], 2)]


def test_a_livelock_reports_the_first_window_without_progress_and_every_field():
    lv = check_no_livelock(team(back_and_forth()), Options(livelock_window=4.0))
    # windows of 8 periods: j <= 7 progress (8 - j) 0.0625 m and more; j = 8..16 lie in the cycles: 0 m
    assert lv.status is Status.VIOLATED and lv.property_id == "no-livelock" and lv.units == "m"
    assert lv.count == 9 and lv.margin == -0.05
    w = lv.witness
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (8, 4.0, (0, 1), 0.0, Semantics.WINDOW)
    assert "over 8 steps" in w.note
    assert lv.worst.step == 8 and lv.worst.t == 4.0 and "steps 8..16 at mean speed 0.125 m/s" in lv.worst.note
    assert lv.details == {"window_steps": 8, "moving_speed": 0.02, "progress_threshold": 0.05,
                          "livelocked_windows": 9}
    assert "from step 8 (t=4 s)" in lv.message and "0.125 m/s" in lv.message


def test_moving_is_at_least_the_livelock_speed():
    opts = dict(livelock_window=4.0)
    assert check_no_livelock(team(back_and_forth()), Options(livelock_speed=0.125, **opts)).count == 9
    h = check_no_livelock(team(back_and_forth()), Options(livelock_speed=0.13, **opts))
    assert h.status is Status.HOLDS and h.margin == math.inf and h.units == "m" and h.property_id == "no-livelock"
    assert h.details == {"window_steps": 8, "moving_speed": 0.13, "progress_threshold": 0.05}
    assert "no 4 s window in which the team moves" in h.message
    # spinning on the spot is moving for the held controls, not for the poses
    spin = team(np.full(16, 0.25), u_omega=2 * math.pi / 0.5)
    assert check_no_livelock(spin, Options(**opts)).status is Status.VIOLATED
    assert check_no_livelock(spin, Options(speed_source="poses", **opts)).margin == math.inf


def test_livelock_windows_need_an_agent_away_throughout():
    v = back_and_forth()
    goals = np.broadcast_to(np.array([[60.0, 10.0], [60.0, 11.5]]), (25, 2, 2)).copy()
    tr = team(v)
    goals[20:] = tr.poses[20:, :, :2]  # at their goals from sample 20: windows j > 11 do not qualify
    lv = check_no_livelock(team(v, goals_over_time=goals), Options(livelock_window=4.0))
    assert lv.count == 4 and lv.witness.step == 8


def test_progress_holds_with_its_margin_and_fields():
    h = check_no_livelock(team(np.full(16, 0.125)), Options(livelock_window=4.0))
    assert h.status is Status.HOLDS and h.count == 0 and h.units == "m" and h.property_id == "no-livelock"
    assert h.margin == 0.5 - 0.05 and h.witness == h.worst and h.worst.step == 0 and h.worst.value == 0.5
    assert h.details["livelocked_windows"] == 0 and "makes >= 0.05 m progress" in h.message
    short = check_no_livelock(team(np.full(7, 0.125)), Options(livelock_window=4.0))
    assert short.status is Status.NOT_APPLICABLE and short.units == "m" and short.details["window_steps"] == 8
    assert check_no_livelock(team(np.full(8, 0.125)), Options(livelock_window=4.0)).status is Status.HOLDS
