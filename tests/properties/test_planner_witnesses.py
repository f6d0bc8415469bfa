"""``planner.tree`` and ``planner.trigger`` word for word: the exact messages and witnesses of each kind of
defect, every group judged on its own row, every defective event reported, the count of steps in leader-follower
mode, traces without columns, a leader column that stops before the last sample, and speeds recorded in single
precision."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from properties import Semantics, Status, check_planner_tree, check_planner_trigger

from .builders import scenario, still, trace


def six(leader_rows=None, events=None, rows=3):
    """Agents 0..3 in group 0 along y = 2, agents 4, 5 in group 1 along y = 5; a leader column of ``rows`` rows,
    -1 unless given, the last NaN (not recorded, like the simulator's)."""
    s = scenario([(3, 2, 0), (3.5, 2, 0), (4, 2, 0), (4.5, 2, 0), (3, 5, 0), (3.5, 5, 0)],
                 goals=[(9, y) for y in range(6)], groups=[0, 0, 0, 0, 1, 1])
    cols = {}
    if leader_rows is not None:
        col = np.full((rows, 6), -1.0)
        for k, row in leader_rows.items():
            col[k] = row
        col[-1] = np.nan
        cols["leader"] = col
    return trace(s, still(2, 6), columns=cols, events=events)


def without_columns(tr):
    return reference.Trace(**{**tr.__dict__, "columns": None})


TREE = [-1, 0, 1, 1, -1, -1]


def test_without_any_record_the_tree_is_not_applicable_and_says_why():
    v = check_planner_tree(six())
    assert v.status is Status.NOT_APPLICABLE and math.isnan(v.margin)
    assert (v.property_id, v.units, v.message) == ("planner.tree", "count",
                                                   "no leader column in states.csv and no planner.assign events")


def test_a_trace_without_columns_is_judged_on_its_events():
    ev = [{"step": 1, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 1, "3": 1}}]
    v = check_planner_tree(without_columns(six(events=ev)))
    assert v.status is Status.HOLDS and v.details["leader_column"] is False and v.details["checked"] == 1
    assert v.message == ("every recorded leader-follower assignment is a tree rooted at its leader "
                         "(1 planner.assign events, 0 steps in leader-follower mode)")


def test_the_steps_in_leader_follower_mode_are_counted():
    """Rows 0 and 1 recorded, group 0 a tree in both (group 1 idle); row 2 not recorded."""
    v = check_planner_tree(six({0: TREE, 1: TREE}))
    assert v.status is Status.HOLDS and v.details["checked"] == 4
    assert v.message == ("every recorded leader-follower assignment is a tree rooted at its leader "
                         "(0 planner.assign events, 2 steps in leader-follower mode)")


def test_each_group_of_a_row_is_judged_on_its_own_values():
    """Group 0 a tree, group 1 (4 -> 5 -> 4) without a root, in one row."""
    v = check_planner_tree(six({1: [-1, 0, 1, 1, 5, 4]}))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.message == "step 1: group 1, leader column: no member is the root (-1): every member follows another"
    w = v.witness
    assert (w.step, w.t, w.group, w.agents, w.semantics) == (1, 0.1, 1, (4, 5), Semantics.RECORD)


@pytest.mark.parametrize("value, problem", [
    (np.nan, "leader column is empty for some members"),
    (2.5, "leader column holds a value that is not -1 or an agent index"),
])
def test_a_leader_value_that_is_no_agent_is_named_exactly(value, problem):
    v = check_planner_tree(six({1: [-1, 0, value, 1, -1, -1]}))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.message == f"step 1: group 0, leader column: {problem}"
    assert (v.witness.step, v.witness.group, v.witness.agents) == (1, 0, (0, 1, 2, 3))


def test_a_malformed_event_is_reported_at_its_step():
    ev = [{"step": 1, "kind": "planner.assign", "group": 0, "leader": 9, "parents": {}}]
    v = check_planner_tree(six(events=ev))
    assert v.status is Status.VIOLATED and v.count == 1 and v.witness.step == 1
    assert v.message == "step 1: malformed planner.assign event #0: leader: 9 is not an agent index 0..5"


def test_a_malformed_event_after_a_column_defect_is_not_the_first_defect():
    """A cycle in the column at step 0 (1 -> 2 -> 1), a malformed event at step 1: the column's defect comes first."""
    ev = [{"step": 1, "kind": "planner.assign", "group": 0, "leader": 9, "parents": {}}]
    v = check_planner_tree(six({0: [-1, 2, 1, 1, -1, -1]}, ev))
    assert v.count == 2 and v.witness.step == 0
    assert v.message == ("step 0: group 0, leader column: agent 1's chain of leaders has a cycle through agent 1 "
                         "(and 1 more)")


