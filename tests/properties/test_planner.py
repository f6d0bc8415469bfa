import numpy as np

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
