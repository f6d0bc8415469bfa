"""Where the auction properties put each defect (properties.auction): the
step, time, edge, group and sentence of every kind of defect, each in a
history with that one defect, and the counts when several meet in one step.

The histories are the four-agent square of test_auction.py (K4 by
proximity, R_s = 1.7 m, dt = 0.1 s), edited by hand."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from properties import Status, check_safe_sets, check_single_removal

from .builders import scenario, still, trace
from .test_auction import GOOD_EDGES, GOOD_EVENTS, K4, K4_MINUS_02, K4_MINUS_02_13, S_K4, S_K4_MINUS_02, _auction, square


def _one_defect(v, step, note, agents=(), group=0):
    """A VIOLATED count verdict whose only defect is (step, note, agents, group)."""
    assert v.status is Status.VIOLATED and v.margin == -1.0 and v.count == 1
    w = v.witness
    assert (w.step, w.agents, w.group) == (step, tuple(agents), group)
    assert w.t == pytest.approx(0.1 * step, abs=1e-12)
    assert w.note == note and v.message == f"step {step}: {note}"


def _edited(**at_step):
    events = copy.deepcopy(GOOD_EVENTS)
    for k, change in at_step.items():
        change(events[int(k[1:])])
    return events


def test_not_applicable_messages_name_the_missing_file():
    for v, pid, message in (
            (check_single_removal(square(edges=None)), "auction.single-removal",
             "the trace has no edges.csv (no maintained graph recorded)"),
            (check_single_removal(square(events=None)), "auction.single-removal",
             "the trace has no events.jsonl (auctions not recorded)"),
            (check_safe_sets(square(events=None)), "auction.safe-sets", "needs edges.csv and events.jsonl"),
            (check_safe_sets(square(events=[])), "auction.safe-sets", "the trace records no auction")):
        assert (v.property_id, v.status, v.message, v.units) == (pid, Status.NOT_APPLICABLE, message, "count")


def test_holding_verdicts_say_what_they_checked():
    v = check_single_removal(square())
    assert v.message == "2 edge removals, each by one auction from the winner's safe set (3 auctions)"
    s = check_safe_sets(square())
    assert s.message == "all 12 recorded safe sets match the definition"


def test_an_announced_removal_still_in_the_graph():
    events = _edited(e1=lambda ev: ev.update(_auction(1, 0, (0, 1), S_K4_MINUS_02)))
    _one_defect(check_single_removal(square(events=events)), 1,
                "auction of group 0 (event #1) removes (0, 1), but the edge is still in edges.csv at step 1", (0, 1))


def test_a_removal_of_an_edge_with_one_end_in_another_group():
    # agent 4 of group 1 sits next to agent 0; the auction of group 0 claims the edge (0, 4)
    s = scenario([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (-0.5, 0, 0)], goals=[(9, y) for y in range(5)],
                 groups=[0, 0, 0, 0, 1])
    ev = _auction(0, 0, (0, 4), {"0": [1, 2, 3, 4]}, choice=4)
    v = check_single_removal(trace(s, still(1, 5), edges=[[(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]],
                                   events=[ev]))
    assert v.status is Status.VIOLATED
    notes = v.details["checked"], v.witness.note
    assert notes == (1, "auction of group 0 (event #0) removes (0, 4): not an edge of group 0")
    assert (v.witness.step, v.witness.agents, v.witness.group, v.witness.t) == (0, (0, 4), 0, 0.0)


def test_a_removal_without_a_winner():
    events = _edited(e2=lambda ev: ev.update(winner=None))
    _one_defect(check_single_removal(square(events=events)), 2,
                "auction of group 0 (event #2) removes (1, 3) without a winner", (1, 3))


def test_a_removal_the_winner_is_not_part_of():
    events = _edited(e2=lambda ev: ev.update(winner=0))
    _one_defect(check_single_removal(square(events=events)), 2,
                "auction of group 0 (event #2) removes (1, 3), not an edge of the winner 0", (1, 3))


def test_the_winner_safe_set_must_be_recorded():
    events = _edited(e2=lambda ev: ev["safe_sets"].pop("1"))
    _one_defect(check_single_removal(square(events=events)), 2,
                "auction of group 0 (event #2) removes (1, 3): the winner 1's safe set is not recorded", (1, 3))


def test_the_other_end_must_be_in_the_winner_safe_set():
    events = _edited(e2=lambda ev: ev["safe_sets"].update({"1": [0, 2]}))
    _one_defect(check_single_removal(square(events=events)), 2,
                "auction of group 0 (event #2) removes (1, 3): 3 is not in the winner 1's safe set [0, 2]", (1, 3))


def test_a_winner_at_the_higher_end_of_the_edge_removes_the_lower_end():
    """(1, 3) removed by winner 3: the other end is 1, in 3's safe set, and 3 chose 1."""
    events = _edited(e2=lambda ev: ev.update(_auction(2, 3, (1, 3), S_K4_MINUS_02)))
    assert events[2]["choices"]["3"] == 1
    assert check_single_removal(square(events=events)).status is Status.HOLDS
    events[2]["safe_sets"]["3"] = [0, 2]
    _one_defect(check_single_removal(square(events=events)), 2,
                "auction of group 0 (event #2) removes (1, 3): 1 is not in the winner 3's safe set [0, 2]", (1, 3))


