"""Where ``continuity`` probes and what it solves there: the seeded sample of (step, agent) points, the random
directions of a point, and the local problem rebuilt from the trace -- integer records, the graph before the
step's auction, the heading scope."""

from __future__ import annotations

import dataclasses

import math

import numpy as np
import pytest

import reference
from falsify.continuity_qp import continuity
from properties import Continuity, Options
from reference.qp import LocalSolution, SolveStatus
from reference.qp.heading_scope import HeadingScope, HeadingScopeRule

from .builders import scenario, still, trace


def resting(n_steps, starts):
    return trace(scenario(starts, goals=[(9.0, 1.0 + k) for k in range(len(starts))]), still(n_steps, len(starts)))


THREE = [(4.0, 3.0, 0.0), (5.0, 3.0, 0.0), (4.5, 3.75, 0.0)]


@pytest.mark.parametrize("seed", range(10))
def test_a_sample_as_large_as_the_trace_probes_every_step_and_agent_once(seed):
    """Three periods and three agents, with 3 (and 5, capped at 3) steps and 3 agents asked for."""
    tr = resting(3, THREE)
    every = [(k, i) for k in range(3) for i in range(3)]
    for steps in (3, 5):
        opts = Options(seed=seed, continuity_steps=steps, continuity_agents=3)
        assert Continuity._points(tr, opts) == every


def test_the_sample_is_the_same_for_the_same_seed():
    tr = resting(60, THREE)
    opts = Options(seed=11, continuity_steps=5, continuity_agents=1)
    first = Continuity._points(tr, opts)
    assert Continuity._points(tr, opts) == first and len(first) == 5 and first[0][0] == 0
    assert len({k for k, _ in first}) == 5


def _recording(calls):
    def solve(problem):
        calls.append((problem.agent, problem.pose.copy()))
        return LocalSolution(u=np.array([0.5, 0.0]), status=SolveStatus.OPTIMAL)

    return solve


def test_the_random_directions_of_a_point_are_seeded_by_seed_step_and_agent():
    """Point (2, 1), seed 5: the directions are the normalised standard normal draws of the generator seeded with
    seed + 7919 k + i = 15844 (a finding replays from the seed), each probed at the radius 1e-3."""
    tr = resting(3, THREE)
    calls: list = []
    opts = Options(seed=5, continuity_points=((0, 0), (2, 1)), continuity_random_directions=3)
    continuity(_recording(calls)).check(tr, opts)
    draws = np.random.default_rng(15844).normal(size=(3, 3))
    expected = 1e-3 * draws / np.linalg.norm(draws, axis=1, keepdims=True)
    probed = np.array([pose - tr.poses[2, 1] for agent, pose in calls[-3:]])
    assert [agent for agent, _ in calls[-3:]] == [1, 1, 1]
    assert np.allclose(probed, expected, rtol=0, atol=1e-12)
    assert np.allclose(np.linalg.norm(probed, axis=1), 1e-3, rtol=1e-9, atol=0)
    alone: list = []
    continuity(_recording(alone)).check(tr, opts.replace(continuity_points=((2, 1),)))
    assert np.array_equal(np.array([p for _, p in alone[-3:]]), np.array([p for _, p in calls[-3:]]))


def _integer_trace(columns=None):
    """Agents at (4, 3) and (5, 3), goals (9, 3) and (9, 4), all recorded as integers; two periods at rest."""
    s = scenario([(4, 3, 0), (5, 3, 0)], goals=[(9, 3), (9, 4)])
    poses = np.array([[[4, 3, 0], [5, 3, 0]]] * 3)
    goals = np.array([[[9, 3], [9, 4]]] * 3)
    return reference.Trace(scenario=s, t=np.arange(3) * 0.1, poses=poses, controls=np.zeros((2, 2, 2), dtype=int),
                           goals=goals, columns=columns or {})


