"""Algorithm 1 (Sec. III-A): leader (1), followers (2), temporary goals, the
leader's unit-circle search, the trigger and the mode rules (A16-A18)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reference.events import EndReason, ModeEndEvent, TriggerEvent
from reference.planner import (
    FollowTarget,
    GroupMode,
    LeaderPool,
    LeaderSpeed,
    Planner,
    PlannerParams,
    TieRule,
    TriggerSpeed,
    assign,
    best_probe,
    choose_leader,
    circle_probes,
    follower_tree,
    group_mean_speed,
)
from reference.planner_rules import ModeEnd


def positions(*, min_agents: int = 1, max_agents: int = 12, span: float = 5.0):
    return st.lists(st.tuples(st.floats(-span, span), st.floats(-span, span)), min_size=min_agents,
                    max_size=max_agents).map(lambda xs: np.array(xs, dtype=float).reshape(-1, 2))


@given(positions(), st.data())
def test_follower_assignment_is_a_tree_rooted_at_the_leader_covering_the_group(p, data):
    n = len(p)
    members = sorted(data.draw(st.sets(st.integers(0, n - 1), min_size=1)))
    leader = data.draw(st.sampled_from(members))
    order, parents = follower_tree(p, members, leader)
    assert sorted(order) == sorted(set(members) - {leader})
    assert set(parents) == set(members) - {leader}
    # every follower's leader was assigned before it (so the graph is a tree) ...
    rank = {leader: 0, **{f: k + 1 for k, f in enumerate(order)}}
    assert all(rank[parents[f]] < rank[f] for f in order)
    # ... and following leaders from any agent reaches the root
    for f in order:
        v, hops = f, 0
        while v != leader:
            v, hops = parents[v], hops + 1
            assert hops <= len(members)


@given(positions(min_agents=2), st.data())
def test_followers_follow_equation_2(p, data):
    n = len(p)
    leader = data.draw(st.integers(0, n - 1))
    order, parents = follower_tree(p, range(n), leader)
    assigned = [leader]
    for f in order:
        d = np.linalg.norm(p[:, None] - p[None], axis=-1)
        rest = [j for j in range(n) if j not in assigned]
        best = min(min(d[i, j] for i in assigned) for j in rest)
        assert min(d[i, f] for i in assigned) == pytest.approx(best)  # follow_k by (2)
        assert d[parents[f], f] == pytest.approx(min(d[i, f] for i in assigned))  # lead_k
        assigned.append(f)


def test_follower_tree_refuses_a_leader_outside_the_group():
    with pytest.raises(ValueError, match="not a member"):
        follower_tree(np.zeros((3, 2)), [0, 1], 2)


@given(st.lists(st.tuples(st.floats(0, 10), st.floats(0, 0.3)), min_size=1, max_size=10))
def test_leader_is_the_argmin_of_equation_1(rows):
    dist = np.array([r[0] for r in rows])
    speed = np.array([r[1] for r in rows])
    lead = choose_leader(range(len(rows)), dist, speed, 1e-3)
    ratio = dist / np.maximum(speed, 1e-3)
    assert ratio[lead] == ratio.min()
    assert lead == int(np.flatnonzero(ratio == ratio.min())[0])


def test_leader_pool_restricts_the_argmin():
    dist, speed = np.array([0.0, 2.0, 3.0]), np.array([0.1, 0.3, 0.3])
    assert choose_leader([0, 1, 2], dist, speed, 1e-3) == 0
    assert choose_leader([0, 1, 2], dist, speed, 1e-3, pool=[1, 2]) == 1


def test_circle_probes_are_equally_spaced_on_the_circle():
    pts = circle_probes(np.array([1.0, 2.0]), 1.0, 16)
    assert pts.shape == (16, 2)
    assert np.allclose(np.linalg.norm(pts - [1, 2], axis=1), 1.0)
    assert np.allclose(pts[0], [2.0, 2.0]) and np.allclose(pts[4], [1.0, 3.0])


def test_best_probe_takes_the_fastest_and_breaks_ties_toward_the_goal():
    pts = circle_probes(np.zeros(2), 1.0, 4)  # E, N, W, S
    assert best_probe(pts, np.array([0.1, 0.3, 0.2, 0.0]), np.array([5.0, 0.0]), 1e-3) == 1
    assert best_probe(pts, np.array([0.3, 0.3, 0.3, 0.3]), np.array([-5.0, 0.0]), 1e-3) == 2
    assert best_probe(pts, np.array([0.3, 0.3, 0.3, 0.3]), np.array([0.0, -5.0]), 1e-3) == 3


def test_group_mean_speed():
    assert group_mean_speed(np.array([0.1, -0.3, 5.0]), [0, 1]) == pytest.approx(0.2)


# -- assign: the body of Algorithm 1 -----------------------------------------------------


def _line_group():
    """Agents on a line, goals 3, 2.5 and 2 m to the right; agent 3 is already at its goal."""
    p = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [4.0, 0.0]])
    goals = p + [[3.0, 0.0], [2.5, 0.0], [2.0, 0.0], [0.0, 0.0]]
    return p, goals


def test_assign_gives_followers_their_leaders_position_and_the_stuck_leader_a_circle_point():
    p, goals = _line_group()
    calls = []

    def probe(i, goal):  # the QP would go fastest straight up
        calls.append(i)
        d = np.asarray(goal) - p[i]
        return 0.3 * max(0.0, d[1] / np.linalg.norm(d)) if np.linalg.norm(d) > 0 else 0.0

    prm = PlannerParams(d_min=0.3, directions=16)
    a = assign(0, range(4), p, goals, goals, np.zeros(4), probe, prm)
    assert a.leader == 2  # closest to its goal among the AWAY pool (3 is at its goal)
    assert a.parents == {1: 2, 0: 1, 3: 2}
    assert a.temp_goals[1] == (1.0, 0.0) and a.temp_goals[0] == (0.5, 0.0)
    assert 3 not in a.temp_goals  # within d_min of its goal
    assert a.leader_goal == pytest.approx((1.0, 1.0))  # straight up, the fastest probe
    assert a.temp_goals[2] == a.leader_goal
    assert calls.count(2) == 1 + 16  # (1) probe + the circle search
    ev = a.event().to_json()
    assert ev == {"kind": "planner.assign", "group": 0, "leader": 2, "parents": {"1": 2, "0": 1, "3": 2},
                  "temp_goals": {"1": [1.0, 0.0], "0": [0.5, 0.0], "2": [pytest.approx(1.0), pytest.approx(1.0)]}}


def test_literal_leader_pool_may_pick_an_agent_at_its_goal():
    p, goals = _line_group()
    a = assign(0, range(4), p, goals, goals, np.zeros(4), lambda i, g: 0.1,
               PlannerParams(leader_pool=LeaderPool.ALL))
    assert a.leader == 3 and a.leader_goal is None and not a.leader_far


def test_a_moving_leader_keeps_its_terminal_goal():
    p, goals = _line_group()
    a = assign(0, range(4), p, goals, goals, np.full(4, 0.2), lambda i, g: 0.2, PlannerParams())
    assert a.leader == 2 and a.leader_goal is None and 2 not in a.temp_goals


def test_inadmissible_circle_points_are_never_chosen():
    p, goals = _line_group()

    def probe(i, goal):
        return 0.3 if goal[1] > p[i][1] + 0.5 else 0.1

    free = lambda origin, pts, agent: pts[:, 1] < 0.5  # everything up there is inside an obstacle
    a = assign(0, range(4), p, goals, goals, np.zeros(4), probe, PlannerParams(), free=free)
    assert a.leader_goal is not None and a.leader_goal[1] < 0.5


def test_circle_leader_speed_uses_the_best_probe():
    p, goals = _line_group()

    def probe(i, goal):
        return 0.3 if i == 0 else 0.01

    a = assign(0, range(4), p, goals, goals, np.zeros(4), probe, PlannerParams(leader_speed=LeaderSpeed.CIRCLE))
    assert a.leader == 0  # 3 m / 0.3 beats 2 m / 0.01
    assert a.speeds[0] == 0.3


# -- the planner state machine ------------------------------------------------------------


def INSTANT(**kw) -> PlannerParams:
    """Planner constants with the paper's instantaneous-speed trigger (A19)."""
    return PlannerParams(trigger_speed=TriggerSpeed.INSTANT, **kw)


