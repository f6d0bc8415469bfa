"""What conformance compares (falsify.conformance.observation): hand-built
decisions against hand-built observations, every aspect and its boundary."""

from __future__ import annotations

import numpy as np
import pytest

import reference
from falsify.conformance.observation import Aspect, Observation, control_gaps, differences, observe

PARAMS = reference.Params(v_max=0.3, omega_max=2.0)
GOALS = np.array([[3.0, 0.0], [3.0, 1.0], [-2.0, 4.0]])


def obs(controls, *, goals=GOALS, edges=None, leaders=None, qp_goals=None) -> Observation:
    return Observation(5, np.asarray(controls, float), np.asarray(goals, float), edges,
                       None if leaders is None else np.asarray(leaders), None if qp_goals is None else np.asarray(qp_goals, float))


def decision(controls, *, goals=GOALS, edges=None, leaders=None, qp_goals=None) -> reference.Decision:
    columns = {} if qp_goals is None else {"temp_goal_x": np.asarray(qp_goals)[:, 0], "temp_goal_y": np.asarray(qp_goals)[:, 1]}
    return reference.Decision(controls=np.asarray(controls, float), goals=None if goals is None else np.asarray(goals),
                              maintained_edges=None if edges is None else np.asarray(edges),
                              leaders=None if leaders is None else np.asarray(leaders), columns=columns)


BASE = [[0.1, 0.5], [0.2, -0.5], [0.0, 1.0]]


def test_equal_decisions_do_not_differ():
    assert differences(decision(BASE), obs(BASE), PARAMS, 1e-3) == []


def test_a_control_difference_exactly_at_the_tolerance_conforms_and_just_above_does_not():
    moved = np.array(BASE)
    moved[2, 1] += 0.25  # exactly representable: 1.25 - 1.0 = 0.25
    assert differences(decision(BASE), obs(moved), PARAMS, 0.25) == []
    (d,) = differences(decision(BASE), obs(moved), PARAMS, 0.2499)
    assert d.aspect is Aspect.CONTROLS and d.agent == 2 and d.gap == pytest.approx(0.25) and d.items == 1


def test_the_most_different_agent_is_named_and_every_agent_over_the_tolerance_counted():
    moved = np.array(BASE) + [[0.01, 0.0], [0.0, 0.03], [0.0, 0.0]]
    (d,) = differences(decision(BASE), obs(moved), PARAMS, 1e-3)
    assert d.agent == 1 and d.items == 2 and d.gap == pytest.approx(0.03)
    assert d.candidate == [0.2, -0.47] and d.reference == [0.2, -0.5]


def test_the_reference_is_clipped_to_the_input_box_before_comparing():
    # the simulator applies clipped controls; a reference asking for 0.5 m/s applies 0.3
    want = [[0.5, 3.0], *BASE[1:]]
    applied = [[0.3, 2.0], *BASE[1:]]
    assert differences(decision(want), obs(applied), PARAMS, 1e-9) == []
    gaps = control_gaps(decision(want), obs(applied), PARAMS)
    assert gaps.tolist() == [0.0, 0.0, 0.0]


def test_settled_agents_are_not_reported():
    moved = np.array(BASE)
    moved[0, 0] = -0.1
    assert differences(decision(BASE), obs(moved), PARAMS, 1e-3, settled=frozenset({0})) == []
    assert differences(decision(BASE), obs(moved), PARAMS, 1e-3, settled=frozenset({1}))[0].agent == 0


def test_a_swapped_goal_is_a_goal_difference_of_both_agents():
    swapped = GOALS[[1, 0, 2]]
    (d,) = differences(decision(BASE), obs(BASE, goals=swapped), PARAMS, 1e-3)
    assert d.aspect is Aspect.GOALS and d.agent == 0 and d.items == 2 and d.gap == pytest.approx(1.0)
    # rounding of the trace's numbers is no difference
    assert differences(decision(BASE), obs(BASE, goals=GOALS + 1e-9), PARAMS, 1e-3) == []


def test_edges_are_compared_as_sets_and_only_when_both_sides_have_them():
    mine, theirs = [[0, 1], [1, 2]], frozenset({(0, 1), (0, 2)})
    (d,) = differences(decision(BASE, edges=mine), obs(BASE, edges=theirs), PARAMS, 1e-3)
    assert d.aspect is Aspect.MAINTAINED_EDGES and d.agent is None
    assert d.candidate == [[0, 2]] and d.reference == [[1, 2]] and d.items == 2
    assert differences(decision(BASE, edges=mine), obs(BASE), PARAMS, 1e-3) == []
    assert differences(decision(BASE, edges=[[1, 2], [0, 1]]), obs(BASE, edges=frozenset({(0, 1), (1, 2)})),
                       PARAMS, 1e-3) == []


