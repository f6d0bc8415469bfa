"""planner.trigger on hand-built traces: a stalled group must see a trigger."""

from __future__ import annotations

import numpy as np

import reference
import pytest

from properties import Semantics, Status, check_planner_trigger


def _trace(events, leader=-1.0, steps=80, speed=0.0):
    s = reference.scenario_from_json({"schema": "scenario/1", "name": "pair", "agents": [
        {"start": [0, 0, 0], "goal": [2, 0]}, {"start": [0, 0.5, 0], "goal": [2, 0.5]}]})
    k1 = steps + 1
    poses = np.repeat(s.starts[None], k1, axis=0)
    controls = np.zeros((steps, 2, 2))
    controls[..., 0] = speed
    return reference.Trace(scenario=s, t=np.arange(k1) * 0.1, poses=poses, controls=controls,
                           goals=np.repeat(s.goals[None], k1, axis=0), events=tuple(events),
                           columns={"leader": np.full((k1, 2), leader)})


def test_stalled_without_trigger_is_violated_with_the_window_start() -> None:
    v = check_planner_trigger(_trace([]))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 0 and v.witness.group == 0


def test_a_trigger_inside_the_window_holds() -> None:
    v = check_planner_trigger(_trace([{"step": 30, "kind": "planner.trigger", "group": 0, "mean_speed": 0.0}]))
    assert v.status is Status.HOLDS and v.details["checked"] == 1


def test_moving_or_following_is_not_a_stall() -> None:
    assert check_planner_trigger(_trace([], speed=0.1)).details["checked"] == 0
    assert check_planner_trigger(_trace([], leader=0.0)).details["checked"] == 0


def test_not_applicable_without_a_leader_column() -> None:
    t = _trace([])
    bare = reference.Trace(**{**t.__dict__, "columns": {}})
    assert check_planner_trigger(bare).status is Status.NOT_APPLICABLE


def _stall_trace(speed, events=(), leader=None, at_goal=None, groups=(0, 0)):
    """Agents with per-step speeds ``speed`` (K, N) resting at their starts (dt = 0.1 s); a leader
    column ``leader`` (K+1, N, default -1); ``at_goal`` (K+1, N) puts the goal on the agent."""
    speed = np.asarray(speed, float)
    k, n = speed.shape
    s = reference.scenario_from_json({"schema": "scenario/1", "name": "stall", "agents": [
        {"start": [3.0 + 0.5 * i, -2.0, 0], "goal": [9.0, 0.5 * i], "group": g} for i, g in zip(range(n), groups)]})
    poses = np.repeat(s.starts[None], k + 1, axis=0)
    goals = np.repeat(s.goals[None], k + 1, axis=0)
    if at_goal is not None:
        goals[np.asarray(at_goal, bool)] = poses[np.asarray(at_goal, bool)][:, :2]
    controls = np.zeros((k, n, 2))
    controls[..., 0] = speed
    col = np.full((k + 1, n), -1.0) if leader is None else np.asarray(leader, float)
    return reference.Trace(scenario=s, t=np.arange(k + 1) * 0.1, poses=poses, controls=controls, goals=goals,
                           events=tuple(events), columns={"leader": col})


def _trigger(step=None, group=None):
    e = {"kind": "planner.trigger", "mean_speed": 0.0}
    if step is not None:
        e["step"] = step
    if group is not None:
        e["group"] = group
    return e


def test_a_stall_that_starts_later_is_reported_at_its_start_with_its_length():
    # moving (0.1 m/s) for 20 steps, then stalled for 60 steps (6 s > 5 s): one window, from step 20
    speed = np.r_[np.full(20, 0.1), np.zeros(60)][:, None].repeat(2, axis=1)
    v = check_planner_trigger(_stall_trace(speed))
    assert v.status is Status.VIOLATED and v.count == 1 and v.units == "count" and v.property_id == "planner.trigger"
    w = v.witness
    assert w.step == 20 and w.t == pytest.approx(2.0) and w.group == 0 and w.agents == (0, 1)
    assert w.semantics is Semantics.WINDOW and "for 6 s" in v.message and "from step 20" in v.message
    assert v.details["checked"] == 1 and v.details["window_steps"] == 50