def _run(planner, p, goals, speeds, steps, probe=lambda i, g: 0.0, start=0):
    out = []
    for k in range(start, start + steps):
        out.append(planner.update(k, p, goals, speeds, probe))
    return out


def test_trigger_needs_the_window_and_the_grace_period():
    p, goals = _line_group()
    prm = INSTANT(trigger_window=3, trigger_grace=5)
    plans = _run(Planner(np.zeros(4, int), prm), p, goals, np.zeros(4), 8)
    kinds = [[e.kind.value for e in s.events] for s in plans]
    assert kinds[:5] == [[]] * 5
    assert kinds[5] == ["planner.trigger", "planner.assign"]
    trig = plans[5].events[0]
    assert trig == TriggerEvent(0, 0.0)
    assert trig.to_json() == {"kind": "planner.trigger", "group": 0, "mean_speed": 0.0}
    assert plans[5].modes == (GroupMode.LEADER_FOLLOWER,)
    # a fast group never triggers
    plans = _run(Planner(np.zeros(4, int), prm), p, goals, np.full(4, 0.1), 20)
    assert not any(s.events for s in plans)


def test_a_group_at_its_goals_never_triggers():
    p, _ = _line_group()
    plans = _run(Planner(np.zeros(4, int), PlannerParams(trigger_grace=0)), p, p.copy(), np.zeros(4), 20)
    assert not any(s.events for s in plans)


