"""Terminal goal re-assignment (Sec. III-A, A20)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reference.events import SwapEvent
from reference.goal_swap import SwapParams, apply_swaps, find_swaps, swap_event

NEVER = -(10**9)


def _corridor():
    """Agent 0 stuck 0.4 m behind agent 1, which sits on its goal; 0's goal lies beyond 1."""
    p = np.array([[0.0, 0.0], [0.4, 0.0], [0.0, 3.0]])
    goals = np.array([[2.0, 0.0], [0.4, 0.05], [0.0, 5.0]])
    return p, goals


def _swaps(p, goals, groups=None, slow=None, last=None, step=100, **kw):
    n = len(p)
    return find_swaps(p, goals, np.zeros(n, int) if groups is None else groups,
                      np.full(n, 50) if slow is None else slow, np.full(n, NEVER) if last is None else last,
                      step, SwapParams(**kw))


def test_stuck_agent_swaps_with_the_agent_parked_on_its_way():
    p, goals = _corridor()
    assert _swaps(p, goals) == [(0, 1)]
    after = apply_swaps(goals, [(0, 1)])
    assert after[0].tolist() == [0.4, 0.05] and after[1].tolist() == [2.0, 0.0]
    assert swap_event(0, 1, after) == SwapEvent((0, 1), ((0.4, 0.05), (2.0, 0.0)))
    assert swap_event(0, 1, after).to_json() == {"kind": "goal.swap", "agents": [0, 1], "goals": [[0.4, 0.05], [2.0, 0.0]]}


def test_no_swap_unless_every_condition_holds():
    p, goals = _corridor()
    assert _swaps(p, goals, slow=np.array([5, 50, 50])) == []  # not slow long enough
    far = goals.copy()
    far[1] = [0.4, 1.0]
    assert _swaps(p, far) == []  # the blocker has not reached its goal
    behind = goals.copy()
    behind[0] = [-2.0, 0.0]
    assert _swaps(p, behind) == []  # the other agent is behind, not in the way
    assert _swaps(p, goals, groups=np.array([0, 1, 0])) == []  # other group
    assert _swaps(p, goals, groups=np.array([0, 1, 0]), same_group=False) == [(0, 1)]
    assert _swaps(p, goals, last=np.array([90, NEVER, NEVER])) == []  # cooldown
    assert _swaps(p, goals, block_distance=0.3) == []  # too far to block
    assert _swaps(p, goals, enabled=False) == []
    at_goal = goals.copy()
    at_goal[0] = [0.1, 0.0]
    assert _swaps(p, at_goal) == []  # i itself is (nearly) at its goal


def test_block_angle_is_measured_from_the_goal_direction():
    p = np.array([[0.0, 0.0], [0.3, 0.3]])
    goals = np.array([[2.0, 0.0], [0.3, 0.3]])
    assert _swaps(p, goals, block_angle=math.pi / 4 + 1e-9) == [(0, 1)]
    assert _swaps(p, goals, block_angle=math.pi / 4 - 1e-3) == []


def test_each_agent_swaps_at_most_once_per_step():
    p = np.array([[0.0, 0.0], [0.0, 0.2], [0.4, 0.1]])
    goals = np.array([[3.0, 0.1], [3.0, 0.3], [0.4, 0.1]])
    swaps = _swaps(p, goals)
    assert swaps == [(0, 2)]


@st.composite
def swap_worlds(draw, *, min_agents: int = 2, max_agents: int = 10):
    n = draw(st.integers(min_agents, max_agents))
    coord = st.floats(-2, 2)
    p = np.array(draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n)))
    goals = np.array(draw(st.lists(st.tuples(coord, coord), min_size=n, max_size=n)))
    groups = np.array(draw(st.lists(st.integers(0, 2), min_size=n, max_size=n)))
    return p, goals, groups


@given(swap_worlds(), st.data())
def test_goal_swaps_keep_the_goals_a_permutation_of_the_original_ones(world, data):
    p, goals, groups = world
    n = len(p)
    current = goals.copy()
    last = np.full(n, NEVER)
    prm = SwapParams(window=1, block_distance=2.0, block_angle=math.pi / 2, at_goal_radius=1.0, cooldown=0)
    for step in range(5):
        moved = p + np.array(data.draw(st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)),
                                                 min_size=n, max_size=n)))
        swaps = find_swaps(moved, current, groups, np.full(n, 5), last, step, prm)
        flat = [a for pair in swaps for a in pair]
        assert len(flat) == len(set(flat))
        assert all(groups[i] == groups[j] for i, j in swaps)
        current = apply_swaps(current, swaps)
        for i, j in swaps:
            last[[i, j]] = step
    # the same multiset of goals, and within each group the group's own goals
    for g in set(groups.tolist()):
        members = groups == g
        a = sorted(map(tuple, goals[members].tolist()))
        b = sorted(map(tuple, current[members].tolist()))
        assert a == b


def test_swap_params_are_validated():
    with pytest.raises(ValueError, match="window"):
        SwapParams(window=0)
    with pytest.raises(ValueError, match="block_angle"):
        SwapParams(block_angle=0.0)
