"""Scenario families: always valid, and they shrink toward small, round scenarios."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, find, given, settings

from falsify.search.strategies import FAMILIES, PREMISE_MARGIN, lengths, scenarios
from reference.scenario import premise_slack
from tests.validity import assert_valid_start


@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_family_yields_valid_scenarios(family: str) -> None:
    @settings(max_examples=15, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(FAMILIES[family]())
    def check(scenario) -> None:
        assert_valid_start(scenario)
        assert scenario.params.max_steps == 300 or family == "perturbed-builtin"
        slack = premise_slack(scenario)
        assert min(slack.values()) >= PREMISE_MARGIN, slack  # never on the boundary of the premises

    check()


@pytest.mark.parametrize("family,min_agents,min_obstacles,grid", [
    ("open-field", 2, 0, 0.01), ("obstacle-field", 2, 1, 0.01), ("head-on", 2, 0, 0.05),
    ("antipodal", 3, 0, None), ("doorway", 2, 2, 0.01), ("facing-obstacle", 1, 1, 0.05),
    ("disc-ahead", 3, 1, 0.05)])
def test_shrinking_goes_to_the_fewest_agents_and_round_numbers(family, min_agents, min_obstacles, grid) -> None:
    smallest = find(FAMILIES[family](), lambda s: True,
                    settings=settings(database=None, suppress_health_check=list(HealthCheck), max_examples=50))
    assert smallest.n_agents == min_agents
    assert len(smallest.obstacles) == min_obstacles
    if grid is not None:
        for a in smallest.agents:
            for c in a.start[:2]:
                assert abs(c / grid - round(c / grid)) < 1e-6, f"coordinate {c} is not a multiple of {grid}"


def test_unknown_family_is_refused() -> None:
    with pytest.raises(ValueError, match="unknown scenario family 'maze'"):
        scenarios(families=["maze"])


def test_lengths_are_bounded_multiples() -> None:
    @settings(max_examples=50, database=None)
    @given(lengths(min_value=0.1, max_value=0.6, resolution=0.05))
    def check(x: float) -> None:
        assert 0.1 - 1e-12 <= x <= 0.6 + 1e-12
        assert math.isclose(x / 0.05, round(x / 0.05), abs_tol=1e-9)

    check()


def test_turn_around_agents_face_away_from_their_goals() -> None:
    @settings(max_examples=30, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(FAMILIES["turn-around"]())
    def check(scenario) -> None:
        for a in scenario.agents:
            away = math.atan2(a.goal[1] - a.start[1], a.goal[0] - a.start[0]) + math.pi
            off = (a.start[2] - away + math.pi) % (2 * math.pi) - math.pi
            assert abs(off) <= 0.005 + 1e-12

    check()
    smallest = find(FAMILIES["turn-around"](), lambda s: True,
                    settings=settings(database=None, suppress_health_check=list(HealthCheck), max_examples=50))
    a = smallest.agents[0]
    assert smallest.n_agents == 1
    assert math.isclose(abs((a.start[2] - math.atan2(a.goal[1], a.goal[0]) + 2 * math.pi) % (2 * math.pi)), math.pi,
                        abs_tol=1e-9)                                   # shrinks to the exact reversal


def test_a_group_heads_straight_at_a_disc_in_its_way() -> None:
    @settings(max_examples=30, deadline=None, database=None, suppress_health_check=list(HealthCheck))
    @given(FAMILIES["disc-ahead"]())
    def check(scenario) -> None:
        assert 3 <= scenario.n_agents <= 5 and len(set(scenario.groups.tolist())) == 1
        (disc,) = scenario.obstacles
        assert 0.2 - 1e-12 <= disc.radius <= 0.5 + 1e-12
        ys = sorted(a.start[1] for a in scenario.agents)
        assert ys[0] <= disc.center[1] <= ys[-1]                          # the disc is in the group's way
        for a in scenario.agents:
            assert a.start[0] == 0.0 and a.start[2] == 0.0                # abreast, heading +x
            assert a.goal[1] == a.start[1] and a.goal[0] >= disc.center[0] + disc.radius + 1.0 - 1e-9

    check()


def test_premise_slack_measures_each_precondition() -> None:
    import reference

    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "slack", "params": {"sensing_radius": 1.7, "safety_distance": 0.1},
        "agents": [{"start": [0, 0, 0], "goal": [3, 0], "group": 0},
                   {"start": [0.25, 0, 0], "goal": [3, 0.3], "group": 0},
                   {"start": [1.75, 0, 0], "goal": [3, 1.0], "group": 0}],
        "obstacles": [{"kind": "circle", "center": [1, 1], "radius": 0.5}]})
    slack = premise_slack(s)
    assert slack["agent_spacing"] == pytest.approx(0.05)                  # 0.25 - 0.2
    assert slack["goal_spacing"] == pytest.approx(0.1)                    # 0.3 - 0.2
    assert slack["group_connectivity"] == pytest.approx(1.7 - 1.5)        # the longest hop, 0.25 -> 1.75
    assert slack["start_clearance"] == pytest.approx(math.hypot(0.75, 1) - 0.5 - 0.1)  # agent 2 at (1.75, 0)
    assert slack["goal_clearance"] == pytest.approx(math.hypot(2, 0) - 0.5 - 0.1)      # goal (3, 1)