def test_leaders_and_qp_goals_are_compared_where_recorded():
    (d,) = differences(decision(BASE, leaders=[-1, 0, 0]), obs(BASE, leaders=[-1, 0, 1]), PARAMS, 1e-3)
    assert d.aspect is Aspect.LEADERS and d.agent == 2 and d.candidate == 1 and d.reference == 0
    qp = GOALS.copy()
    moved = qp.copy()
    moved[1] = [0.5, 0.5]
    (d,) = differences(decision(BASE, qp_goals=qp), obs(BASE, qp_goals=moved), PARAMS, 1e-3)
    assert d.aspect is Aspect.QP_GOALS and d.agent == 1
    assert differences(decision(BASE, qp_goals=qp), obs(BASE), PARAMS, 1e-3) == []


def test_every_differing_aspect_is_listed():
    moved = np.array(BASE)
    moved[1, 0] = 0.3
    found = differences(decision(BASE, leaders=[-1, 0, 0], edges=[[0, 1]]),
                        obs(moved, goals=GOALS[[1, 0, 2]], leaders=[-1, 0, 1], edges=frozenset()), PARAMS, 1e-3)
    assert [d.aspect for d in found] == [Aspect.CONTROLS, Aspect.GOALS, Aspect.MAINTAINED_EDGES, Aspect.LEADERS]


def test_observe_reads_each_aspect_off_a_trace():
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "three", "params": {},
        "agents": [{"start": [0, 0, 0], "goal": [1, 0], "group": 0},
                   {"start": [0.3, 0, 0], "goal": [1, 1], "group": 0},
                   {"start": [0.6, 0, 0], "goal": [1, 2], "group": 0}], "obstacles": []})
    trace = reference.simulate(s, reference.make_controller("hierarchical", s, solver="daqp"), steps=3)
    o = observe(trace, 1)
    assert o.step == 1 and np.array_equal(o.controls, trace.controls[1])
    assert o.edges == frozenset(map(tuple, trace.edges[1].tolist()))
    assert o.leaders.tolist() == [-1, -1, -1] and o.qp_goals.shape == (3, 2)
    bare = reference.Trace(**{**trace.__dict__, "edges": None, "columns": {}})
    o = observe(bare, 1)
    assert o.edges is None and o.leaders is None and o.qp_goals is None


def test_a_difference_reads_as_its_aspect_agent_and_both_values():
    d = differences(decision(BASE, edges=[[1, 2]]), obs(BASE, edges=frozenset({(0, 2)})), PARAMS, 1e-3)[0]
    assert d.describe() == "maintained_edges: candidate [[0, 2]] vs reference [[1, 2]]"
    moved = np.array(BASE)
    moved[1, 1] = -0.25
    (c,) = differences(decision(BASE), obs(moved), PARAMS, 1e-3)
    assert c.describe() == "controls: agent 1: candidate [0.2, -0.25] vs reference [0.2, -0.5]"
    assert c.to_json() == {"aspect": "controls", "agent": 1, "candidate": [0.2, -0.25], "reference": [0.2, -0.5],
                           "gap": 0.25, "items": 1}


def test_the_position_tolerance_scales_with_the_largest_coordinate_of_each_goal():
    """1e-7 (1 + max |coordinate|): a goal at x = 1000 m tolerates 1.001e-4 m --
    not the 1e-7 m its y = 0 would give."""
    far = np.array([[1000.0, 0.0], [3.0, 1.0], [-2.0, 4.0]])
    off = far + [[0.0, 5e-5], [0.0, 0.0], [0.0, 0.0]]
    assert differences(decision(BASE, goals=far), obs(BASE, goals=off), PARAMS, 1e-3) == []
    assert differences(decision(BASE, qp_goals=far), obs(BASE, qp_goals=off), PARAMS, 1e-3) == []
    beyond = far + [[0.0, 2e-4], [0.0, 0.0], [0.0, 0.0]]
    (g,) = differences(decision(BASE, goals=far), obs(BASE, goals=beyond), PARAMS, 1e-3)
    assert g.aspect is Aspect.GOALS and g.agent == 0 and g.gap == pytest.approx(2e-4)


def test_a_qp_goal_difference_carries_both_goals_its_gap_and_count():
    qp = GOALS.copy()
    moved = qp + [[0.0, 0.0], [0.5, -0.5], [0.0, 0.25]]
    (d,) = differences(decision(BASE, qp_goals=qp), obs(BASE, qp_goals=moved), PARAMS, 1e-3)
    assert (d.agent, d.candidate, d.reference, d.gap, d.items) == (1, [3.5, 0.5], [3.0, 1.0], 0.5, 2)


def test_qp_goals_with_any_missing_entry_are_not_compared():
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "two", "params": {},
        "agents": [{"start": [0, 0, 0], "goal": [1, 0], "group": 0},
                   {"start": [0.3, 0, 0], "goal": [1, 1], "group": 0}], "obstacles": []})
    trace = reference.simulate(s, reference.make_controller("hierarchical", s, solver="daqp"), steps=2)
    x = np.array(trace.columns["temp_goal_x"], dtype=float, copy=True)
    x[1, 0] = np.nan
    partial = reference.Trace(**{**trace.__dict__, "columns": {**trace.columns, "temp_goal_x": x}})
    assert observe(partial, 1).qp_goals is None
    assert observe(partial, 0).qp_goals is not None
