"""A trace written by hand in the documented format (docs/trace-format.md), as a
ROS node or a C++ port would write it, read and checked."""

import json
import math

import pytest

import reference
from properties import Semantics, Status, check_trace

SCENARIO = {
    "schema": "scenario/1", "name": "handwritten", "params": {"dt": 0.1, "v_max": 10.0},
    "agents": [{"start": [0, 0, 0], "goal": [0.06, 0], "group": 0},
               {"start": [0, 1, 0], "goal": [0.06, 1], "group": 0},
               {"start": [1.0, 0.5, 3.141592653589793], "goal": [1.0, 2.0], "group": 0}],
    "obstacles": [{"kind": "circle", "center": [0.5, -1.0], "radius": 0.3}],
}

# agents 0 and 1 drive 0.03 m per period to their goals; agent 2 rests
STATES = """\
step,t,agent,x,y,theta,v,omega,goal_x,goal_y,leader
0,0.0,0,0.0,0.0,0.0,0.3,0.0,0.06,0.0,-1
0,0.0,1,0.0,1.0,0.0,0.3,0.0,0.06,1.0,0
0,0.0,2,1.0,0.5,3.141592653589793,0.0,0.0,1.0,2.0,0
1,0.1,2,1.0,0.5,3.141592653589793,0.0,0.0,1.0,2.0,-1
1,0.1,0,0.03,0.0,0.0,0.3,0.0,0.06,0.0,-1
1,0.1,1,0.03,1.0,0.0,0.3,0.0,0.06,1.0,-1
2,0.2,0,0.06,0.0,0.0,,,0.06,0.0,
2,0.2,1,0.06,1.0,0.0,,,0.06,1.0,
2,0.2,2,1.0,0.5,3.141592653589793,,,1.0,2.0,
"""

EDGES = """\
step,i,j
0,0,2
0,1,2
1,2,0
1,2,1
"""

QP = """\
step,agent,status,fallback
0,0,optimal,0
0,1,optimal,0
0,2,optimal,0
1,0,optimal,0
1,1,infeasible,1
1,2,optimal,0
"""

EVENTS = [
    {"step": 0, "kind": "planner.trigger", "group": 0, "mean_speed": 0.0},
    {"step": 0, "kind": "planner.assign", "group": 0, "leader": 0, "parents": {"1": 0, "2": 0},
     "temp_goals": {"1": [0.0, 0.0]}},
    {"step": 0, "kind": "auction", "group": 0,
     "safe_sets": {"0": [1, 2], "1": [0, 2], "2": [0, 1]}, "choices": {"0": 1, "1": 0, "2": 0},
     "bids": {"0": 1.2, "1": 1.1, "2": 1.0}, "rounds": 2, "winner": 0, "removed": [0, 1]},
    {"step": 1, "kind": "planner.end", "group": 0},
    {"step": 1, "kind": "vendor.custom", "anything": [1, 2, 3]},
]


@pytest.fixture()
def trace_dir(tmp_path):
    d = tmp_path / "ros-run"
    d.mkdir()
    (d / "scenario.json").write_text(json.dumps(SCENARIO))
    (d / "states.csv").write_text(STATES)
    (d / "edges.csv").write_text(EDGES)
    (d / "qp.csv").write_text(QP)
    (d / "events.jsonl").write_text("\n".join(json.dumps(e) for e in EVENTS) + "\n\n")
    return d


def test_handwritten_trace_is_checked_correctly(trace_dir):
    tr = reference.read_trace(trace_dir)
    by = {v.property_id: v for v in check_trace(tr)}
    # safety: agents 0 and 1 stay 1 m apart (2 is farther); obstacle: closest is agent 0 at (0.06, 0), t_2
    assert by["safety.agents"].status is Status.HOLDS and by["safety.agents"].margin == pytest.approx(0.8)
    assert by["safety.agents"].witness.agents == (0, 1)
    assert by["safety.obstacles"].margin == pytest.approx(math.hypot(0.44, 1.0) - 0.3 - 0.1)
    # proximity: a triangle at every sample (0-1 is exactly 1 m, 2 is within 1.12 m of both)
    assert by["connectivity.proximity"].margin == pytest.approx(3.0)
    # maintained: the path 0-2-1 (lambda2 = 1) after the auction removed (0, 1)
    assert by["connectivity.maintained"].status is Status.HOLDS and by["connectivity.maintained"].margin == pytest.approx(1.0)
    assert by["auction.single-removal"].status is Status.HOLDS and by["auction.single-removal"].details["removals"] == 1
    assert by["auction.safe-sets"].status is Status.HOLDS
    assert by["planner.tree"].status is Status.HOLDS
    f = by["feasibility"]
    assert f.status is Status.VIOLATED and f.margin == -1.0 and f.witness.step == 1 and f.witness.agents == (1,)
    assert f.witness.semantics is Semantics.RECORD
    g = by["goal-reaching"]  # agent 2 rests 1.5 m from its goal
    assert g.status is Status.VIOLATED and g.margin == pytest.approx(0.05 - 1.5) and g.witness.agents == (2,)
    assert by["input-bounds"].margin == pytest.approx(1 - 0.3 / 10.0)
    assert by["dynamics.consistency"].status is Status.HOLDS
    assert by["goals.swap-events"].status is Status.HOLDS
    assert by["no-deadlock"].status is Status.NOT_APPLICABLE  # two steps: shorter than the window


def test_handwritten_violations_are_found(trace_dir):
    # the auction removes (0, 1) but edges.csv also loses (1, 2) at step 1, and the leader column has a cycle
    (trace_dir / "edges.csv").write_text("step,i,j\n0,0,2\n0,1,2\n1,0,2\n")
    states = STATES.replace("0,0.0,0,0.0,0.0,0.0,0.3,0.0,0.06,0.0,-1", "0,0.0,0,0.0,0.0,0.0,0.3,0.0,0.06,0.0,2")
    (trace_dir / "states.csv").write_text(states)
    by = {v.property_id: v for v in check_trace(reference.read_trace(trace_dir))}
    r = by["auction.single-removal"]
    assert r.status is Status.VIOLATED and r.witness.step == 1 and r.witness.agents == (1, 2)
    c = by["connectivity.maintained"]
    assert c.status is Status.VIOLATED and c.witness.step == 1 and c.witness.agents == (1,)
    p = by["planner.tree"]
    assert p.status is Status.VIOLATED and p.witness.step == 0 and "no member is the root" in p.message
