import numpy as np
import pytest

from properties import Status, check_planner_tree
from properties.planner import tree_problem

from .builders import scenario, still, trace


def group_of_four(leader_rows=None, events=None):
    """Agents 0..3 in group 0, agents 4, 5 in group 1; leader column per step (K+1 rows)."""
    s = scenario([(0, 0, 0), (0.5, 0, 0), (1.0, 0, 0), (1.5, 0, 0), (0, 3, 0), (0.5, 3, 0)],
                 goals=[(9, y) for y in range(6)], groups=[0, 0, 0, 0, 1, 1])
    cols = {}
    if leader_rows is not None:
        col = np.full((3, 6), -1.0)
        for k, row in leader_rows.items():
            col[k] = row
        col[-1] = np.nan  # the last step records no leader (like the simulator)
        cols["leader"] = col
    return trace(s, still(2, 6), columns=cols, events=events)


def test_tree_problem_cases():
    assert tree_problem([0, 1, 2], {1: 0, 2: 1}, 0) is None
    assert "no leader" in tree_problem([0, 1, 2], {1: 0}, 0)
    assert "cycle" in tree_problem([0, 1, 2], {1: 2, 2: 1}, 0)
    assert "outside its group" in tree_problem([0, 1, 2], {1: 0, 2: 7}, 0)
    assert "not a member" in tree_problem([0, 1], {1: 0}, 5)
    assert "itself follows" in tree_problem([0, 1], {0: 1, 1: 0}, 0)


def test_not_applicable_without_records():
    v = check_planner_tree(group_of_four())
    assert v.status is Status.NOT_APPLICABLE


def test_valid_column_and_event_hold():
    row = [-1, 0, 1, 1, -1, -1]  # group 0: tree rooted at 0; group 1 not in leader-follower mode
    ev = [{"step": 1, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 1, "3": 1},
           "temp_goals": {"1": [0, 0]}}]
    v = check_planner_tree(group_of_four({1: row}, ev))
    assert v.status is Status.HOLDS and v.margin == 1.0 and v.details["assign_events"] == 1


def test_cycle_in_the_column():
    v = check_planner_tree(group_of_four({1: [-1, 2, 1, 1, -1, -1]}))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 1 and v.witness.group == 0 and "cycle" in v.message


def test_two_roots_and_a_cross_group_leader():
    v = check_planner_tree(group_of_four({0: [-1, 0, -1, 2, -1, -1], 1: [-1, 0, 1, 4, -1, -1]}))
    assert v.status is Status.VIOLATED and v.margin == -2.0
    assert v.witness.step == 0 and "2 members have no leader" in v.message


def test_event_that_does_not_cover_its_group():
    ev = [{"step": 0, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 1}, "temp_goals": {}}]
    v = check_planner_tree(group_of_four(events=ev))
    assert v.status is Status.VIOLATED and "agents 3 have no leader" in v.message


def test_event_disagreeing_with_the_column():
    ev = [{"step": 1, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 0, "3": 0}}]
    v = check_planner_tree(group_of_four({1: [-1, 0, 1, 1, -1, -1]}, ev))
    assert v.status is Status.VIOLATED and v.witness.agents == (2, 3) and "disagrees" in v.message


def test_malformed_event_is_a_violation():
    ev = [{"step": 0, "kind": "planner.assign", "group": 0, "leader": 9, "parents": {}}]
    v = check_planner_tree(group_of_four(events=ev))
    assert v.status is Status.VIOLATED and "malformed" in v.message and "not an agent index" in v.message


# -- every field of the verdict, the column's value checks, events beyond the column ----------------


def test_tree_problem_names_the_agents_and_finds_cycles_away_from_the_start():
    assert "agents 2,3 " in tree_problem([0, 1, 2, 3], {1: 0}, 0)
    extra = tree_problem([0, 1], {1: 0, 5: 0, 7: 1}, 0)
    assert extra is not None and "agents 5,7 " in extra and "not members" in extra
    # 1 -> 2 -> 3 -> 2: the cycle 2, 3 does not pass through agent 1, where the walk starts
    assert "cycle" in tree_problem([0, 1, 2, 3], {1: 2, 2: 3, 3: 2}, 0)
    assert "agent 2 follows itself" in tree_problem([0, 1, 2], {1: 0, 2: 2}, 0)


