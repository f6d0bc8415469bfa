import copy

import numpy as np
import pytest

from properties import Options, Status, check_safe_sets, check_single_removal

from .builders import scenario, still, trace

K4 = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
K4_MINUS_02 = [e for e in K4 if e != (0, 2)]
K4_MINUS_02_13 = [e for e in K4_MINUS_02 if e != (1, 3)]


def _auction(step, winner, removed, safe_sets, choice=None):
    choices = {str(a): None for a in range(4)}
    if winner is not None:
        choices[str(winner)] = choice if choice is not None else (removed[1] if removed[0] == winner else removed[0])
    return {"step": step, "kind": "auction", "group": 0, "safe_sets": {k: list(v) for k, v in safe_sets.items()},
            "choices": choices,
            "bids": {str(a): (1.1 if a == winner else 1.0) for a in range(4)}, "rounds": 2, "winner": winner,
            "removed": None if removed is None else list(removed)}


# safe sets written out by hand (a cycle of length <= 5 through the edge)
S_K4 = {"0": [1, 2, 3], "1": [0, 2, 3], "2": [0, 1, 3], "3": [0, 1, 2]}
S_K4_MINUS_02 = {"0": [1, 3], "1": [0, 2, 3], "2": [1, 3], "3": [0, 1, 2]}

GOOD_EVENTS = [
    _auction(0, 0, (0, 2), S_K4),
    _auction(1, None, None, S_K4_MINUS_02),
    _auction(2, 1, (1, 3), S_K4_MINUS_02),
]
GOOD_EDGES = [K4_MINUS_02, K4_MINUS_02, K4_MINUS_02_13]


def square(edges=GOOD_EDGES, events=GOOD_EVENTS):
    """Four agents of one group on a unit square (proximity graph K4), three steps."""
    s = scenario([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], goals=[(9, 0), (9, 1), (9, 2), (9, 3)])
    return trace(s, still(3, 4), edges=edges, events=None if events is None else copy.deepcopy(events))


def test_a_correct_auction_history_holds():
    v = check_single_removal(square())
    assert v.status is Status.HOLDS and v.margin == 1.0
    assert v.details["removals"] == 2 and v.details["auctions"] == 3
    s = check_safe_sets(square())
    assert s.status is Status.HOLDS and s.details["checked"] == 12


def test_not_applicable_without_edges_or_events():
    assert check_single_removal(square(edges=None)).status is Status.NOT_APPLICABLE
    assert check_single_removal(square(events=None)).status is Status.NOT_APPLICABLE
    assert check_safe_sets(square(events=[])).status is Status.NOT_APPLICABLE


def test_edge_removed_outside_an_auction():
    events = copy.deepcopy(GOOD_EVENTS)
    events[2] = _auction(2, None, None, S_K4_MINUS_02)
    v = check_single_removal(square(events=events))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 2 and v.witness.agents == (1, 3) and "outside an auction" in v.message
    assert "removed nothing" in v.message


def test_two_removals_in_one_auction():
    edges = [K4_MINUS_02_13, K4_MINUS_02_13, K4_MINUS_02_13]
    events = [GOOD_EVENTS[0], _auction(1, None, None, S_K4_MINUS_02)]
    v = check_single_removal(square(edges, events))
    assert v.status is Status.VIOLATED and v.count == 1 and v.witness.step == 0 and v.witness.agents == (1, 3)


def test_two_auctions_of_one_group_in_one_step():
    events = copy.deepcopy(GOOD_EVENTS)
    events.insert(1, _auction(0, 1, (1, 3), S_K4))
    v = check_single_removal(square([K4_MINUS_02_13] * 3, [events[0], events[1]]))
    assert v.status is Status.VIOLATED and "more than one auction" in v.message


def test_removal_outside_the_winners_safe_set():
    events = copy.deepcopy(GOOD_EVENTS)
    events[2]["safe_sets"]["1"] = [0, 2]
    v = check_single_removal(square(events=events))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert "3 is not in the winner 1's safe set [0, 2]" in v.message
    s = check_safe_sets(square(events=events))
    assert s.status is Status.VIOLATED and s.witness.agents == (1,) and "missing [3]" in s.message
    assert s.details["sets_missing_safe_neighbours"] == 1


