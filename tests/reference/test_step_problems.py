"""A step's QP (3) instances as whole-step arrays (reference.qp.step_problems)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from reference.qp import StepProblems, local_problems
from reference.qp.compiled.assembly import gather
from reference.qp.step_problems import alpha_bounded, problem_agents, problem_counts


def _step(name: str, seed: int, spread: float) -> StepProblems:
    """A step of built-in scenario ``name`` with its agents moved by up to ``spread`` m (seeded)."""
    scenario = reference.builtin_scenario(name)
    rng = np.random.default_rng(seed)
    n = scenario.n_agents
    poses = scenario.starts + np.column_stack((rng.uniform(-spread, spread, (n, 2)), rng.uniform(-3, 3, n)))
    controls = rng.uniform(-0.2, 0.2, (n, 2))
    return local_problems(scenario, poses, controls, rng.uniform(-0.2, 0.2, (n, 2)), scenario.goals,
                          neighbour_velocity="previous", heading_scope=reference.qp.heading_scope.HeadingScopeRule())


_STEPS = st.builds(_step, st.sampled_from(sorted(reference.builtin_names())), st.integers(0, 2**16),
                   st.sampled_from([0.0, 0.3, 1.0]))


def _same(a, b) -> bool:
    """Equal fields, arrays equal in dtype, shape and bytes."""
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            if x.dtype != y.dtype or x.shape != y.shape or x.tobytes() != y.tobytes():
                return False
        elif x != y:
            return False
    return True


@given(step=_STEPS)
@settings(max_examples=25, deadline=None)
def test_the_kernel_reads_a_step_as_the_concatenation_of_its_problems(step):
    """gather of the step's arrays is gather of its problems one by one, array for array, bit for bit."""
    whole, one_by_one = gather(step), gather(list(step))
    assert len(whole) == len(one_by_one)
    for a, b in zip(whole, one_by_one):
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
            assert a.flags.c_contiguous
        else:
            assert a == b


@given(step=_STEPS)
@settings(max_examples=25, deadline=None)
def test_counts_agents_and_bounds_of_a_step_are_those_of_its_problems(step):
    problems = list(step)
    assert problem_counts(step).tolist() == problem_counts(problems).tolist() == \
        [[p.n_obstacles, p.n_neighbours, p.n_connected] for p in problems]
    assert step.counts.dtype == np.int64                      # the kernel's signature
    # the rows the items are cut from (their concatenation is the step's: the gather test above)
    ob, nb = step.obstacle_bounds, step.neighbour_bounds
    assert ob[0] == nb[0] == 0 and ob[-1] == len(step.obstacle_ids) and nb[-1] == len(step.neighbour_ids)
    assert len(ob) == len(nb) == len(step) + 1
    assert problem_agents(step) == problem_agents(problems) == list(range(len(step)))
    assert alpha_bounded(step) is alpha_bounded(problems) is False
    bounded = dataclasses.replace(step, params=dataclasses.replace(step.params, alpha_max=4.0), _made={})
    assert alpha_bounded(bounded) is alpha_bounded(list(bounded)) is True


@given(step=_STEPS, data=st.data())
@settings(max_examples=25, deadline=None)
def test_with_goals_is_with_goal_of_each_problem(step, data):
    n = len(step)
    goals = np.array(data.draw(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=n, max_size=n)),
                     dtype=float)
    moved = step.with_goals(goals)
    assert all(_same(moved[i], step[i].with_goal(goals[i])) for i in range(n))
    assert moved.counts is step.counts                        # the same rows: nothing to count again
    goals[:] = 99.0                                           # the step holds its own copy
    assert not np.any(moved.goals == 99.0)
    with pytest.raises(ValueError, match="goals: expected shape"):
        step.with_goals(goals[:-1])


def test_items_are_made_once_and_indexed_as_a_list():
    step = _step("crossing", 3, 0.3)
    n = len(step)
    assert step[0] is step[0] and step[-1] is step[n - 1] and step[-1].agent == n - 1
    assert [p.agent for p in step] == list(range(n)) and [p.agent for p in step[1:4]] == [1, 2, 3]
    for bad in (n, -n - 1):
        with pytest.raises(IndexError):
            step[bad]
    # every problem's rows are its own: disjoint views of the step's arrays
    ids = [p.neighbour_ids for p in step]
    assert sum(len(x) for x in ids) == len(step.neighbour_ids)
    assert np.concatenate(ids).tolist() == step.neighbour_ids.tolist()


@pytest.mark.parametrize("name", ["apartment", "narrow"])
def test_solving_a_step_or_its_problems_gives_the_same_answers_and_records(name):
    from reference.qp.apply import solve_all
    from reference.qp.exact import ExactKernelSolver

    step = _step(name, 11, 0.2)
    a = solve_all(ExactKernelSolver(), step)
    b = solve_all(ExactKernelSolver(), list(step))
    assert np.array_equal(a[0], b[0])
    assert [s.z.tobytes() for s in a[1]] == [s.z.tobytes() for s in b[1]]
    strip = lambda rows: [{k: v for k, v in r.items() if k != "solve_time"} for r in rows]   # noqa: E731
    assert strip(a[2]) == strip(b[2])