def test_the_removed_edge_must_be_the_winner_choice():
    events = _edited(e2=lambda ev: ev["choices"].update({"1": 2}))
    _one_defect(check_single_removal(square(events=events)), 2,
                "auction of group 0 (event #2) removes (1, 3), but the winner 1 chose 2", (1, 3))


def test_two_auctions_of_one_group_in_a_step():
    events = copy.deepcopy(GOOD_EVENTS)
    events.insert(2, _auction(1, None, None, S_K4_MINUS_02))
    _one_defect(check_single_removal(square(events=events)), 1, "group 0 holds more than one auction at step 1")


@pytest.mark.parametrize("held, why", [
    (None, "no auction of its group ran"),
    (_auction(2, None, None, S_K4_MINUS_02), "the auction of group 0 removed nothing"),
])
def test_an_edge_that_disappears_outside_an_auction_says_what_the_auctions_did(held, why):
    events = GOOD_EVENTS[:2] + ([held] if held else [])
    _one_defect(check_single_removal(square(events=events)), 2,
                f"maintained edge (1, 3) disappears outside an auction ({why})", (1, 3))


def test_an_edge_that_disappears_beside_another_removal_names_that_removal():
    """Step 2 removes (1, 3) by auction and (0, 1) without one."""
    edges = [K4_MINUS_02, K4_MINUS_02, [e for e in K4_MINUS_02_13 if e != (0, 1)]]
    v = check_single_removal(square(edges=edges))
    _one_defect(v, 2, "maintained edge (0, 1) disappears outside an auction (the auction of group 0 removed (1, 3))",
                (0, 1))
    assert v.details["removals"] == 3


def test_the_initial_graph_is_read_at_the_first_sample():
    """A chain 0 - 1 - 2 (1.5 m links, R_s = 1.7 m) whose ends come within
    1.12 m of each other after t_0: (0, 2) was never a maintained edge, so it
    cannot disappear at step 0."""
    s = scenario([(4.0, 4.0, 0.0), (5.5, 4.0, 0.0), (7.0, 4.0, 0.0)], goals=[(9, 0), (9, 1), (9, 2)])
    later = [[4.0, 4.0, 0.0], [5.5, 4.0, 0.0], [5.0, 4.5, 0.0]]
    poses = np.array([s.starts.tolist(), later, later])
    v = check_single_removal(trace(s, still(2, 3), poses=poses, edges=[[(0, 1), (1, 2)]] * 2, events=[]))
    assert v.status is Status.HOLDS and v.details["removals"] == 0


