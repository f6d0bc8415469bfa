"""The active-set hot start of the OSQP build (reference/qp/hot_start.py)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import given, note, strategies as st

import reference
from falsify.search.strategies.qp import local_qp_problems
from reference.qp.arbiter import DAQPArbiter
from reference.qp.hot_start import active_signs, solve_on_active_set
from reference.qp.kkt import KKTTolerances, kkt_residuals
from reference.qp.osqp_assembly import assemble, padding_for
from reference.qp.osqp_build import OSQPBuildSolver
from reference.qp.osqp_settings import KKT_CHECK
from reference.qp.problem import SolveStatus

from .qp_cases import HEAD_ON_V, free_path, head_on, make_problem

ARBITER = DAQPArbiter()


def _batch(problems):
    m = max(p.n_obstacles for p in problems)
    n = max(p.n_neighbours for p in problems)
    c = max(p.n_connected for p in problems)
    return assemble(problems, padding_for(m, n, c))


def _exact(batch, k, problem):
    sol = ARBITER.solve(problem)
    if sol.status is not SolveStatus.OPTIMAL:
        return sol, None, None
    return sol, batch.padded_z(k, sol.z), batch.padded_duals(k, sol.duals)


def test_head_on_on_its_active_set_is_the_worked_answer():
    # head_on (qp_cases): (3d) at its lower bound and (3h) at its upper one fix v
    problem = head_on()
    batch = _batch([problem])
    _sol, _z, y = _exact(batch, 0, problem)
    signs = active_signs(y[None])
    neighbour_row, clf_row = 0, batch.pattern.n_rows - 2
    assert signs[0, neighbour_row] == -1 and signs[0, clf_row] == 1
    z, yy, held = solve_on_active_set(batch, signs)
    assert z[0, 0] == pytest.approx(HEAD_ON_V, abs=1e-12)
    assert bool(kkt_residuals(batch, z, yy, held=held).passed(KKT_CHECK)[0])
    signs[0, neighbour_row] = 0                      # forget the neighbour: no longer optimal
    z, yy, held = solve_on_active_set(batch, signs)
    assert not bool(kkt_residuals(batch, z, yy, held=held).passed(KKT_CHECK)[0])


def test_a_wrong_guess_fails_the_kkt_check():
    problem = head_on()
    batch = _batch([problem])
    z, y, held = solve_on_active_set(batch, np.zeros((1, batch.pattern.n_con), np.int8))   # "nothing active"
    assert not held.any()
    res = kkt_residuals(batch, z, y, held=held)
    assert not bool(res.passed(KKT_CHECK)[0])
    assert res.primal[0] > 1e-3                  # the unconstrained optimum runs into the neighbour


def test_a_singular_reduced_system_gives_nan_in_its_block_only():
    batch = _batch([head_on()]).take(np.array([0, 0]))
    omega_box = batch.pattern.n_rows + 1
    batch.A[1, batch.pattern.pos_box_w] = 0.0           # block 1: omega's box row is all zero
    signs = np.zeros((2, batch.pattern.n_con), np.int8)
    signs[:, omega_box] = 1                               # ... and held at its bound
    z, y, held = solve_on_active_set(batch, signs)
    assert np.isfinite(z[0]).all() and np.isnan(z[1]).all()
    assert not bool(kkt_residuals(batch, z, y, held=held).passed(KKT_CHECK)[1])


@given(problems=st.lists(local_qp_problems(max_neighbours=6, max_obstacles=3), min_size=1, max_size=4))
def test_the_exact_active_set_gives_the_exact_solution(problems):
    batch = _batch(problems)
    exact = [_exact(batch, k, p) for k, p in enumerate(problems)]
    optimal = np.array([sol.status is SolveStatus.OPTIMAL for sol, _z, _y in exact])
    y = np.array([yy if ok else np.zeros(batch.pattern.n_con) for (_s, _z, yy), ok in zip(exact, optimal)])
    z, yy, held = solve_on_active_set(batch, active_signs(y))
    res = kkt_residuals(batch, z, yy, held=held)
    passed = res.passed(KKT_CHECK)
    for k, ((sol, _z, _y), ok) in enumerate(zip(exact, optimal)):
        note(f"block {k}: arbiter {sol.status} u={sol.u}; hot u={z[k, :2]} passed={passed[k]} "
             f"residuals {res.primal[k]:.2g} {res.dual[k]:.2g} {res.complementarity[k]:.2g} signs {active_signs(y[k])}"
             f" y {y[k]} yhot {yy[k]}")
        if ok and passed[k]:                         # sound: an accepted guess is the optimum
            assert np.abs(z[k, :2] - sol.u).max() <= 1e-7
        multipliers = np.abs(y[k][y[k] != 0])
        if ok and multipliers.size and multipliers.max() <= 1e4 and multipliers.min() >= 1e-6:
            assert passed[k]                         # complete on well-conditioned, strictly complementary blocks


def test_the_build_hot_starts_a_repeated_problem_and_not_a_changed_one():
    solver = OSQPBuildSolver(kernel="numpy")
    first = solver.solve(head_on())
    assert first.info["hot_start"] is False and solver.stats["hot_starts"] == 0
    again = solver.solve(head_on())
    assert again.info["hot_start"] is True and solver.stats["hot_starts"] == 1
    assert again.status is SolveStatus.OPTIMAL
    assert np.abs(again.u - first.u).max() <= 1e-9
    changed = solver.solve(free_path())           # nothing active any more: the guess is wrong, ADMM solves it
    exact = ARBITER.solve(free_path())
    assert changed.info["hot_start"] is False
    assert changed.status is SolveStatus.OPTIMAL and np.abs(changed.u - exact.u).max() <= 1e-7


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
@pytest.mark.parametrize("name", ["crossing-discs", "narrow-wide", "crossing", "narrow"])
def test_closed_loop_controls_with_and_without_hot_start(kernel, name):
    scenario = reference.builtin_scenario(name)
    hot, cold = OSQPBuildSolver(kernel=kernel), OSQPBuildSolver(hot_start=False)
    traces = [reference.simulate(scenario, reference.make_controller("cbfqp", scenario, solver=s), steps=40)
              for s in (hot, cold)]
    assert hot.stats["hot_starts"] > 0.5 * 40 * len(scenario.agents)     # it is the common path ...
    assert cold.stats["hot_starts"] == cold.stats["active_set"] == 0
    if kernel == "compiled":                                                # ... and settles every other QP
        assert hot.stats["setups"] == 0 and hot.stats["hot_starts"] + hot.stats["active_set"] == 40 * len(
            scenario.agents)
    gap = np.abs(traces[0].controls - traces[1].controls).max()
    assert gap <= 1e-6                                                      # ... and changes nothing


def test_a_singular_guess_among_regular_ones_is_refused_without_a_warning():
    """An obstacle at exactly d_m makes (3b) a row on v alone (B = 0); held
    with the box's v >= v_min the two rows are dependent: that block gets NaN
    (and fails the KKT check), the head-on block beside it is solved, and the
    NaN raises no floating-point warning (warnings are errors in reference.*)."""
    wall = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], obstacle_points=[[0.1, 0.0]], curvature=[math.inf])
    batch = assemble([wall, head_on()], padding_for(1, 1, 0))
    pat = batch.pattern
    assert batch.A[0, pat.pos_alpha[0]] == 0.0
    signs = np.zeros((2, pat.n_con), np.int8)
    signs[0, [0, pat.n_rows]] = -1
    signs[1] = active_signs(_exact_multipliers(batch, head_on(), 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        z, y, held = solve_on_active_set(batch, signs)
    assert np.isnan(z[0]).all() and np.isnan(y[0, signs[0] != 0]).all()
    assert z[1, 0] == pytest.approx(HEAD_ON_V, abs=1e-13)
    assert not kkt_residuals(batch, z, y, held=held).passed(KKTTolerances())[0]


def _exact_multipliers(batch, problem, k):
    """The exact multipliers of ``problem`` in block k's padded layout."""
    return batch.padded_duals(k, DAQPArbiter().solve(problem).duals)
