"""The hierarchical controller's options for the readings: candidate filter,
validation of the new options."""

from __future__ import annotations

import numpy as np
import pytest

import reference
from reference.decisions import DecisionLog

WALL = (reference.Box((0.6, -0.5), (1.0, 0.5)),)
SCENARIO = reference.Scenario("wall", reference.Params(), (reference.Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0),), WALL)
# candidates: inside the wall, 0.15 m from it (< 2 d_m), behind the agent (clear)
POINTS = np.array([[0.8, 0.0], [0.45, 0.0], [-1.0, 0.0]])


def test_clear_filter_drops_candidates_in_or_near_obstacles_through_the_log():
    controller = reference.make_controller("hierarchical", SCENARIO)
    log = DecisionLog(record_all=True)
    assert controller._free(np.zeros(2), POINTS, 0, log).tolist() == [False, False, True]
    clearance = {r.subject: r.chosen for r in log.records if r.test == "probe_clearance"}
    assert clearance == {(0, 0): False, (0, 1): False, (0, 2): True}


def test_no_filter_takes_every_point_of_the_circle():
    controller = reference.make_controller("hierarchical", SCENARIO, temp_goal_filter="none")
    log = DecisionLog(record_all=True)
    assert controller._free(np.zeros(2), POINTS, 0, log).tolist() == [True, True, True]
    assert log.records == []


@pytest.mark.parametrize("options, message", [
    ({"probe_steps": 0}, "probe_steps: expected >= 1"),
    ({"heading_radius": -1.0}, "heading_radius: expected a positive number"),
    ({"heading_cone": 4.0}, "heading_cone: expected a half-width in (0, pi]"),
    ({"mode_end": "sometimes"}, "mode_end: expected one of reached, never, untriggered"),
    ({"temp_goal_set": "square"}, "temp_goal_set: expected one of circle, disc"),
    ({"follow_target": "nose"}, "follow_target: expected one of leader, sight"),
    ({"probe_rule": "guess"}, "probe_rule: expected one of qp, rollout, free_space"),
    ({"temp_goal_tie": "coin"}, "temp_goal_tie: expected one of goal, random, first"),
])
def test_bad_options_name_the_known_values(options, message):
    with pytest.raises(reference.ControllerError) as info:
        reference.make_controller("hierarchical", SCENARIO, **options)
    assert message in str(info.value)