def test_every_defective_event_is_reported():
    ev = [{"step": 0, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 1}},
          {"step": 1, "kind": "planner.assign", "group": 1, "leader": 4, "parents": {}}]
    v = check_planner_tree(six(events=ev))
    assert v.status is Status.VIOLATED and v.count == 2 and v.margin == -2.0
    assert v.message == "step 0: group 0, planner.assign event #0: agents 3 have no leader (and 1 more)"
    assert (v.witness.step, v.witness.t, v.witness.group, v.witness.agents) == (0, 0.0, 0, (0, 1, 2, 3))


def test_an_event_after_the_last_row_of_a_short_leader_column_is_not_compared():
    """A leader column of two rows (steps 0, 1; the second not recorded) and an event at step 2."""
    ev = [{"step": 2, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 1, "3": 1}}]
    v = check_planner_tree(six({0: TREE}, ev, rows=2))
    assert v.status is Status.HOLDS and v.details["checked"] == 2 + 1


def test_an_event_is_compared_with_a_row_recorded_for_some_agents_only():
    """Row 1 has agent 4's leader missing (a defect of group 1) but group 0's values recorded: the event of group 0
    (every member following agent 0) is compared with them and disagrees for agents 2 and 3."""
    ev = [{"step": 1, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 0, "3": 0}}]
    v = check_planner_tree(six({1: [-1, 0, 1, 1, np.nan, -1]}, ev))
    assert v.count == 2
    assert v.message == "step 1: group 1, leader column: leader column is empty for some members (and 1 more)"


def stalled(speed, n_steps=50, columns=True, dtype=float):
    """Two agents of group 0 at (3, -2), (3.5, -2), goals 6 m away, each driving ``speed`` for ``n_steps``
    periods of 0.1 s (the default trigger window is 50 of them); nobody follows."""
    s = reference.scenario_from_json({"schema": "scenario/1", "name": "stall", "agents": [
        {"start": [3.0, -2.0, 0], "goal": [9.0, -2.0]}, {"start": [3.5, -2.0, 0], "goal": [9.5, -2.0]}]})
    k1 = n_steps + 1
    controls = np.zeros((n_steps, 2, 2), dtype=dtype)
    controls[..., 0] = speed
    return reference.Trace(scenario=s, t=np.arange(k1) * 0.1, poses=np.repeat(s.starts[None], k1, axis=0),
                           controls=controls, goals=np.repeat(s.goals[None], k1, axis=0), events=(),
                           columns={"leader": np.full((k1, 2), -1.0)} if columns else None)


def test_a_trigger_check_without_columns_is_not_applicable_and_says_why():
    for tr in (without_columns(stalled(0.0)), reference.Trace(**{**stalled(0.0).__dict__, "events": None})):
        v = check_planner_trigger(tr)
        assert v.status is Status.NOT_APPLICABLE and math.isnan(v.margin)
        assert (v.property_id, v.units, v.message) == (
            "planner.trigger", "count", "no leader column or no events.jsonl: not a planner's trace")


def test_a_trace_shorter_than_the_window_is_not_applicable_and_says_so():
    v = check_planner_trigger(stalled(0.0, n_steps=49))
    assert (v.status, v.property_id, v.units) == (Status.NOT_APPLICABLE, "planner.trigger", "count")
    assert v.message == "trace shorter than the 5 s window"
    assert check_planner_trigger(stalled(0.0, n_steps=24), {"trigger_window": 2.5}).message == \
        "trace shorter than the 2.5 s window"


def test_single_precision_speeds_at_u_min_are_below_it():
    """float32(0.02) = 0.0199999995529651... < u_min = 0.02: a stall of the whole 5 s window."""
    v = check_planner_trigger(stalled(np.float32(0.02), dtype=np.float32))
    assert v.status is Status.VIOLATED and v.details["checked"] == 1 and v.witness.step == 0
    assert check_planner_trigger(stalled(0.02)).details["checked"] == 0


def test_one_follower_is_enough_to_excuse_the_groups_stall():
    tr = stalled(0.0)
    leader = np.tile([-1.0, 0.0], (51, 1))
    v = check_planner_trigger(reference.Trace(**{**tr.__dict__, "columns": {"leader": leader}}))
    assert v.status is Status.HOLDS and v.details["checked"] == 0


def test_one_member_away_from_its_goal_is_enough_for_a_stall():
    """Agent 0 rests on its goal (3, -2), agent 1 is 6 m from its own."""
    tr = stalled(0.0)
    goals = np.array(tr.goals)
    goals[:, 0] = [3.0, -2.0]
    v = check_planner_trigger(reference.Trace(**{**tr.__dict__, "goals": goals}))
    assert v.status is Status.VIOLATED and v.details["checked"] == 1
    assert v.message == ("step 0: group 0 stalled (mean speed < u_min = 0.02 m/s) for 5 s from step 0 without a "
                         "planner trigger")


def test_a_holding_trigger_check_counts_its_windows():
    tr = stalled(0.0)
    tr = reference.Trace(**{**tr.__dict__, "events": ({"step": 49, "kind": "planner.trigger", "group": 0},)})
    v = check_planner_trigger(tr)
    assert v.status is Status.HOLDS and v.margin == 1.0
    assert v.message == "the planner triggered in every stalled window (1 windows)"