def test_a_short_stall_after_motion_is_not_a_window():
    speed = np.r_[np.full(40, 0.1), np.zeros(40)][:, None].repeat(2, axis=1)  # 4 s < 5 s
    v = check_planner_trigger(_stall_trace(speed))
    assert v.status is Status.HOLDS and v.details["checked"] == 0


def test_a_stall_of_exactly_the_window_counts():
    speed = np.r_[np.full(10, 0.1), np.zeros(50), np.full(10, 0.1)][:, None].repeat(2, axis=1)
    v = check_planner_trigger(_stall_trace(speed))
    assert v.status is Status.VIOLATED and v.details["checked"] == 1 and v.witness.step == 10
    # a trace of exactly the window is long enough to be checked
    assert check_planner_trigger(_stall_trace(np.zeros((50, 2)))).details["checked"] == 1


def test_every_stalled_window_is_checked_and_the_trigger_must_fall_inside():
    # stalls on steps 0..54 and 60..119, moving on 55..59
    speed = np.zeros((120, 2))
    speed[55:60] = 0.1
    tr = _stall_trace(speed, [_trigger(0, 0)])
    v = check_planner_trigger(tr)
    assert v.details["checked"] == 2 and v.count == 1 and v.witness.step == 60
    # a trigger at the first moving step after a stall is outside it
    assert check_planner_trigger(_stall_trace(speed, [_trigger(55, 0), _trigger(60, 0)])).count == 1
    assert check_planner_trigger(_stall_trace(speed, [_trigger(54, 0), _trigger(119, 0)])).status is Status.HOLDS


def test_a_trigger_without_group_or_step_belongs_to_no_window():
    for event in (_trigger(step=10), _trigger(group=0)):
        v = check_planner_trigger(_stall_trace(np.zeros((60, 2)), [event]))
        assert v.status is Status.VIOLATED and v.count == 1


def test_a_trigger_of_another_group_does_not_count():
    v = check_planner_trigger(_stall_trace(np.zeros((60, 2)), [_trigger(5, 1)], groups=(0, 1)))
    assert v.count == 1 and v.witness.group == 0
    v = check_planner_trigger(_stall_trace(np.zeros((60, 2)), [_trigger(5)], groups=(1, 0)))
    assert v.count == 2  # no group: neither 0 nor 1 (nor a group -1 default turned into 1)


def test_stall_is_decided_per_step_speed_leader_and_goal():
    u_min = 0.02
    # the mean speed is exactly u_min: not below it
    assert check_planner_trigger(_stall_trace(np.full((60, 2), u_min))).details["checked"] == 0
    # fast at the start only: the first 10 steps move, the rest (50 steps) stall
    speed = np.r_[np.full(10, 1.0), np.zeros(50)][:, None].repeat(2, axis=1)
    assert check_planner_trigger(_stall_trace(speed)).details["checked"] == 1
    # following a leader only at the end does not excuse the stall before it
    leader = np.full((61, 2), -1.0)
    leader[55:, 1] = 0
    assert check_planner_trigger(_stall_trace(np.zeros((60, 2)), leader=leader)).details["checked"] == 1
    # at their goals for the first 30 steps: no stall there, 30 stalled steps after are too few
    at_goal = np.zeros((61, 2), bool)
    at_goal[:30] = True
    assert check_planner_trigger(_stall_trace(np.zeros((60, 2)), at_goal=at_goal)).details["checked"] == 0


def test_the_window_option_is_read():
    v = check_planner_trigger(_stall_trace(np.zeros((30, 2))), {"trigger_window": 2.0})
    assert v.details["window_steps"] == 20 and v.details["checked"] == 1
    short = check_planner_trigger(_stall_trace(np.zeros((30, 2))))
    assert short.status is Status.NOT_APPLICABLE and short.units == "count"