def test_leaders_and_tracked_temporary_goals():
    p, goals = _line_group()
    planner = Planner(np.zeros(4, int), INSTANT(trigger_window=1, trigger_grace=0, mode_end=ModeEnd.REACHED))
    s = planner.update(0, p, goals, np.full(4, 0.3), lambda i, g: 0.3)
    assert s.modes == (GroupMode.FREE,)
    s = planner.update(1, p, goals, np.zeros(4), lambda i, g: 0.1)
    assert s.leaders.tolist() == [1, 2, -1, 2]
    assert np.allclose(s.qp_goals[0], p[1]) and np.allclose(s.qp_goals[1], p[2])
    assert np.allclose(s.qp_goals[3], goals[3])  # within d_min: its own goal
    moved = p + [0.0, 0.2]
    s = planner.update(2, moved, goals, np.full(4, 0.3), lambda i, g: 0.1)
    assert np.allclose(s.qp_goals[0], moved[1])  # TRACK follows the leader's current position


def test_fixed_follow_keeps_the_assignment_positions():
    p, goals = _line_group()
    planner = Planner(np.zeros(4, int), INSTANT(trigger_window=1, trigger_grace=0, mode_end=ModeEnd.REACHED, follow=FollowTarget.FIXED))
    planner.update(0, p, goals, np.zeros(4), lambda i, g: 0.1)
    s = planner.update(1, p + [0.0, 0.2], goals, np.full(4, 0.3), lambda i, g: 0.1)
    assert np.allclose(s.qp_goals[0], p[1])


def test_mode_ends_when_the_leader_reaches_its_temporary_goal():
    p, goals = _line_group()
    planner = Planner(np.zeros(4, int), INSTANT(trigger_window=1, trigger_grace=0, mode_end=ModeEnd.REACHED))

    def probe(i, g):
        return 0.3 if g[1] > p[i][1] + 0.5 else 0.0

    s = planner.update(0, p, goals, np.zeros(4), probe)
    a = planner.states[0].assignment
    assert a is not None and a.leader_goal is not None
    q = p.copy()
    q[a.leader] = a.leader_goal
    s = planner.update(1, q, goals, np.full(4, 0.3), probe)
    assert [e.kind.value for e in s.events] == ["planner.end"]
    assert s.events[0] == ModeEndEvent(0, EndReason.TEMP_GOAL_REACHED)
    assert s.events[0].to_json() == {"kind": "planner.end", "group": 0, "reason": "temp_goal_reached"}
    assert s.modes == (GroupMode.FREE,) and (s.leaders == -1).all()
    assert np.allclose(s.qp_goals, goals)


def test_mode_ends_after_the_maximum_duration():
    p, goals = _line_group()
    planner = Planner(np.zeros(4, int), INSTANT(trigger_window=1, trigger_grace=0, mode_end=ModeEnd.REACHED, max_mode_steps=5))
    planner.update(0, p, goals, np.zeros(4), lambda i, g: 0.0)
    plans = _run(planner, p, goals, np.full(4, 0.3), 5, start=1)
    assert [e.reason for s in plans for e in s.events if isinstance(e, ModeEndEvent)] == [EndReason.TIMEOUT]
    assert [len(s.events) for s in plans] == [0, 0, 0, 0, 1]


def test_groups_are_planned_independently():
    p = np.array([[0.0, 0.0], [0.5, 0.0], [10.0, 0.0], [10.5, 0.0]])
    goals = p + [3.0, 0.0]
    speeds = np.array([0.0, 0.0, 0.3, 0.3])
    planner = Planner(np.array([0, 0, 1, 1]), INSTANT(trigger_window=1, trigger_grace=0))
    s = planner.update(0, p, goals, speeds, lambda i, g: 0.1)
    assert s.modes == (GroupMode.LEADER_FOLLOWER, GroupMode.FREE)
    assert [e.group for e in s.events] == [0, 0]
    assert s.leaders[2:].tolist() == [-1, -1]