def test_a_holding_verdict_counts_what_it_checked():
    # rows 0 and 1 recorded (row 2 is NaN): 2 rows x 2 groups; two events; group 0 is a tree at step 1
    row = [-1, 0, 1, 1, -1, -1]
    ev = [{"step": 1, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 1, "3": 1}},
          {"step": 2, "kind": "planner.assign", "group": 1, "leader": 5, "parents": {"4": 5}}]
    v = check_planner_tree(group_of_four({1: row}, ev))
    assert v.status is Status.HOLDS and v.count == 0 and v.units == "count" and v.property_id == "planner.tree"
    assert v.details["checked"] == 2 * 2 + 2 and v.details["assign_events"] == 2
    assert v.details["leader_column"] is True
    assert "1 steps in leader-follower mode" in v.message and "2 planner.assign events" in v.message
    only_events = check_planner_tree(group_of_four(events=ev))
    assert only_events.details["leader_column"] is False and only_events.details["checked"] == 2
    none = check_planner_tree(group_of_four())
    assert none.status is Status.NOT_APPLICABLE and none.units == "count"


def test_rows_after_an_unrecorded_or_idle_one_are_still_checked():
    # row 0 not recorded (NaN), row 1: group 0 idle (all -1), group 1 with two roots
    s = scenario([(0, 0, 0), (0.5, 0, 0), (0, 3, 0), (0.5, 3, 0)], goals=[(9, y) for y in range(4)],
                 groups=[0, 0, 1, 1])
    col = np.array([[np.nan] * 4, [-1.0, -1.0, -1.0, -1.0], [-1.0, -1.0, 3.0, 2.0]])
    v = check_planner_tree(trace(s, still(2, 4), columns={"leader": col}))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.witness.step == 2 and v.witness.group == 1 and v.witness.agents == (2, 3)
    assert v.witness.t == pytest.approx(0.2) and v.details["checked"] == 4
    assert "no member is the root" in v.message


@pytest.mark.parametrize("value, why", [(-2.0, "not -1 or an agent index"), (6.0, "not -1 or an agent index"),
                                        (0.5, "not -1 or an agent index"), (np.nan, "empty")])
def test_leader_values_that_are_not_agents_are_named(value, why):
    v = check_planner_tree(group_of_four({0: [-1, 0, 0, value, -1, -1]}))
    assert v.status is Status.VIOLATED and v.count == 1 and v.witness.step == 0 and why in v.message


def test_events_are_checked_against_the_column_only_where_it_is_recorded():
    ev = [{"step": 2, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 0, "3": 0}}]
    # row 2 is NaN: nothing to compare the event with
    v = check_planner_tree(group_of_four({1: [-1, 0, 1, 1, -1, -1]}, ev))
    assert v.status is Status.HOLDS and v.details["checked"] == 2 * 2 + 1
    # a later step than there are agents: compared all the same
    s = scenario([(0, 0, 0), (0.5, 0, 0)], goals=[(9, 0), (9, 1)])
    col = np.full((5, 2), -1.0)
    col[3] = [1.0, -1.0]  # agent 0 follows agent 1
    ev = [{"step": 3, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0}}]
    d = check_planner_tree(trace(s, still(4, 2), columns={"leader": col}, events=ev))
    assert d.status is Status.VIOLATED and d.witness.step == 3 and d.witness.agents == (0, 1)


def test_an_event_defect_at_the_last_step_is_timed_there():
    ev = [{"step": 2, "kind": "planner.assign", "group": 1, "leader": 4, "parents": {}}]
    v = check_planner_tree(group_of_four(events=ev))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.witness.step == 2 and v.witness.group == 1 and v.witness.t == pytest.approx(0.2)
    assert v.witness.agents == (4, 5) and "agents 5 have no leader" in v.message


def test_a_disagreement_with_the_column_is_timed_and_grouped():
    ev = [{"step": 1, "kind": "planner.assign", "group": 1, "leader": 4, "parents": {"5": 4}}]
    v = check_planner_tree(group_of_four({1: [-1, -1, -1, -1, 5, -1]}, ev))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.witness.group == 1 and v.witness.t == pytest.approx(0.1) and v.witness.agents == (4, 5)
    assert "agents 4,5" in v.message
