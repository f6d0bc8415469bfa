"""LocalProblem's derived instances (reference.qp.problem)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given

from falsify.search.strategies.qp import local_qp_problems


@given(problem=local_qp_problems(max_neighbours=4, max_obstacles=3, heading_masks=True))
def test_with_goal_is_the_instance_built_anew_with_that_goal(problem):
    goal = [float(problem.goal[0]) + 1.5, -2]
    twin = problem.with_goal(goal)
    built = dataclasses.replace(problem, goal=np.asarray(goal, dtype=float))
    assert type(twin) is type(problem) and twin is not problem
    for field in dataclasses.fields(problem):
        got, want = getattr(twin, field.name), getattr(built, field.name)
        if isinstance(want, np.ndarray):
            assert got.dtype == want.dtype and got.shape == want.shape and np.array_equal(got, want)
        else:
            assert got == want
    assert twin.goal.dtype == np.float64 and twin.goal.tolist() == goal
    assert problem.goal.tolist() != goal                        # the original keeps its goal


@given(problem=local_qp_problems(max_neighbours=4, max_obstacles=3, heading_masks=True))
def test_heading_masks_are_boolean_vectors_of_the_row_counts_whatever_form_they_are_given_in(problem):
    m, n = problem.n_obstacles, problem.n_neighbours
    given_mask = np.arange(m) % 2 == 0
    kept = dataclasses.replace(problem, obstacle_heading_active=given_mask,
                               agent_heading_active=(np.arange(n) % 3).tolist())
    assert kept.obstacle_heading_active is given_mask                       # a right-sized mask is kept as given
    assert kept.agent_heading_active.dtype == np.bool_ and kept.agent_heading_active.tolist() == \
        [k % 3 != 0 for k in range(n)]
    default = dataclasses.replace(problem, obstacle_heading_active=None, agent_heading_active=None)
    assert default.obstacle_heading_active.tolist() == [True] * m and default.agent_heading_active.tolist() == [True] * n
    column = dataclasses.replace(problem, obstacle_heading_active=np.zeros((m, 1), int))
    assert column.obstacle_heading_active.shape == (m,) and not column.obstacle_heading_active.any()
    for wrong in (np.ones(m + 1, bool), np.ones((m + 1, 1), bool), np.ones(m + 2, int)):
        with pytest.raises(ValueError, match="obstacle_heading_active: expected"):
            dataclasses.replace(problem, obstacle_heading_active=wrong)
