"""What conformance compares, at the edges of each comparison
(falsify.conformance.observation): tolerances exactly at their bound and
per agent, which agent a difference names, the values and counts it
carries, and how a trace's columns and events are read."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from falsify.conformance.observation import Aspect, Difference, differences, observe

from .test_observation import BASE, GOALS, PARAMS, decision, obs

# the position tolerance of goals and QP goals: 1e-7 (1 + max |coordinate|) per agent
TOL = 1e-7


def _goal_difference(found: list[Difference], aspect: Aspect) -> Difference | None:
    return next((d for d in found if d.aspect is aspect), None)


@pytest.mark.parametrize("aspect", [Aspect.GOALS, Aspect.QP_GOALS])
def test_a_goal_exactly_at_the_position_tolerance_conforms(aspect):
    """A goal at the origin tolerates exactly 1e-7 m; 1.5e-7 m is a difference."""
    at_origin = np.array([[0.0, 0.0], *GOALS[1:]])
    for offset, differs in ((TOL, False), (1.5 * TOL, True)):
        other = at_origin + [[offset, 0.0], [0.0, 0.0], [0.0, 0.0]]
        if aspect is Aspect.GOALS:           # the candidate's goal sets the scale
            found = differences(decision(BASE, goals=other), obs(BASE, goals=at_origin), PARAMS, 1e-3)
        else:                                # the reference's temporary goal sets the scale
            found = differences(decision(BASE, qp_goals=at_origin), obs(BASE, qp_goals=other), PARAMS, 1e-3)
        d = _goal_difference(found, aspect)
        assert (d is not None) is differs, (offset, found)
        if differs:
            assert d.agent == 0 and d.gap == pytest.approx(1.5 * TOL, rel=1e-12) and d.items == 1


@pytest.mark.parametrize("aspect", [Aspect.GOALS, Aspect.QP_GOALS])
def test_each_goal_has_its_own_scale(aspect):
    """Agent 2's goal 1000 m out does not widen agent 0's tolerance at the origin."""
    goals = np.array([[0.0, 0.0], [3.0, 1.0], [1000.0, 0.0]])
    moved = goals + [[5e-7, 0.0], [0.0, 0.0], [0.0, 0.0]]
    if aspect is Aspect.GOALS:
        found = differences(decision(BASE, goals=moved), obs(BASE, goals=goals), PARAMS, 1e-3)
    else:
        found = differences(decision(BASE, qp_goals=goals), obs(BASE, qp_goals=moved), PARAMS, 1e-3)
    d = _goal_difference(found, aspect)
    assert d is not None and d.agent == 0 and d.items == 1


def test_a_goal_difference_carries_both_goals_its_gap_and_count():
    theirs = GOALS + [[0.0, 0.0], [0.25, 0.0], [0.0, -0.5]]
    (d,) = differences(decision(BASE, goals=GOALS), obs(BASE, goals=theirs), PARAMS, 1e-3)
    assert (d.aspect, d.agent, d.candidate, d.reference, d.items) == (Aspect.GOALS, 1, [3.25, 1.0], [3.0, 1.0], 2)
    assert d.gap == pytest.approx(0.25)


def test_the_agent_named_is_the_one_with_the_largest_control_gap_not_the_last():
    moved = np.array(BASE) + [[0.03, 0.0], [0.0, 0.01], [0.0, 0.0]]
    (d,) = differences(decision(BASE), obs(moved), PARAMS, 1e-3)
    assert (d.agent, d.items) == (0, 2) and d.gap == pytest.approx(0.03)


def test_an_edge_difference_counts_the_edges_on_both_sides():
    theirs = frozenset({(0, 1), (0, 2), (1, 2)})
    (d,) = differences(decision(BASE, edges=[[0, 1], [2, 3]]), obs(BASE, edges=theirs), PARAMS, 1e-3)
    assert (d.candidate, d.reference) == ([[0, 2], [1, 2]], [[2, 3]])
    assert d.gap == 3.0 and isinstance(d.gap, float) and d.items == 3


def test_a_leader_difference_counts_the_agents_that_differ():
    (d,) = differences(decision(BASE, leaders=[-1, 0, 0]), obs(BASE, leaders=[-1, 2, 1]), PARAMS, 1e-3)
    assert (d.agent, d.candidate, d.reference) == (1, 2, 0)
    assert d.gap == 2.0 and isinstance(d.gap, float) and d.items == 2 and isinstance(d.items, int)


@pytest.fixture(scope="module")
def trace() -> reference.Trace:
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "three", "params": {},
        "agents": [{"start": [0, 0, 0], "goal": [1, 0], "group": 0},
                   {"start": [0.3, 0, 0], "goal": [1, 1], "group": 0},
                   {"start": [0.6, 0, 0], "goal": [1, 2], "group": 0}], "obstacles": []})
    return reference.simulate(s, reference.make_controller("hierarchical", s, solver="daqp"), steps=3)


def _with(trace: reference.Trace, **changes) -> reference.Trace:
    return reference.Trace(**{**trace.__dict__, **changes})


def test_a_missing_leader_reads_as_minus_one_and_leaders_are_integers(trace):
    leader = np.array(trace.columns["leader"], dtype=float, copy=True)
    leader[1] = [np.nan, 0.0, 1.0]
    o = observe(_with(trace, columns={**trace.columns, "leader": leader}), 1)
    assert o.leaders.tolist() == [-1, 0, 1] and o.leaders.dtype.kind == "i"


def test_qp_goals_need_both_coordinates(trace):
    only_x = {k: v for k, v in trace.columns.items() if k != "temp_goal_y"}
    assert observe(_with(trace, columns=only_x), 1).qp_goals is None
    only_y = {k: v for k, v in trace.columns.items() if k != "temp_goal_x"}
    assert observe(_with(trace, columns=only_y), 1).qp_goals is None


def test_the_events_of_a_step_are_the_ones_recorded_for_it(trace):
    events = ({"step": 0, "kind": "auction", "group": 0}, {"step": 1, "kind": "goal_swap", "agents": [0, 1]},
              {"step": 1, "kind": "auction", "group": 1}, {"step": 2, "kind": "auction", "group": 0})
    o = observe(_with(trace, events=events), 1)
    assert o.events == events[1:3]
    assert observe(_with(trace, events=None), 1).events == ()
    assert observe(_with(trace, events=()), 2).events == ()


def test_a_trace_without_recorded_leaders_or_temporary_goals_observes_none(trace):
    o = observe(_with(trace, columns={}), 2)
    assert o.leaders is None and o.qp_goals is None
    assert math.isfinite(float(o.controls.sum()))