def test_removal_not_by_the_winner_or_not_its_choice():
    events = copy.deepcopy(GOOD_EVENTS)
    events[2]["winner"] = 0
    v = check_single_removal(square(events=events))
    assert v.status is Status.VIOLATED and "not an edge of the winner 0" in v.message
    events = copy.deepcopy(GOOD_EVENTS)
    events[2]["choices"]["1"] = 2
    v = check_single_removal(square(events=events))
    assert v.status is Status.VIOLATED and "chose 2" in v.message


def test_announced_removal_that_did_not_happen():
    events = copy.deepcopy(GOOD_EVENTS)
    events[1] = _auction(1, 0, (0, 1), S_K4_MINUS_02)
    v = check_single_removal(square(events=events))
    assert v.status is Status.VIOLATED and v.witness.step == 1 and "still in edges.csv" in v.message


def test_unsafe_extra_in_a_recorded_safe_set():
    events = copy.deepcopy(GOOD_EVENTS)
    events[1]["safe_sets"]["0"] = [1, 2, 3]  # 2 is not even a neighbour of 0 after step 0
    s = check_safe_sets(square(events=events))
    assert s.status is Status.VIOLATED and "unsafe extra [2]" in s.message and s.witness.step == 1
    assert s.details["sets_with_unsafe_extras"] == 1


def test_initial_graph_option():
    # without the t_0 proximity graph, step 0's removal is not compared
    events = [_auction(1, None, None, S_K4_MINUS_02), _auction(2, 1, (1, 3), S_K4_MINUS_02)]
    assert check_single_removal(square(events=events)).status is Status.VIOLATED
    v = check_single_removal(square(events=events), Options(initial_maintained="none"))
    assert v.status is Status.HOLDS and v.details["removals"] == 1


def test_malformed_auction_event():
    events = copy.deepcopy(GOOD_EVENTS)
    events[0]["removed"] = [0, 0]
    v = check_single_removal(square(events=events))
    assert v.status is Status.VIOLATED and "malformed auction event" in v.message


# -- not applicable, where defects are reported, the initial graph, other groups' edges --------------


def test_not_applicable_verdicts_name_what_is_missing():
    cases = ((check_single_removal(square(edges=None)), "edges.csv"),
             (check_single_removal(square(events=None)), "events.jsonl"),
             (check_safe_sets(square(edges=None)), "edges.csv"),
             (check_safe_sets(square(events=None)), "events.jsonl"),
             (check_safe_sets(square(events=[])), "no auction"))
    for v, what in cases:
        assert v.status is Status.NOT_APPLICABLE and v.units == "count" and what in v.message


def test_malformed_and_doubled_auctions_are_reported_at_their_step():
    events = copy.deepcopy(GOOD_EVENTS)
    events[2]["removed"] = [3, 3]
    v = check_single_removal(square(events=events))
    assert v.witness.step == 2 and "malformed auction event #2" in v.witness.note
    assert check_safe_sets(square(events=events)).witness.step == 2
    doubled = copy.deepcopy(GOOD_EVENTS)
    doubled.insert(2, _auction(1, None, None, S_K4_MINUS_02))
    v = check_single_removal(square(events=doubled))
    assert v.count == 1 and v.witness.step == 1 and v.witness.group == 0 and v.witness.t == pytest.approx(0.1)


def test_an_auction_after_the_last_maintained_graph_is_a_defect():
    events = copy.deepcopy(GOOD_EVENTS) + [_auction(3, None, None, S_K4_MINUS_02)]
    s = check_safe_sets(square(events=events))
    assert s.status is Status.VIOLATED and s.count == 1 and s.witness.step == 3
    assert "after the last step" in s.witness.note and s.details["checked"] == 12


