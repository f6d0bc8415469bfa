"""Scenario model: JSON round trip and validation of every bad-input class
(the built-in scenarios' preconditions: ``test_builtin.py``)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import reference
from reference import Agent, Box, Circle, Params, Polygon, Scenario, ScenarioError

coords = st.floats(-5, 5, allow_nan=False).map(lambda x: round(x, 3))


@st.composite
def scenarios(draw, *, max_agents: int = 6, max_obstacles: int = 3) -> Scenario:
    """Valid scenarios: agents on a jittered grid (so safe and connected),
    obstacles placed away from starts and goals, arbitrary floats."""
    n = draw(st.integers(1, max_agents))
    groups = draw(st.lists(st.integers(0, 1), min_size=n, max_size=n))
    starts, goals = [], []
    for k in range(n):
        jitter = draw(st.tuples(st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)))
        starts.append((0.4 * (k % 3) + jitter[0], 0.4 * (k // 3) + jitter[1], draw(st.floats(-math.pi, math.pi))))
        goals.append((3.0 + 0.4 * (k % 3) + draw(st.floats(-0.05, 0.05)), 0.4 * (k // 3)))
    obstacles = []
    for _ in range(draw(st.integers(0, max_obstacles))):
        kind = draw(st.sampled_from(["circle", "box", "polygon"]))
        cx, cy = draw(st.floats(-3, 6)), draw(st.floats(-8, -3))
        if kind == "circle":
            obstacles.append(Circle((cx, cy), draw(st.floats(0.05, 1.0))))
        elif kind == "box":
            obstacles.append(Box((cx, cy), (cx + draw(st.floats(0.05, 1)), cy + draw(st.floats(0.05, 1)))))
        else:
            r = draw(st.floats(0.1, 1.0))
            k = draw(st.integers(3, 7))
            phase = draw(st.floats(0, 1))
            obstacles.append(Polygon(tuple((cx + r * math.cos(2 * math.pi * (i + phase) / k),
                                            cy + r * math.sin(2 * math.pi * (i + phase) / k)) for i in range(k))))
    params = Params(dt=draw(st.sampled_from([0.05, 0.1])), v_max=draw(st.floats(0.1, 1.0)),
                    gains={"lambda_p": draw(st.floats(0.1, 5))})
    agents = tuple(Agent(s, g, grp) for s, g, grp in zip(starts, goals, groups))
    return Scenario(draw(st.text("abcxyz-_", min_size=1, max_size=8)), params, agents, tuple(obstacles))


@given(scenarios())
def test_json_round_trip_is_exact(scenario: Scenario) -> None:
    text = scenario.dumps()
    again = reference.scenario_from_json(json.loads(text))
    assert again.to_json() == scenario.to_json()
    np.testing.assert_array_equal(again.starts, scenario.starts)
    np.testing.assert_array_equal(again.goals, scenario.goals)
    assert again.params == scenario.params
    assert again.obstacles == scenario.obstacles


def test_save_and_load_file(tmp_path) -> None:
    s = reference.builtin_scenario("crossing")
    reference.save_scenario(s, tmp_path / "s.json")
    assert reference.load_scenario(tmp_path / "s.json").to_json() == s.to_json()


def _base() -> dict:
    return {
        "schema": "scenario/1",
        "name": "t",
        "params": {},
        "agents": [
            {"start": [0.0, 0.0, 0.0], "goal": [2.0, 0.0], "group": 0},
            {"start": [0.0, 0.5, 0.0], "goal": [2.0, 0.5], "group": 0},
        ],
        "obstacles": [{"kind": "circle", "center": [1.0, 2.0], "radius": 0.3}],
    }


def _mutate(path: str, value) -> dict:
    data = _base()
    target = data
    keys = path.split(".")
    for key in keys[:-1]:
        target = target[int(key)] if key.isdigit() else target[key]
    last = keys[-1]
    if value is _DELETE:
        del target[int(last) if last.isdigit() else last]
    else:
        target[int(last) if last.isdigit() else last] = value
    return data


_DELETE = object()

BAD_INPUT = [
    ("missing field", "agents.0.goal", _DELETE, "agents[0].goal: missing"),
    ("missing name", "name", _DELETE, "name: missing"),
    ("wrong type", "agents.1.start", "0,0,0", "agents[1].start: expected [x, y, theta]"),
    ("wrong length", "agents.1.goal", [1.0], "agents[1].goal: expected [x, y]"),
    ("string number", "agents.0.start", [0.0, "a", 0.0], "agents[0].start[1]: expected a number"),
    ("NaN", "agents.0.start", [0.0, float("nan"), 0.0], "agents[0].start[1]: expected a finite number"),
    ("infinity", "params.dt", float("inf"), "params.dt: expected a finite number"),
    ("negative radius", "obstacles.0.radius", -0.3, "obstacles[0].radius: expected a positive radius"),
    ("zero radius", "obstacles.0.radius", 0.0, "obstacles[0].radius: expected a positive radius"),
    ("unknown kind", "obstacles.0.kind", "blob", "obstacles[0].kind: expected one of"),
    ("empty box", "obstacles.0", {"kind": "box", "min": [1, 1], "max": [1, 2]}, "obstacles[0]: max [1.0, 2.0] must exceed min"),
    ("non-convex polygon", "obstacles.0",
     {"kind": "polygon", "vertices": [[0, 3], [2, 3], [1, 3.5], [2, 4], [0, 4]]}, "not strictly convex"),
    ("degenerate polygon", "obstacles.0", {"kind": "polygon", "vertices": [[0, 3], [1, 3], [2, 3]]}, "degenerate polygon"),
    ("self-intersecting polygon", "obstacles.0",
     {"kind": "polygon", "vertices": [[math.cos(a) * 0.5, 3 + math.sin(a) * 0.5] for a in np.arange(5) * 4 * math.pi / 5]},
     "self-intersecting"),
    ("too few vertices", "obstacles.0", {"kind": "polygon", "vertices": [[0, 3], [1, 3]]}, "at least 3 vertices"),
    ("agents too close", "agents.1.start", [0.15, 0.0, 0.0], "agents[1].start: 0.15 m from agents[0], closer than 2 d_m"),
    ("agent near obstacle", "agents.1.start", [1.0, 1.65, 0.0], "agents[1].start: 0.05 m from obstacles[0], closer than d_m"),
    ("goal inside obstacle", "agents.1.goal", [1.0, 2.0], "agents[1].goal: inside obstacles[0]"),
    ("group disconnected", "agents.1.start", [0.0, 1.8, 0.0], "agents[1].group: group 0 is not connected at t = 0"),
    ("negative group", "agents.1.group", -1, "agents[1].group: expected a non-negative integer"),
    ("bad schema", "schema", "scenario/2", "schema: expected 'scenario/1'"),
    ("unknown param", "params.speed", 1.0, "params.speed: unknown parameter"),
    ("negative param", "params.sensing_radius", -1.0, "params.sensing_radius: expected a positive number"),
    ("fractional max_steps", "params.max_steps", 10.5, "params.max_steps: expected a positive integer"),
    ("no agents", "agents", [], "agents: expected at least one agent"),
]


@pytest.mark.parametrize("label,path,value,message", BAD_INPUT, ids=[b[0] for b in BAD_INPUT])
def test_bad_input_is_refused_with_field_and_problem(tmp_path, label, path, value, message) -> None:
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(_mutate(path, value)))
    with pytest.raises(ScenarioError) as info:
        reference.load_scenario(file)
    assert str(info.value).startswith(f"{file}: ")
    assert message in str(info.value)


def test_base_case_is_valid() -> None:
    assert reference.scenario_from_json(_base()).n_agents == 2


@pytest.mark.parametrize("text,message", [("{not json", "not JSON"), ("", "not JSON"), ("[1, 2]", "top level: expected an object")])
def test_not_json(tmp_path, text, message) -> None:
    file = tmp_path / "s.json"
    file.write_text(text)
    with pytest.raises(ScenarioError, match=message):
        reference.load_scenario(file)


def test_missing_file(tmp_path) -> None:
    with pytest.raises(ScenarioError, match="cannot read"):
        reference.load_scenario(tmp_path / "nope.json")