def test_integer_poses_are_moved_by_the_fractional_probe():
    make = continuity().problem_factory(_integer_trace(), Options(), 1)
    assert make(np.array([0.5, -0.25, 0.125]), 0).pose.tolist() == [4.5, 2.75, 0.125]
    assert make(np.array([2.0**-30, 0.0, 0.0]), 1).pose.tolist() == [5.0 + 2.0**-30, 3.0, 0.0]


def test_a_fractional_temporary_goal_replaces_an_integer_goal_whole():
    nan = math.nan
    cols = {"temp_goal_x": np.array([[5.5, nan]] * 3), "temp_goal_y": np.array([[2.25, nan]] * 3)}
    make = continuity().problem_factory(_integer_trace(cols), Options(), 1)
    assert make(np.zeros(3), 0).goal.tolist() == [5.5, 2.25]
    assert make(np.zeros(3), 1).goal.tolist() == [9.0, 4.0]


def test_integer_controls_give_the_solver_float_neighbour_controls():
    p = continuity().problem_factory(_integer_trace(), Options(), 1)(np.zeros(3), 0)
    assert p.neighbour_ids.tolist() == [1]
    assert p.neighbour_controls.dtype == np.float64 and p.neighbour_controls.tolist() == [[0.0, 0.0]]
    assert p.u_prev.dtype == np.float64 and p.u_prev.tolist() == [0.0, 0.0]


def test_the_graph_before_the_auction_is_the_recorded_one_plus_the_removed_edge_not_every_pair():
    """Three agents pairwise within R_s; edges.csv keeps (1, 2) throughout and step 1's auction removed (0, 1):
    step 1's QPs ran on {(0, 1), (1, 2)} -- agent 0 connected to agent 1 only, agent 1 to both."""
    ev = [{"step": 1, "kind": "auction", "group": 0, "safe_sets": {}, "choices": {}, "bids": {}, "rounds": 1,
           "winner": 0, "removed": [0, 1]}]
    tr = trace(scenario(THREE, goals=[(9, 1), (9, 2), (9, 3)]), still(3, 3), edges=[[(1, 2)]] * 3, events=ev)
    conn = [[continuity().problem_factory(tr, Options(), k)(np.zeros(3), i).n_connected for i in range(3)]
            for k in range(3)]
    assert conn == [[0, 1, 1], [1, 2, 1], [0, 1, 1]]
    assert continuity().problem_factory(tr, Options(), 1)(np.zeros(3), 0).neighbour_ids.tolist() == [1, 2]


def test_the_heading_scope_option_reaches_the_rebuilt_problem():
    """Neighbour 1 m away: outside a 0.5 m heading radius, so its heading row (3e) is out of scope."""
    tr = resting(3, [(4.0, 3.0, 0.0), (5.0, 3.0, 0.0)])
    scoped = Options(heading_scope=HeadingScopeRule(HeadingScope.RADIUS, radius=0.5))
    printed = Options(heading_scope=HeadingScopeRule(HeadingScope.ALL))
    assert continuity().problem_factory(tr, scoped, 1)(np.zeros(3), 0).agent_heading_active.tolist() == [False]
    assert continuity().problem_factory(tr, printed, 1)(np.zeros(3), 0).agent_heading_active.tolist() == [True]
    # without the option: the scope the trace records among its readings, else the default reading's (0.5 m)
    assert continuity().problem_factory(tr, Options(), 1)(np.zeros(3), 0).agent_heading_active.tolist() == [False]
    recorded = dataclasses.replace(tr, summary={"readings": {"heading_scope": "all"}})
    assert continuity().problem_factory(recorded, Options(), 1)(np.zeros(3), 0).agent_heading_active.tolist() == [True]
    wide = dataclasses.replace(tr, summary={"readings": {"heading_scope": "radius", "heading_radius": 1.5}})
    assert continuity().problem_factory(wide, Options(), 1)(np.zeros(3), 0).agent_heading_active.tolist() == [True]
