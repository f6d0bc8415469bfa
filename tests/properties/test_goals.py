import numpy as np
import pytest

from properties import (Options, Semantics, Status, check_goal_permutation, check_goal_reaching,
                        check_swap_events)

from .builders import scenario, still, trace

GOALS = [(1.0, 0.0), (1.0, 1.0), (1.0, 2.0)]


def three(goals_over_time=None, events=None, end=None):
    s = scenario([(0, 0, 0), (0, 1, 0), (0, 2, 0)], goals=GOALS)
    poses = np.repeat(s.starts[None], 4, axis=0)
    if end is not None:
        poses[-1, :, :2] = end
    return trace(s, still(3, 3), poses=poses, goals=goals_over_time, events=events)


def test_goal_reaching_margin_is_tolerance_minus_the_farthest_final_distance():
    end = np.array(GOALS) + [[0.0, 0.0], [0.03, 0.0], [0.0, -0.04]]
    v = check_goal_reaching(three(end=end))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(0.05 - 0.04)
    assert v.witness.agents == (2,) and v.witness.step == 3 and v.witness.semantics is Semantics.SAMPLE
    end[0] += [0.0, 0.06]
    v = check_goal_reaching(three(end=end))
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(0.05 - 0.06)
    assert v.witness.agents == (0,) and v.count == 1
    assert check_goal_reaching(three(end=end), Options(goal_tolerance=0.07)).status is Status.HOLDS


def test_goal_reaching_uses_the_current_goal_after_a_swap():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[2:, [0, 1]] = g[2:, [1, 0]]
    end = np.array(GOALS)[[1, 0, 2]]
    assert check_goal_reaching(three(g, end=end)).status is Status.HOLDS
    assert check_goal_reaching(three(end=end)).status is Status.VIOLATED


def test_swapped_goals_are_a_permutation():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[2:, [0, 1]] = g[2:, [1, 0]]
    v = check_goal_permutation(three(g))
    assert v.status is Status.HOLDS and v.margin == 1.0


def test_a_duplicated_goal_is_not_a_permutation():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[1:, 0] = g[1:, 1]
    v = check_goal_permutation(three(g))
    assert v.status is Status.VIOLATED and v.margin == -3.0 and v.count == 3
    assert v.witness.step == 1 and v.witness.agents == (0, 1)


def test_a_foreign_goal_is_not_a_permutation():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[3, 2] += [0.0, 1e-6]
    v = check_goal_permutation(three(g))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 3 and v.witness.agents == (2,) and v.witness.value == pytest.approx(1e-6)


def _swapped(step=2):
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[step:, [0, 1]] = g[step:, [1, 0]]
    return g


def test_swap_events_announce_every_goal_change():
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1], "goals": [list(GOALS[1]), list(GOALS[0])]}]
    v = check_swap_events(three(_swapped(), events=ev))
    assert v.status is Status.HOLDS and v.details["swaps"] == 1


def test_unannounced_goal_change():
    v = check_swap_events(three(_swapped(), events=[]))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 2 and v.witness.agents == (0, 1) and "without a goal.swap" in v.message


def test_swap_event_with_the_wrong_goals_or_step():
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1], "goals": [list(GOALS[0]), list(GOALS[1])]}]
    v = check_swap_events(three(_swapped(), events=ev))
    assert v.status is Status.VIOLATED and v.count == 2 and "says agent 0's goal" in v.message
    late = [{"step": 3, "kind": "goal.swap", "agents": [0, 1]}]
    v = check_swap_events(three(_swapped(), events=late))
    assert v.status is Status.VIOLATED and v.witness.step == 2  # unannounced at 2, then announced but not made at 3


def test_malformed_swap_event_and_no_events_file():
    v = check_swap_events(three(events=[{"step": 1, "kind": "goal.swap", "agents": [0]}]))
    assert v.status is Status.VIOLATED and "malformed" in v.message
    assert check_swap_events(three()).status is Status.NOT_APPLICABLE
