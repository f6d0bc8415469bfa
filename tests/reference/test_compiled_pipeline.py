"""The one-call step kernel (reference.qp.compiled.pipeline) against the two-call path it fuses:
the compiled assembly, then the compiled step, then the batch's spec order -- bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.qp.compiled.assembly import assemble_compiled
from reference.qp.compiled.pipeline import _objective_terms, solve_problems
from reference.qp.compiled.step import Settled, solve_step
from reference.qp.hot_start import active_signs
from reference.qp.osqp_assembly import Padding, QPBatch, padding_for
from reference.qp.osqp_settings import KKT_CHECK
from tests.reference.qp_cases import HEAD_ON_V, connectivity_edge, free_path, head_on

PROBLEMS = st.one_of(
    local_qp_problems(max_neighbours=8, max_obstacles=4),
    local_qp_problems(max_neighbours=6, max_obstacles=3, max_violation=0.01),
    local_qp_problems(max_neighbours=4, max_obstacles=2, params=qp_params()),
    local_qp_problems(max_neighbours=5, max_obstacles=3, heading_masks=True),
)


def _padding(problems, extra=0):
    return padding_for(max(p.n_obstacles for p in problems) + extra, max(p.n_neighbours for p in problems) + extra,
                       max(p.n_connected for p in problems),
                       any(math.isfinite(p.params.alpha_min) or math.isfinite(p.params.alpha_max) for p in problems))


def _same(a, b):
    """Equal bit for bit, NaN where NaN, signed zeros included."""
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert a.tobytes() == b.tobytes()


@given(problems=st.lists(PROBLEMS, min_size=1, max_size=4), extra=st.integers(0, 2),
       hot=st.lists(st.booleans(), min_size=4, max_size=4), seed=st.integers(0, 2**32 - 1))
def test_the_pipeline_is_the_two_call_path_bit_for_bit(problems, extra, hot, seed):
    """Assembly, signs of the previous multipliers, solves and spec order of one call equal the
    separate calls'; the previous multipliers are the two-call path's own answer (a true hot start) or
    random (a wrong one) per block."""
    padding = _padding(problems, extra)
    K = len(problems)
    batch = assemble_compiled(problems, padding)
    cold = solve_step(batch, np.zeros((K, batch.pattern.n_con), np.int8), np.zeros(K, bool), KKT_CHECK)
    rng = np.random.default_rng(seed)
    y_last = np.where(np.array(hot[:K])[:, None], cold.y, rng.normal(size=cold.y.shape) * (rng.random(cold.y.shape) < 0.3))
    y_last = np.nan_to_num(y_last)
    has_last = rng.random(K) < 0.8
    two = solve_step(batch, active_signs(y_last), has_last, KKT_CHECK)
    one = solve_problems(problems, padding, y_last, has_last, KKT_CHECK)
    for name in ("P", "q", "A", "l", "u", "var_mask", "row_mask", "counts"):
        _same(getattr(one.batch, name), getattr(batch, name))
    for name in ("z", "y", "held", "settled"):
        _same(getattr(one, name), getattr(two, name))
    for got, want in zip(one.residuals.T, (two.residuals.primal, two.residuals.dual, two.residuals.complementarity)):
        _same(got, want)
    assert one.unsettled == int((two.settled == Settled.NO).sum())
    _same(one.objective, batch.objective(two.z))
    zs, duals = batch.spec_all(two.z, two.y)
    assert len(one.answers()) == K
    for k, (z, d) in enumerate(one.answers()):
        _same(z, zs[k])
        _same(d, duals[k])


def test_the_step_view_is_the_kernel_answer():
    problems = [head_on(), connectivity_edge(), free_path()]
    padding = _padding(problems)
    run = solve_problems(problems, padding, np.zeros((3, 0)), np.zeros(3, bool), KKT_CHECK)
    step = run.step
    _same(step.z, run.z)
    _same(step.residuals.dual, run.residuals[:, 1])
    assert step.accepted.tolist() == [True, True, True] and run.unsettled == 0
    assert run.answers()[0][0][0] == pytest.approx(HEAD_ON_V, abs=1e-13)


def test_a_problem_that_does_not_fit_is_refused_as_by_the_assembly():
    problem = head_on()
    small = Padding(problem.n_obstacles, problem.n_neighbours - 1, 0, False)
    with pytest.raises(ValueError, match="does not fit"):
        assemble_compiled([problem], small)
    with pytest.raises(ValueError, match="does not fit"):
        solve_problems([problem], small, np.zeros((1, 0)), np.zeros(1, bool), KKT_CHECK)


@pytest.mark.parametrize("n", [1, 7, 8, 9, 127, 128, 129, 300])
def test_the_objective_rounds_as_the_batchs(n):
    """The kernel's objective terms, summed, are ``QPBatch.objective`` bit for bit (signed zeros
    included) at sizes where NumPy's pairwise summation changes its scheme."""
    rng = np.random.default_rng(n)
    for trial in range(40):
        z = rng.normal(size=(3, n)) * 10.0 ** rng.integers(-8, 9, size=(3, n))
        if trial % 4 == 0:
            z[rng.random(z.shape) < 0.7] = -0.0
        P, q = rng.random((3, n)) * 10.0 ** rng.integers(-3, 4, size=(3, n)), rng.normal(size=(3, n))
        var_mask = rng.random((3, n)) < 0.9
        batch = QPBatch(pattern=None, P=P, q=q, A=None, l=None, u=None, var_mask=var_mask, row_mask=None,
                        counts=None)
        _same(_objective_terms(P, q, z, var_mask).sum(axis=1), batch.objective(z))


@given(problems=st.lists(PROBLEMS, min_size=1, max_size=4), extra=st.integers(1, 3))
def test_the_answers_do_not_depend_on_the_padding(problems, extra):
    """The kernel's answers on the smallest padding and on one with spare slots are the same bit for bit
    (a spare slot adds +0.0 terms only); the objective differs in its last bits at most (its sum's order)."""
    snug = Padding(max(p.n_obstacles for p in problems), max(p.n_neighbours for p in problems),
                   max(p.n_connected for p in problems), _padding(problems).alpha_bounds)
    roomy = _padding(problems, extra)
    K = len(problems)
    a, b = (solve_problems(problems, pad, np.zeros((K, 0)), np.zeros(K, bool), KKT_CHECK) for pad in (snug, roomy))
    assert a.settled.tolist() == b.settled.tolist()
    for k in np.flatnonzero(a.settled != Settled.NO):
        (za, da), (zb, db) = a.answers()[k], b.answers()[k]
        _same(za, zb)
        _same(da, db)
        assert a.objective[k] == pytest.approx(b.objective[k], rel=1e-14, abs=1e-14)
