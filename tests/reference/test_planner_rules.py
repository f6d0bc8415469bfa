"""Readings of Algorithm 1 as rules (reference.planner_rules) and their use in
the planner: the disc of temporary goals, the first-maximum tie-break, the
line-of-sight follower target and the mode-end rules -- each discrete choice
through the DecisionLog."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference.decisions import DecisionKind, DecisionLog
from reference.events import ModeEndEvent
from reference.planner import (EndReason, GroupMode, Planner, PlannerParams, TieRule, TriggerSpeed, best_probe,
                               circle_probes)
from reference.planner_rules import FollowPoint, GoalSet, ModeEnd, goal_candidates, sight_target


def test_circle_candidates_are_the_circle():
    c = np.array([1.0, 2.0])
    assert np.allclose(goal_candidates(c, 1.0, 16, GoalSet.CIRCLE, 3), circle_probes(c, 1.0, 16))


def test_disc_candidates_are_rings_outer_last():
    """Radius 1.5, 4 directions, 3 rings: radii 0.5, 1.0, 1.5; point 5 is ring 2, 90 degrees."""
    pts = goal_candidates(np.array([1.0, 2.0]), 1.5, 4, GoalSet.DISC, 3)
    assert pts.shape == (12, 2)
    assert np.allclose(pts[0], [1.5, 2.0]) and np.allclose(pts[5], [1.0, 3.0]) and np.allclose(pts[8], [2.5, 2.0])
    assert np.allclose(np.linalg.norm(pts - [1.0, 2.0], axis=1), np.repeat([0.5, 1.0, 1.5], 4))
    with pytest.raises(ValueError, match="temp_goal_rings"):
        goal_candidates(np.zeros(2), 1.0, 4, GoalSet.DISC, 0)


def test_first_tie_break_takes_the_lowest_tied_index_through_the_log():
    pts = circle_probes(np.zeros(2), 1.0, 4)                       # E, N, W, S
    speeds = np.array([0.1, 0.3, 0.3, 0.3])
    log = DecisionLog()
    assert best_probe(pts, speeds, np.array([-5.0, 0.0]), 1e-3, decisions=log, agent=2, by_index=True) == 1
    choice = [r for r in log.records if r.test == "probe"]
    assert [(r.kind, r.subject, r.chosen, r.margin) for r in choice] == [(DecisionKind.TEMP_GOAL, (2,), 1, 1.0)]
    assert best_probe(pts, speeds, np.array([-5.0, 0.0]), 1e-3) == 2   # the default: closest to the goal


def _sight(slack):
    return lambda origin, points, agent: np.full(len(points), slack)


def test_sight_target_follows_a_visible_leader_and_keeps_the_last_one_seen():
    log = DecisionLog()
    here, leader, last = np.zeros(2), np.array([1.0, 0.0]), np.array([0.5, 0.5])
    assert np.array_equal(sight_target(3, here, leader, last, _sight(0.2), log, 1e-9), leader)
    assert np.array_equal(sight_target(3, here, leader, last, _sight(-0.2), log, 1e-9), last)
    assert np.array_equal(sight_target(3, here, leader, None, _sight(-0.2), log, 1e-9), leader)  # at the assignment
    assert np.array_equal(sight_target(3, here, leader, last, None, log, 1e-9), leader)          # no obstacles


def test_sight_on_the_boundary_is_a_near_tie_that_can_be_forced():
    log = DecisionLog()
    here, leader, last = np.zeros(2), np.array([1.0, 0.0]), np.array([0.5, 0.5])
    assert np.array_equal(sight_target(3, here, leader, last, _sight(0.0), log, 1e-9), leader)
    (tie,) = log.near_ties
    assert (tie.kind, tie.subject, tie.test, tie.chosen, tie.alternatives) == \
        (DecisionKind.TEMP_GOAL, (3,), "follower_sight", True, (False,))
    forced = DecisionLog(forced={tie.key: False})
    assert np.array_equal(sight_target(3, here, leader, last, _sight(0.0), forced, 1e-9), last)


def _stuck_planner(**params):
    """Four agents of one group standing still, goals 5 m away: the first
    update at step >= 1 triggers (window 1, grace 0)."""
    prm = PlannerParams(trigger_window=1, trigger_grace=0, trigger_speed=TriggerSpeed.INSTANT, **params)
    planner = Planner(np.zeros(4, int), prm)
    p = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [1.5, 0.0]])
    goals = p + [5.0, 0.0]
    return planner, p, goals


def _run(planner, p, goals, speeds, steps, start=1, sight=None):
    ends = []
    for k in range(start, start + steps):
        plan = planner.update(k, p, goals, speeds, lambda i, g: 0.3, sight=sight)
        ends += [e.reason.value for e in plan.events if isinstance(e, ModeEndEvent)]
    return ends


def test_mode_never_ends_without_a_new_trigger():
    planner, p, goals = _stuck_planner(mode_end=ModeEnd.NEVER, max_mode_steps=3)
    _run(planner, p, goals, np.zeros(4), 1)
    assert planner.states[0].mode is GroupMode.LEADER_FOLLOWER
    ends = _run(planner, p, goals, np.full(4, 0.3), 10, start=2)   # moving: no trigger, and no end either
    assert ends == [] and planner.states[0].mode is GroupMode.LEADER_FOLLOWER


def test_mode_reached_times_out():
    planner, p, goals = _stuck_planner(mode_end=ModeEnd.REACHED, max_mode_steps=3)
    _run(planner, p, goals, np.zeros(4), 1)
    assert _run(planner, p, goals, np.full(4, 0.3), 5, start=2) == [EndReason.TIMEOUT.value]


def test_mode_untriggered_ends_when_the_group_is_fast_again():
    """Instant trigger speed: the mean |v| 0.3 >= u_min ends the mode at the
    first step at least trigger_window steps in; 0.01 < u_min does not."""
    planner, p, goals = _stuck_planner(mode_end=ModeEnd.UNTRIGGERED, max_mode_steps=3)
    _run(planner, p, goals, np.zeros(4), 1)
    log = DecisionLog(record_all=True)
    plan = planner.update(2, p, goals, np.full(4, 0.3), lambda i, g: 0.3, decisions=log)
    assert [e.reason for e in plan.events if isinstance(e, ModeEndEvent)] == [EndReason.SPEED_RECOVERED]
    record = next(r for r in log.records if r.test == "speed_recovered")
    assert (record.kind, record.subject, record.chosen) == (DecisionKind.MODE_END, (0,), True)
    assert record.margin == pytest.approx(0.3 - 0.02)
    slow, p2, goals2 = _stuck_planner(mode_end=ModeEnd.UNTRIGGERED)
    _run(slow, p2, goals2, np.zeros(4), 1)
    # slow but not still: the trigger (below u_min) re-fires, the mode never ends by speed
    assert _run(slow, p2, goals2, np.full(4, 0.01), 5, start=2) == []


def test_sight_followers_keep_the_last_visible_position_of_their_leader():
    planner, p, goals = _stuck_planner(follow_point=FollowPoint.SIGHT)
    _run(planner, p, goals, np.zeros(4), 1)
    a = planner.states[0].assignment
    follower, leader = next(iter(a.parents.items()))
    seen = np.array(planner.states[0].last_seen[follower])
    assert np.allclose(seen, p[leader])
    moved = p.copy()
    moved[leader] += [0.0, 0.7]
    blind = lambda origin, points, agent: np.full(len(points), -1.0)  # noqa: E731 -- a wall in between
    goals_now, _ = planner.goals_in_force(moved, goals, sight=blind)
    assert np.allclose(goals_now[follower], p[leader])   # where it last saw it
    goals_now, _ = planner.goals_in_force(moved, goals, sight=_sight(1.0))
    assert np.allclose(goals_now[follower], moved[leader])
