"""planner.trigger on hand-built traces: a stalled group must see a trigger."""

from __future__ import annotations

import numpy as np

import reference
from properties import Status, check_planner_trigger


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