@pytest.mark.parametrize("winner, defect", [(0, "not an edge of the winner 0"), (None, "without a winner")])
def test_defects_of_several_auctions_in_one_step_are_all_counted(winner, defect):
    """At step 2 group 0's removal has no winner or another winner, and then
    group 1's auction (agents 4-7, a second square 5 m away, its graph K4
    throughout) announces a removal that did not happen: both are counted."""
    starts = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (5, 0, 0), (6, 0, 0), (6, 1, 0), (5, 1, 0)]
    s = scenario(starts, goals=[(9, y) for y in range(8)], groups=[0] * 4 + [1] * 4)
    second = {**_auction(2, 5, (5, 7), {"5": [4, 6, 7]}), "group": 1}
    events = _edited(e2=lambda ev: ev.update(winner=winner)) + [second]
    k4_of_group_1 = [(a + 4, b + 4) for a, b in K4]
    v = check_single_removal(trace(s, still(3, 8), edges=[e + k4_of_group_1 for e in GOOD_EDGES], events=events))
    assert v.count == 2 and v.witness.step == 2
    removal = "removes (1, 3), " if winner is not None else "removes (1, 3) "
    assert v.message == f"step 2: auction of group 0 (event #2) {removal}{defect} (and 1 more)"


def test_an_edge_between_groups_that_disappears_is_charged_to_its_lower_end_group():
    """edges.csv claims (3, 4) between agent 3 (group 0) and agent 4 (group 1) at
    step 0, and drops it at step 1, where only group 1 holds an auction."""
    s = scenario([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (-0.5, 1.5, 0)], goals=[(9, y) for y in range(5)],
                 groups=[0, 0, 0, 0, 1])
    events = [{**_auction(1, None, None, {"4": []}), "group": 1}]
    edges = [K4 + [(3, 4)], K4]
    v = check_single_removal(trace(s, still(2, 5), edges=edges, events=events))
    assert v.witness.note == "maintained edge (3, 4) disappears outside an auction (no auction of its group ran)"
    assert v.witness.group == 0


def test_a_safe_set_of_another_group_agent_does_not_end_the_check_of_the_event():
    """Agent 0 (group 1) sits 5 m away from the square of agents 1-4 (group 0);
    group 0's auction records a set for agent 0 and a wrong one for agent 4."""
    s = scenario([(5, 5, 0), (0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)], goals=[(9, y) for y in range(5)],
                 groups=[1, 0, 0, 0, 0])
    ev = {**_auction(0, None, None, {"0": [], "1": [2, 3, 4], "2": [1, 3, 4], "3": [1, 2, 4], "4": [1]})}
    square_1_to_4 = [(a + 1, b + 1) for a, b in K4]
    v = check_safe_sets(trace(s, still(1, 5), edges=[square_1_to_4], events=[ev]))
    assert v.count == 2 and v.details["checked"] == 5
    assert v.witness.note == "auction of group 0 records a safe set for agent 0 of group 1"
    assert v.details["sets_missing_safe_neighbours"] == 1


def test_every_auction_after_the_last_graph_is_a_defect():
    events = copy.deepcopy(GOOD_EVENTS) + [_auction(3, None, None, S_K4_MINUS_02), _auction(4, None, None, {})]
    s = check_safe_sets(square(events=events))
    assert s.count == 2
    assert s.witness.note == "auction at step 3, after the last step with a maintained graph"
    assert s.message == "step 3: auction at step 3, after the last step with a maintained graph (and 1 more)"


def test_a_safe_set_with_extras_and_omissions_names_both():
    events = copy.deepcopy(GOOD_EVENTS)
    events[1]["safe_sets"]["0"] = [1, 2]    # the definition's is [1, 3]: 2 extra, 3 missing
    events[2]["safe_sets"]["2"] = [0, 1, 3]  # the definition's is [1, 3]: 0 extra
    s = check_safe_sets(square(events=events))
    assert s.count == 2 and s.details["sets_with_unsafe_extras"] == 2 and s.details["sets_missing_safe_neighbours"] == 1
    assert s.witness.note == ("agent 0's recorded safe set [1, 2] differs from the definition's [1, 3] "
                              "(unsafe extra [2], missing [3])")
    assert (s.witness.step, s.witness.agents, s.witness.group) == (1, (0,), 0)
    assert s.witness.t == pytest.approx(0.1)
