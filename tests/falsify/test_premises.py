"""Premises of the goal guarantees that a scenario's goals can break."""

from __future__ import annotations

from reference import Agent, Circle, Params, Scenario

from falsify.premises import Premise, broken_premises

P = Params()  # d_m = 0.1 m, R_s = 1.7 m, goal tolerance 0.05 m


def _scenario(goals, groups=None, obstacles=()) -> Scenario:
    groups = groups or [0] * len(goals)
    agents = tuple(Agent((0.3 * k, 0.0, 0.0), goal, group) for k, (goal, group) in enumerate(zip(goals, groups)))
    return Scenario("s", P, agents, tuple(obstacles))


def test_well_spread_connected_goals_break_nothing() -> None:
    assert broken_premises(_scenario([(2.0, 0.0), (2.0, 0.5), (2.5, 0.0)])) == ()


def test_goals_closer_than_two_safety_distances_plus_the_margin() -> None:
    # 2 d_m + 0.05 = 0.25 m: 0.24 m apart breaks it, 0.26 m does not
    found = broken_premises(_scenario([(2.0, 0.0), (2.24, 0.0)]))
    assert [b.premise for b in found] == [Premise.GOALS_TOO_CLOSE]
    assert "agents 0 and 1" in found[0].detail and "0.24 m" in found[0].detail
    assert broken_premises(_scenario([(2.0, 0.0), (2.26, 0.0)])) == ()
    assert broken_premises(_scenario([(2.0, 0.0), (2.26, 0.0)]), margin=0.1)[0].premise is Premise.GOALS_TOO_CLOSE


def test_a_goal_next_to_an_obstacle() -> None:
    disc = Circle((3.0, 0.0), 0.5)
    # goal 0.12 m from the disc: below d_m + 0.05 = 0.15 m
    found = broken_premises(_scenario([(2.38, 0.0), (2.0, 1.0)], obstacles=[disc]))
    assert [b.premise for b in found] == [Premise.GOAL_NEAR_OBSTACLE] and "agent 0" in found[0].detail


def test_group_goals_farther_apart_than_the_sensing_radius() -> None:
    far = [(0.0, 3.0), (1.0, 3.0), (3.0, 3.0)]  # the third is 2 m > R_s from the nearest
    found = broken_premises(_scenario(far))
    assert [b.premise for b in found] == [Premise.GROUP_GOALS_DISCONNECTED] and "group 0" in found[0].detail
    # in two groups, the far goal is alone in its group: nothing to keep connected
    assert broken_premises(_scenario(far, groups=[0, 0, 1])) == ()
    # a chain of hops within R_s is connected even when its ends are 3 m apart
    assert broken_premises(_scenario([(0.0, 3.0), (1.5, 3.0), (3.0, 3.0)])) == ()
