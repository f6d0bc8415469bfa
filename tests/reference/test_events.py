"""The trace events as records (reference.events): every kind through its JSON
and back, the layout of events.jsonl unchanged (lines written by the
controller before the records existed), and the simulator's conversion."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference
from reference.controller import Decision
from reference.events import (EVENT_TYPES, AssignEvent, AuctionEvent, EndReason, EventKind, JoinEvent, ModeEndEvent,
                              SwapEvent, TriggerEvent, event_from_json, event_json)
from reference.json_numbers import json_text

GOLDEN = Path(__file__).parent / "data" / "events-golden.jsonl"

EXAMPLES = [
    JoinEvent(((1, 4), (0, 2))),
    JoinEvent(()),
    SwapEvent((0, 3), ((2.01, 0.39), (-2.4, 1e-17))),
    TriggerEvent(2, 0.018845489497741112),
    TriggerEvent(0, math.inf),
    AssignEvent(0, 4, ((3, 4), (2, 3), (1, 3), (0, 1)), ((3, (-0.35, -0.53)), (4, (1.0, 2.0)))),
    AssignEvent(1, 5, (), ()),
    ModeEndEvent(1, EndReason.SPEED_RECOVERED),
    ModeEndEvent(0, EndReason.TIMEOUT),
    AuctionEvent(0, ((0, ()), (1, (2, 3)), (2, (1,)), (3, (1,))), ((0, None), (1, 2), (2, 1), (3, 1)),
                 ((0, -1.0), (1, 1.0100000000000002), (2, 1.01), (3, 1.0)), 4, 1, (1, 2)),
    AuctionEvent(1, ((5, ()),), ((5, None),), ((5, -1.0),), 0, None, None),
]


@pytest.mark.parametrize("event", EXAMPLES, ids=lambda e: e.kind.value)
def test_every_kind_goes_through_its_json_and_back(event):
    data = event.to_json()
    assert data["kind"] == event.kind.value and next(iter(data)) == "kind"
    assert event_from_json(data) == event
    line = json_text({"step": 7, **data})
    back = event_from_json(json.loads(line))
    assert back == event and type(back) is type(event)
    assert json_text({"step": 7, **back.to_json()}) == line


def test_the_examples_cover_every_kind_and_each_kind_has_its_record():
    assert {e.kind for e in EXAMPLES} == set(EventKind)
    assert {kind: t.kind for kind, t in EVENT_TYPES.items()} == {kind: kind for kind in EventKind}
    assert [k.value for k in EventKind] == ["graph.join", "goal.swap", "planner.trigger", "planner.assign",
                                            "planner.end", "auction"]


def test_the_json_layout_of_each_kind():
    auction, swap, assign = EXAMPLES[-2], EXAMPLES[2], EXAMPLES[5]
    assert json_text(auction.to_json()) == (
        '{"kind": "auction", "group": 0, "safe_sets": {"0": [], "1": [2, 3], "2": [1], "3": [1]}, '
        '"choices": {"0": null, "1": 2, "2": 1, "3": 1}, "bids": {"0": -1.0, "1": 1.0100000000000002, "2": 1.01, '
        '"3": 1.0}, "rounds": 4, "winner": 1, "removed": [1, 2]}')
    assert json_text(swap.to_json()) == '{"kind": "goal.swap", "agents": [0, 3], "goals": [[2.01, 0.39], [-2.4, 1e-17]]}'
    assert json_text(assign.to_json()) == (
        '{"kind": "planner.assign", "group": 0, "leader": 4, "parents": {"3": 4, "2": 3, "1": 3, "0": 1}, '
        '"temp_goals": {"3": [-0.35, -0.53], "4": [1.0, 2.0]}}')
    assert json_text(EXAMPLES[0].to_json()) == '{"kind": "graph.join", "edges": [[1, 4], [0, 2]]}'
    assert json_text(EXAMPLES[7].to_json()) == '{"kind": "planner.end", "group": 1, "reason": "speed_recovered"}'
    # non-finite numbers through the one codec (reference.json_numbers)
    assert EXAMPLES[4].to_json()["mean_speed"] == "inf"
    assert TriggerEvent(0, math.nan).to_json()["mean_speed"] is None
    assert math.isnan(event_from_json({"kind": "planner.trigger", "group": 0, "mean_speed": None}).mean_speed)


def test_lines_written_before_the_records_read_and_write_unchanged():
    """Lines of events.jsonl of hierarchical runs (an obstacle field, the
    apartment) as the controller wrote them when its events were dicts."""
    lines = GOLDEN.read_text(encoding="utf-8").splitlines()
    kinds = set()
    for line in lines:
        data = json.loads(line)
        event = event_from_json(data)
        kinds.add(event.kind)
        assert json_text({"step": data["step"], **event.to_json()}) == line
    assert kinds == set(EventKind)
    events = [event_from_json(json.loads(line)) for line in lines]
    first = events[0]
    assert isinstance(first, AuctionEvent) and first.group == 0 and first.removed == (0, 1) and first.winner == 0
    assert first.safe_sets[0] == (0, (1, 2, 3, 4)) and first.bids[0] == (0, 1.0100000000000002)
    lonely = events[1]
    assert lonely.safe_sets == ((5, ()),) and lonely.choices == ((5, None),) and lonely.bids == ((5, -1.0),)
    assert lonely.winner is None and lonely.removed is None and lonely.rounds == 0
    assert events[3] == TriggerEvent(1, 0.018845489497741112)
    assert events[5] == ModeEndEvent(1, EndReason.SPEED_RECOVERED)
    assert events[6] == JoinEvent(((1, 4),))
    assert events[9] == SwapEvent((0, 1), ((2.01, 0.39), (2.4, 0.03)))
    tree = events[-1]
    assert isinstance(tree, AssignEvent) and tree.leader == 4
    assert tree.parents == ((3, 4), (2, 3), (1, 3), (0, 1))  # the follower tree's order, not sorted
    assert tree.temp_goals[0] == (3, (-0.35218884231486447, -0.531865987228301))


@given(st.lists(st.floats(allow_nan=False), min_size=4, max_size=4), st.integers(0, 50), st.integers(0, 50))
def test_swap_goals_of_any_finite_or_infinite_value_survive_the_file(xs, i, j):
    event = SwapEvent((i, j), ((xs[0], xs[1]), (xs[2], xs[3])))
    assert event_from_json(json.loads(json_text(event.to_json()))) == event


@pytest.mark.parametrize("data, message", [
    ({"kind": "vendor.custom", "anything": [1]}, "unknown event kind 'vendor.custom'"),
    ({"group": 0}, "unknown event kind None"),
    ({"kind": "planner.end", "group": 0}, "planner.end event: malformed"),
    ({"kind": "planner.end", "group": 0, "reason": "bored"}, "planner.end event: malformed"),
    ({"kind": "goal.swap", "agents": [0], "goals": [[0, 0], [1, 1]]}, "goal.swap event: malformed"),
    ({"kind": "auction", "group": 0, "safe_sets": [], "choices": {}, "bids": {}, "rounds": 1, "winner": None,
      "removed": None}, "auction event: malformed"),
])
def test_what_is_not_an_event_of_its_kind_is_refused(data, message):
    with pytest.raises(ValueError, match=message):
        event_from_json(data)


class _Scripted:
    """Holds still and reports one record and one JSON object per step."""

    def __init__(self, n: int) -> None:
        self.n = n

    def step(self, state: reference.State) -> Decision:
        return Decision(controls=np.zeros((self.n, 2)),
                        events=(TriggerEvent(0, 0.5 * state.step), {"kind": "vendor.custom", "step_seen": state.step}))


def test_the_simulator_writes_records_and_mappings_alike(tmp_path):
    scenario = reference.builtin_scenario("crossing")
    trace = reference.simulate(scenario, _Scripted(scenario.n_agents), steps=3)
    assert trace.events == tuple(e for k in range(3) for e in (
        {"step": k, "kind": "planner.trigger", "group": 0, "mean_speed": 0.5 * k},
        {"step": k, "kind": "vendor.custom", "step_seen": k}))
    back = reference.read_trace(reference.write_trace(trace, tmp_path / "t"))
    assert back.events == trace.events
    assert event_from_json(back.events[2]) == TriggerEvent(0, 0.5)
    assert event_json(TriggerEvent(1, 0.25)) == {"kind": "planner.trigger", "group": 1, "mean_speed": 0.25}
    assert event_json({"kind": "x"}) == {"kind": "x"}