def test_planner_params_are_validated():
    with pytest.raises(ValueError, match="directions"):
        PlannerParams(directions=0)
    with pytest.raises(ValueError, match="u_min"):
        PlannerParams(u_min=0.0)
    assert math.isclose(PlannerParams().circle_radius, 1.0)


def test_net_trigger_catches_agents_jittering_in_place():
    """Agents moving back and forth at 0.1 m/s never trigger INSTANT, but do trigger NET."""
    p, goals = _line_group()
    for kind, expected in ((TriggerSpeed.INSTANT, False), (TriggerSpeed.NET, True)):
        planner = Planner(np.zeros(4, int), PlannerParams(trigger_window=10, trigger_grace=0, trigger_speed=kind))
        fired = []
        for k in range(30):
            jitter = p + [0.0, 0.01 * (k % 2)]
            s = planner.update(k, jitter, goals, np.full(4, 0.1), lambda i, g: 0.1)
            fired += [k for e in s.events if isinstance(e, TriggerEvent)]
        assert bool(fired) is expected
        if expected:
            assert fired[0] == 10  # a full window of history first


def test_net_trigger_stays_quiet_while_the_group_makes_progress():
    p, goals = _line_group()
    prm = PlannerParams(trigger_window=10, trigger_grace=0, trigger_speed=TriggerSpeed.NET)
    planner = Planner(np.zeros(4, int), prm)
    for k in range(40):
        s = planner.update(k, p + [0.01 * k, 0.0], goals, np.full(4, 0.1), lambda i, g: 0.1)
        assert not s.events


def test_random_tie_rule_draws_among_the_tied_probes_reproducibly():
    pts = circle_probes(np.zeros(2), 1.0, 8)
    speeds = np.array([0.3, 0.1, 0.3, 0.1, 0.3, 0.1, 0.3, 0.1])
    draws = [best_probe(pts, speeds, np.array([5.0, 0.0]), 1e-3, np.random.default_rng(s)) for s in range(40)]
    assert set(draws) == {0, 2, 4, 6}
    again = [best_probe(pts, speeds, np.array([5.0, 0.0]), 1e-3, np.random.default_rng(s)) for s in range(40)]
    assert draws == again
    p, goals = _line_group()
    with pytest.raises(ValueError, match="Generator"):
        assign(0, range(4), p, goals, goals, np.zeros(4), lambda i, g: 0.3, PlannerParams(tie_rule=TieRule.RANDOM))


def test_follow_standoff_stops_short_of_the_leader():
    p, goals = _line_group()
    planner = Planner(np.zeros(4, int), INSTANT(trigger_window=1, trigger_grace=0, follow_standoff=0.3))
    s = planner.update(0, p, goals, np.zeros(4), lambda i, g: 0.1)
    assert s.leaders.tolist() == [1, 2, -1, 2]
    assert np.allclose(s.qp_goals[0], [0.2, 0.0])  # 0.3 m short of agent 1 at (0.5, 0)
    q = p.copy()
    q[0] = [0.3, 0.0]  # already within the stand-off: hold position
    s = planner.update(1, q, goals, np.zeros(4), lambda i, g: 0.1)
    assert np.allclose(s.qp_goals[0], [0.3, 0.0])


@pytest.mark.parametrize("speed_rule", [TriggerSpeed.INSTANT, TriggerSpeed.NET])
@pytest.mark.parametrize("follow", [FollowTarget.TRACK, FollowTarget.FIXED])
def test_each_steps_qp_goals_and_leaders_are_the_goals_in_force_of_its_modes(speed_rule, follow):
    """``update`` evaluates the targets again only after a new assignment; what it returns is
    always what ``goals_in_force`` gives for the modes it leaves."""
    rng = np.random.default_rng(7)
    p, goals = _line_group()
    planner = Planner(np.zeros(4, int), PlannerParams(trigger_window=2, trigger_grace=0, trigger_speed=speed_rule,
                                                       follow=follow, max_mode_steps=6))
    assigned = 0
    for k in range(60):
        p = p + rng.normal(0.0, 0.001, p.shape) + (0.02 if k % 20 > 12 else 0.0)
        s = planner.update(k, p, goals, np.abs(rng.normal(0.0, 0.02, 4)), lambda i, g: 0.1 * (i + 1))
        assigned += sum(e.kind.value == "planner.assign" for e in s.events)
        qp_goals, leaders = planner.goals_in_force(p, goals)
        assert np.array_equal(s.qp_goals, qp_goals) and np.array_equal(s.leaders, leaders)
    assert assigned >= 2
