"""Bounded horizon: goal reaching and no deadlock on runs cut short."""

from __future__ import annotations

from falsify.horizon import bounded_violations, cut_short
from tests.properties.builders import scenario, still, trace


def _trace(goal_x: float, steps: int = 3, max_steps: int = 300):
    s = scenario([(0, 0, 0)], goals=[(goal_x, 0)])
    s = s.replace(params=s.params.replace(max_steps=max_steps))
    return trace(s, still(steps, 1))


def test_a_trace_that_stops_early_away_from_its_goal_is_cut_short() -> None:
    assert cut_short(_trace(2.0))  # 3 steps of 300, 2 m away
    assert not cut_short(_trace(0.0))  # at its goal: it stopped because it arrived
    assert not cut_short(_trace(2.0, steps=3, max_steps=3))  # ran its whole horizon


def test_with_a_steps_option_the_cap_is_that_option() -> None:
    assert cut_short(_trace(2.0, max_steps=3), steps=3)
    assert not cut_short(_trace(2.0, max_steps=3), steps=5)  # ended before the cap: not by it


def test_only_goal_reaching_and_no_deadlock_are_bounded() -> None:
    violated = ("safety.agents", "goal-reaching", "no-deadlock")
    assert bounded_violations(violated, True) == ("goal-reaching", "no-deadlock")
    assert bounded_violations(violated, False) == ()