def test_the_initial_maintained_graph_is_the_proximity_graph_of_positions_at_t0():
    # agents 0 and 1 are 2 m apart at t_0 (R_s = 1.7 m) and 1 m apart from t_1: no edge before step 0
    s = scenario([(4.0, 4.0, 0.0), (6.0, 4.0, 0.0)], goals=[(9, 0), (9, 1)], groups=[0, 1])
    poses = np.array([[[4.0, 4.0, 0.0], [6.0, 4.0, 0.0]]] + [[[4.0, 4.0, 0.0], [5.0, 4.0, 0.0]]] * 2)
    tr = trace(s, still(2, 2), poses=poses, edges=[[], []], events=[])
    assert check_single_removal(tr).status is Status.HOLDS
    # a triangle whose headings differ by 3 rad: only positions decide the edges
    s = scenario([(4.0, 4.0, 0.0), (5.0, 4.0, 3.0), (4.5, 4.8, -3.0)], goals=[(9, 0), (9, 1), (9, 2)])
    ev = [{"step": 0, "kind": "auction", "group": 0, "safe_sets": {"0": [1, 2], "1": [0, 2], "2": [0, 1]},
           "choices": {"0": 1, "1": None, "2": None}, "bids": {"0": 1.1, "1": 1.0, "2": 1.0}, "rounds": 1,
           "winner": 0, "removed": [0, 1]}]
    v = check_single_removal(trace(s, still(1, 3), edges=[[(0, 2), (1, 2)]], events=ev))
    assert v.status is Status.HOLDS and v.details == {"checked": 1, "auctions": 1, "removals": 1}


def test_safe_sets_are_computed_on_the_auction_groups_edges_only():
    # group 0 = agents 2, 3, 4 (a triangle: each one's safe set is the other two); agent 1 of group 1
    # has recorded edges to 2 and 3, which would put 1 on a cycle with them were they counted
    s = scenario([(0.0, 3.0, 0.0), (1.0, 3.0, 0.0), (1.0, 2.0, 0.0), (2.0, 2.0, 0.0), (1.5, 1.2, 0.0)],
                 goals=[(9, y) for y in range(5)], groups=[1, 1, 0, 0, 0])
    edges = [[(0, 1), (1, 2), (1, 3), (2, 3), (2, 4), (3, 4)]]
    ev = [{"step": 0, "kind": "auction", "group": 0, "safe_sets": {"2": [3, 4], "3": [2, 4], "4": [2, 3]},
           "choices": {}, "bids": {}, "rounds": 1, "winner": None, "removed": None}]
    v = check_safe_sets(trace(s, still(1, 5), edges=edges, events=ev))
    assert v.status is Status.HOLDS and v.details["checked"] == 3


def test_every_wrong_safe_set_is_counted_and_located():
    events = copy.deepcopy(GOOD_EVENTS)
    events[0]["safe_sets"]["0"] = [1, 2]      # missing 3
    events[0]["safe_sets"]["1"] = [0, 2]      # missing 3
    events[2]["safe_sets"]["2"] = [0, 1, 3]   # 0 extra
    s = check_safe_sets(square(events=events))
    assert s.count == 3 and s.details["sets_missing_safe_neighbours"] == 2
    assert s.details["sets_with_unsafe_extras"] == 1
    w = s.witness
    assert (w.step, w.agents, w.group, w.t) == (0, (0,), 0, 0.0)
    assert "missing [3]" in w.note


def test_a_safe_set_for_an_agent_of_another_group_is_a_defect_at_its_step():
    s = scenario([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (5, 5, 0)], goals=[(9, y) for y in range(5)],
                 groups=[0, 0, 0, 0, 1])
    events = copy.deepcopy(GOOD_EVENTS)
    events[1]["safe_sets"]["4"] = []
    events[2]["safe_sets"]["4"] = []
    v = check_safe_sets(trace(s, still(3, 5), edges=GOOD_EDGES, events=events))
    assert v.count == 2 and v.details["checked"] == 14
    assert (v.witness.step, v.witness.agents, v.witness.group, v.witness.t) == (1, (4,), 0, pytest.approx(0.1))
    assert "agent 4 of group 1" in v.witness.note
