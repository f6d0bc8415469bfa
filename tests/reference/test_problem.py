"""LocalProblem's derived instances (reference.qp.problem)."""

from __future__ import annotations

import dataclasses

import numpy as np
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
