"""The heading-barrier scope (A38): which rows (3c), (3e) are imposed, decided
through the step's DecisionLog."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from reference.decisions import DecisionKind, DecisionLog
from reference.qp.build import local_problems
from reference.qp.heading_scope import HeadingScope, HeadingScopeRule, heading_masks, heading_masks_all

POSE = np.array([0.0, 0.0, 0.0])
# obstacle points: 0.4 m dead ahead; 0.8 m to the left (exactly 90 degrees); 0.3 m behind
OBSTACLES = np.array([[0.4, 0.0], [0.0, 0.8], [-0.3, 0.0]])
# neighbours: 0.6 m at 45 degrees; 1.2 m ahead
NEIGHBOURS = np.array([[0.6 / math.sqrt(2), 0.6 / math.sqrt(2)], [1.2, 0.0]])


def _masks(rule, log=None):
    return heading_masks(rule, 7, POSE, np.array([0, 1, 2]), OBSTACLES, np.array([3, 5]), NEIGHBOURS, log)


def test_all_imposes_every_row():
    obs, nb = _masks(HeadingScopeRule(HeadingScope.ALL))
    assert obs.tolist() == [True, True, True] and nb.tolist() == [True, True]


def test_the_rule_defaults_to_the_default_reading():
    from reference.readings import DEFAULT

    rule = HeadingScopeRule()
    assert (rule.scope.value, rule.radius) == (DEFAULT["heading_scope"], DEFAULT["heading_radius"])


def test_radius_keeps_what_is_within_it():
    """Distances 0.4, 0.8, 0.3 (obstacles) and 0.6, 1.2 (agents) against 0.5 m."""
    obs, nb = _masks(HeadingScopeRule(HeadingScope.RADIUS, radius=0.5))
    assert obs.tolist() == [True, False, True] and nb.tolist() == [False, False]
    obs, nb = _masks(HeadingScopeRule(HeadingScope.RADIUS, radius=1.0))
    assert obs.tolist() == [True, True, True] and nb.tolist() == [True, False]


def test_cone_keeps_what_is_ahead():
    """Bearings 0, 90 and 180 degrees (obstacles), 45 and 0 degrees (agents)."""
    obs, nb = _masks(HeadingScopeRule(HeadingScope.CONE, cone=math.pi / 3))
    assert obs.tolist() == [True, False, False] and nb.tolist() == [True, True]
    obs, nb = _masks(HeadingScopeRule(HeadingScope.CONE, cone=math.pi / 8))
    assert nb.tolist() == [False, True]


def test_a_row_on_the_boundary_is_a_recorded_near_tie_and_can_be_forced():
    """The obstacle at exactly 90 degrees is on the boundary of a pi/2 cone:
    in scope (<=), recorded with the other branch, which a forced log takes."""
    log = DecisionLog()
    obs, _ = _masks(HeadingScopeRule(HeadingScope.CONE, cone=math.pi / 2), log)
    assert obs.tolist() == [True, True, False]
    ties = [r for r in log.near_ties if r.test == "heading_cone"]
    assert [(r.kind, r.subject, r.chosen, r.alternatives) for r in ties] == [
        (DecisionKind.OBSTACLE, (7, 1), True, (False,))]
    forced = DecisionLog(forced={ties[0].key: False})
    obs, _ = _masks(HeadingScopeRule(HeadingScope.CONE, cone=math.pi / 2), forced)
    assert obs.tolist() == [True, False, False]
    assert forced.records[0].forced


def test_every_test_is_in_the_log():
    log = DecisionLog(record_all=True)
    _masks(HeadingScopeRule(HeadingScope.RADIUS, radius=0.5), log)
    got = {(r.kind.value, r.subject): (r.chosen, round(r.margin, 12)) for r in log.records}
    assert got == {("obstacle", (7, 0)): (True, 0.1), ("obstacle", (7, 1)): (False, 0.3),
                   ("obstacle", (7, 2)): (True, 0.2), ("neighbour", (7, 3)): (False, 0.1),
                   ("neighbour", (7, 5)): (False, 0.7)}


@pytest.mark.parametrize("kwargs, message", [({"radius": 0.0}, "heading_radius"), ({"cone": 4.0}, "heading_cone")])
def test_bad_constants_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        HeadingScopeRule(HeadingScope.RADIUS, **kwargs)


def test_local_problems_carry_the_masks_in_neighbour_order():
    scenario = reference.builtin_scenario("crossing")
    poses = scenario.starts
    n = scenario.n_agents
    rule = HeadingScopeRule(HeadingScope.RADIUS, radius=0.35)
    problems = local_problems(scenario, poses, np.zeros((n, 2)), np.zeros((n, 2)), scenario.goals, heading_scope=rule)
    for p in problems:
        dist = np.linalg.norm(p.neighbour_poses[:, :2] - p.pose[:2], axis=1)
        assert p.agent_heading_active.tolist() == (dist <= 0.35).tolist()
    assert any(p.heading_masked for p in problems)
    controller = reference.make_controller("cbfqp", scenario, heading_scope="radius", heading_radius=0.35)
    decision = controller.step(reference.State(0, 0.0, poses.copy(), np.zeros((n, 2))))
    assert [p.agent_heading_active.tolist() for p in decision.problems] == \
        [p.agent_heading_active.tolist() for p in problems]


def test_the_rule_named_by_options_or_readings():
    assert HeadingScopeRule.from_values({}) is None
    assert HeadingScopeRule.from_values({"heading_scope": "all", "theta_thr": 0.5}) == HeadingScopeRule(HeadingScope.ALL)
    rule = HeadingScopeRule.from_values({"heading_scope": "radius", "heading_radius": 1.5})
    assert (rule.scope, rule.radius, rule.cone) == (HeadingScope.RADIUS, 1.5, math.pi / 2)
    with pytest.raises(ValueError):
        HeadingScopeRule.from_values({"heading_scope": "custom"})


def _rows(rng, n, per_agent):
    """Rows (agents, ids, targets) of ``n`` agents, some targets exactly 0.5 m
    away along an axis or exactly at the agent (near-ties and q = 0)."""
    counts = rng.integers(0, per_agent + 1, n)
    agents = np.repeat(np.arange(n), counts)
    ids = np.concatenate([np.sort(rng.choice(20, c, replace=False)) for c in counts]).astype(int)
    offsets = rng.uniform(-1.0, 1.0, (len(agents), 2))
    special = rng.integers(0, 4, len(agents))
    offsets[special == 1] = [0.5, 0.0]
    offsets[special == 2] = [0.0, 0.0]
    return agents, ids, offsets


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 6),
       scope=st.sampled_from([HeadingScope.RADIUS, HeadingScope.CONE, HeadingScope.ALL]),
       record_all=st.booleans())
@settings(max_examples=60, deadline=None)
def test_all_agents_at_once_is_agent_by_agent(seed, n, scope, record_all):
    """heading_masks_all: the masks and decision records of heading_masks
    called agent by agent, bit for bit and in the same order."""
    rng = np.random.default_rng(seed)
    poses = np.column_stack((rng.uniform(-2, 2, (n, 2)), rng.choice([0.0, math.pi / 2, 1.0], n)))
    rule = HeadingScopeRule(scope, radius=0.5, cone=math.pi / 2)
    ob_agent, ob_ids, ob_off = _rows(rng, n, 3)
    nb_agent, nb_ids, nb_off = _rows(rng, n, 4)
    ob_points, nb_positions = poses[ob_agent, :2] + ob_off, poses[nb_agent, :2] + nb_off
    log_all, log_each = DecisionLog(record_all=record_all), DecisionLog(record_all=record_all)
    obs, nbs = heading_masks_all(rule, poses, (ob_agent, ob_ids, ob_points), (nb_agent, nb_ids, nb_positions), log_all)
    for i in range(n):
        o, b = ob_agent == i, nb_agent == i
        want_obs, want_nb = heading_masks(rule, i, poses[i], ob_ids[o], ob_points[o], nb_ids[b], nb_positions[b],
                                          log_each)
        assert obs[o].tolist() == want_obs.tolist() and nbs[b].tolist() == want_nb.tolist()
    assert [r.to_json() for r in log_all.records] == [r.to_json() for r in log_each.records]
