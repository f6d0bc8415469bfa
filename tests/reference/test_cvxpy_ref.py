"""The cvxpy/Clarabel reference solver of QP (3): known answers, statuses,
and robustness on generated instances near the boundaries."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import event, example, given, note, settings
from hypothesis import strategies as st

from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.barriers import agent_distance_barrier, connectivity_distance_barrier
from reference.qp.certificate import certify, dense_qp
from reference.qp.cvxpy_ref import CvxpyReferenceSolver
from reference.qp.problem import LocalProblem, LocalSolution, QPParams, SolveStatus

from .qp_cases import HEAD_ON_V, connectivity_edge, connectivity_edge_v, free_path, head_on, make_problem

SOLVER = CvxpyReferenceSolver()


def test_head_on_agent_reverses_and_the_approach_rate_meets_3d():
    problem = head_on()
    sol = SOLVER.solve(problem)
    assert sol.status is SolveStatus.OPTIMAL
    v, omega = sol.u
    assert v == pytest.approx(HEAD_ON_V, abs=1e-7)
    assert omega == pytest.approx(0.0, abs=1e-7)
    # approach rate of the distance: d/dt ||p_i - p_j|| = -(v + 0.3); the
    # agent brakes past zero, so the pair closes at 0.2065 m/s instead of 0.6
    closing = v + 0.3
    assert closing == pytest.approx(0.3 + HEAD_ON_V, abs=1e-7)
    assert closing < 0.21
    b = agent_distance_barrier(problem.pose, problem.neighbour_poses[0][:2], 0.1)
    alpha = sol.block(problem.layout, "alpha_agent_p")[0]
    bdot = b.time_derivative(0.0, sol.u, np.array([-0.3, 0.0]))
    assert bdot == pytest.approx(-alpha * b.value, abs=1e-7)  # (3d) active
    assert alpha == pytest.approx(12 * closing, abs=1e-6)


def test_agent_at_the_connectivity_boundary_moving_away_is_held_back():
    problem = connectivity_edge(gap=1e-3)
    sol = SOLVER.solve(problem)
    assert sol.status is SolveStatus.OPTIMAL
    v = sol.u[0]
    assert v == pytest.approx(connectivity_edge_v(1e-3), rel=1e-6)
    assert 0 < v < 0.0011  # 0.3 m/s without the edge (below)
    b = connectivity_distance_barrier(problem.pose, problem.neighbour_poses[0][:2], 1.7)
    alpha = sol.block(problem.layout, "alpha_conn_p")[0]
    assert b.time_derivative(0.0, sol.u) == pytest.approx(-alpha * b.value, abs=1e-9)  # (3f) active
    unconnected = dataclasses.replace(problem, n_connected=0)
    assert SOLVER.solve(unconnected).u[0] == pytest.approx(0.3, abs=1e-7)


def test_free_path_drives_toward_the_goal_at_full_speed():
    problem = free_path()
    sol = SOLVER.solve(problem)
    assert sol.status is SolveStatus.OPTIMAL
    assert sol.u[0] == pytest.approx(problem.params.v_max, abs=1e-7)
    assert sol.u[1] == pytest.approx(0.0, abs=1e-7)
    delta_p = sol.block(problem.layout, "delta")[0]
    assert delta_p == pytest.approx(2.0 - 2.0 * 0.3, abs=1e-6)  # (3h) active: -2 v - delta = -V_p


def test_goal_behind_turns_the_agent_and_reversal_is_allowed():
    problem = make_problem([0.0, 0.0, 0.0], [-2.0, 0.5])
    sol = SOLVER.solve(problem)
    assert sol.status is SolveStatus.OPTIMAL
    eps_g = -math.atan2(0.5, -2.0)  # theta - theta_ig, negative: turn left
    assert sol.u[1] > 0.5 and eps_g < 0
    assert sol.u[0] < 0  # backing toward the goal helps V_p


def test_obstacle_ahead_on_the_safety_boundary_allows_no_approach():
    # wall face 0.1 m ahead (B_{l,p} = 0): (3b) becomes (d . e) v >= 0, d . e = -0.1
    problem = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], u_prev=[0.3, 0.0],
                           obstacle_points=[[0.1, 0.0]], curvature=[math.inf])
    sol = SOLVER.solve(problem)
    assert sol.status is SolveStatus.OPTIMAL
    assert sol.u[0] <= 1e-8


def test_objective_and_z_layout():
    problem = make_problem([0.0, 0.0, 0.3], [1.0, 1.0], u_prev=[0.1, 0.2],
                           neighbours=[[0.5, 0.2, 1.0], [-0.4, 0.1, 0.0]], controls=[[0.1, 0.0], [0.0, 0.3]],
                           n_connected=1, obstacle_points=[[0.0, -0.4]], curvature=[0.9])
    sol = SOLVER.solve(problem)
    assert sol.status is SolveStatus.OPTIMAL
    assert sol.z.shape == (problem.layout.size,) == (2 + 2 * 1 + 2 * 2 + 2 * 1 + 2,)
    qp = dense_qp(problem)
    assert sol.objective == pytest.approx(0.5 * sol.z @ qp.Q @ sol.z + qp.F @ sol.z, rel=1e-12)
    assert np.array_equal(sol.u, sol.z[:2])
    assert sol.duals.shape == (len(qp.labels),)
    assert sol.solve_time > 0 and sol.info["cvxpy_status"] == "optimal"


def test_duals_follow_the_documented_sign_convention():
    problem = head_on()
    sol = SOLVER.solve(problem)
    qp = dense_qp(problem)
    rows = dict(zip(qp.labels, sol.duals))
    # (3d) is a ">=" row active at its lower bound: y <= 0; (3h) a "<=" row at its upper bound: y >= 0
    assert rows["3d[0]"] < -1.0
    assert rows["3h"] > 1.0
    assert np.max(np.abs(qp.Q @ sol.z + qp.F + qp.A.T @ sol.duals)) < 1e-7
    # the same multipliers as the certificate's NNLS estimate
    estimate = certify(problem, LocalSolution(u=sol.u, status=sol.status, z=sol.z))
    assert estimate.duals_estimated and estimate.ok
    assert np.allclose(estimate.duals, sol.duals, atol=1e-5)


def test_cached_programs_do_not_leak_values_between_solves():
    a, b = head_on(), connectivity_edge()
    fresh = CvxpyReferenceSolver()
    first = fresh.solve(a).z
    other = dataclasses.replace(a, neighbour_poses=np.array([[0.25, 0.05, 2.0]]), u_prev=np.array([-0.1, 0.5]))
    fresh.solve(other)
    fresh.solve(b)
    assert np.allclose(fresh.solve(a).z, first, atol=1e-10)
    assert np.allclose(CvxpyReferenceSolver().solve(other).z, fresh.solve(other).z, atol=1e-10)


def test_bad_input_is_an_error_status_not_an_exception():
    nan_pose = make_problem([math.nan, 0.0, 0.0], [1.0, 0.0], neighbours=[[0.5, 0.0, 0.0]])
    sol = SOLVER.solve(nan_pose)
    assert sol.status is SolveStatus.ERROR
    assert sol.info["message"]
    assert np.all(np.isnan(sol.u)) and sol.z is None
    bad_count = dataclasses.replace(head_on(), n_connected=3)
    sol = SOLVER.solve(bad_count)
    assert sol.status is SolveStatus.ERROR and "n_connected" in sol.info["message"]


def test_infeasible_instance_is_reported_infeasible():
    # a neighbour exactly on the safety boundary (B_{ij,p} = 0, so no alpha
    # helps) closing in faster than the agent can back off:
    # (3d) needs -0.2 v >= 0.2 * 0.4, i.e. v <= -0.4 < v_min = -0.3
    params = QPParams(alpha_min=0.0, alpha_max=5.0)
    problem = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[0.2, 0.0, math.pi]],
                           controls=[[0.4, 0.0]], params=params)
    sol = SOLVER.solve(problem)
    assert sol.status is SolveStatus.INFEASIBLE
    assert sol.info["cvxpy_status"] == "infeasible"
    assert not sol.status.ok


def test_inaccurate_when_the_certificate_fails():
    loose = CvxpyReferenceSolver(settings={"max_iter": 3, "tol_gap_abs": 1e-10}, certificate_tol=1e-6)
    sol = loose.solve(head_on())
    assert sol.status in (SolveStatus.MAX_ITER, SolveStatus.INACCURATE)
    strict = CvxpyReferenceSolver(certificate_tol=1e-18)
    sol = strict.solve(head_on())
    assert sol.status is SolveStatus.INACCURATE
    assert sol.info["certificate"] != "ok"


@settings(max_examples=60)
@given(local_qp_problems(params=qp_params(), max_violation=0.005))
def test_generated_problems_near_the_boundaries_are_solved_and_every_status_reported(problem):
    sol = SOLVER.solve(problem)
    note(f"status {sol.status} info {dict(sol.info)}")
    assert isinstance(sol.status, SolveStatus)
    if sol.status is SolveStatus.OPTIMAL:
        cert = certify(problem, sol)
        assert cert.ok, cert.reason
        assert np.all(np.isfinite(sol.z)) and np.isfinite(sol.objective)
        p = problem.params
        assert p.v_min - 1e-7 <= sol.u[0] <= p.v_max + 1e-7
        assert abs(sol.u[1]) <= p.omega_max + 1e-7
    elif sol.status is SolveStatus.INACCURATE:
        assert sol.info["certificate"] != "ok"  # the reason is carried, not dropped
    elif sol.status is SolveStatus.ERROR:
        assert sol.info.get("message") or sol.info.get("cvxpy_status")
    else:
        assert sol.info["cvxpy_status"] not in ("optimal", "optimal_inaccurate")


@settings(max_examples=40)
@given(local_qp_problems(max_violation=0.0))
@example(head_on())                       # off the boundary, with CBF rows: the claim is always tried
@example(connectivity_edge(gap=0.1))
def test_free_alphas_keep_every_problem_off_the_boundary_feasible(problem):
    """With the paper's free alphas (A7) a CBF row can only bind when its
    barrier is exactly zero; every generated problem whose barriers are all
    nonzero must be solved to a certified optimum.

    The generator aims at the boundaries, so most of its problems have a
    barrier within 1e-3 of zero (filtering them out with ``assume`` would
    trip hypothesis's health check): those are checked for a stated reason
    instead, and the explicit examples keep the claim itself tried."""
    qp = dense_qp(problem)
    cbf = [k for k, label in enumerate(qp.labels) if label[:2] in ("3b", "3c", "3d", "3e", "3f", "3g")]
    barrier_values = [qp.A[k][2:-2][qp.A[k][2:-2] != 0] for k in cbf]
    sol = SOLVER.solve(problem)
    off_boundary = all(len(v) and np.min(np.abs(v)) >= 1e-3 for v in barrier_values)
    event("off the boundary" if off_boundary else "on or near a boundary")
    if off_boundary:
        assert sol.status is SolveStatus.OPTIMAL, dict(sol.info)
        assert sol.info["certificate"] == "ok"
    # a barrier on (or within 1e-3 of) its boundary: feasibility there is
    # Theorem 1's assumption, not a fact, and with B ~ 1e-6 the optimal
    # alpha ~ 1/B makes the objective ~1e8, beyond a certified optimum at
    # 1e-6 relative accuracy: such a solve may be INACCURATE, but says why
    elif sol.status is SolveStatus.OPTIMAL:
        assert sol.info["certificate"] == "ok"
    elif sol.z is not None:
        assert sol.status is SolveStatus.INACCURATE and sol.info["certificate"] != "ok"
    else:
        assert np.isnan(sol.u).all() and ("cvxpy_status" in sol.info or "message" in sol.info)


def test_a_goal_within_its_resolution_is_reached():
    """grad V_theta = eps_g perp(p_g - p) / ||p_g - p||^2 has norm |eps_g| / ||p_g - p||:
    at 1e-15 m from the goal (3i) had coefficients ~1e15 that no assembly
    could round alike and Clarabel could not certify.  Within
    GOAL_RESOLUTION = 1e-8 m the agent is at its goal (A8: eps_g := 0,
    g_g := 0), so the QP is the one exactly at the goal: with u_prev = 0,
    (3h) reads -delta_p <= 0 and (3i) -delta_theta <= thr^2 / 2, so u = 0,
    delta = (0, -thr^2 / 2)."""
    thr = QPParams().theta_goal_threshold
    for distance in (0.0, 1e-15, 1e-9):
        sol = SOLVER.solve(make_problem([0.0, 0.0, 0.0], [distance * math.cos(1.0), distance * math.sin(1.0)]))
        assert sol.status is SolveStatus.OPTIMAL, distance
        np.testing.assert_allclose(sol.u, [0.0, 0.0], atol=1e-9)
        np.testing.assert_allclose(sol.z[-2:], [0.0, -0.5 * thr**2], atol=1e-9)
    # 1e-6 m away the bearing counts: eps_g = -1 and c_v = sin(1) / 1e-6 in (3i), which v meets
    # at a cost ~1e-12 (v ~ -1.8e-6; the optimum is that flat in v, so Clarabel's v is good to
    # ~1e-5 only), leaving delta_theta free at -1 instead of -thr^2 / 2
    close = SOLVER.solve(make_problem([0.0, 0.0, 0.0], [1e-6 * math.cos(1.0), 1e-6 * math.sin(1.0)]))
    assert close.status is SolveStatus.OPTIMAL
    assert close.z[-1] == pytest.approx(-1.0, abs=1e-8)
    assert -1e-4 < close.u[0] < 0.0


@settings(max_examples=15)
@given(st.lists(local_qp_problems(max_neighbours=3, max_obstacles=2, params=qp_params()), min_size=3, max_size=3))
def test_answers_do_not_depend_on_earlier_solves(problems):
    """The oracle is a function of its input: a solver that has solved other
    problems (same cached program) returns bit-identical answers to a fresh
    one (cvxpy's default warm start would reuse Clarabel's state)."""
    shared = CvxpyReferenceSolver()
    first = [shared.solve(p) for p in problems]
    again = [shared.solve(p) for p in reversed(problems)][::-1]
    for p, a, b in zip(problems, first, again):
        fresh = CvxpyReferenceSolver().solve(p)
        assert a.status is b.status is fresh.status
        if a.z is not None:
            assert np.array_equal(a.z, b.z) and np.array_equal(a.z, fresh.z)


def test_a_solve_that_cycles_is_retried_with_shorter_steps():
    """A QP (3) on which Clarabel's default steps cycle until the iteration
    limit: the reference retries it and agrees with the exact active-set solve."""
    import json
    from pathlib import Path

    from reference.registry import make_solver

    problem = LocalProblem.from_json(json.loads((Path(__file__).with_name("data") / "clarabel_cycle.json").read_text()))
    stuck = CvxpyReferenceSolver(settings={"max_iter": 1000}, retry=None).solve(problem)
    assert stuck.status is SolveStatus.MAX_ITER and not stuck.info["retried"]   # more iterations do not help
    solved = CvxpyReferenceSolver().solve(problem)
    exact = make_solver("exact").solve(problem)
    assert solved.status is SolveStatus.OPTIMAL and solved.info["retried"]
    assert exact.status is SolveStatus.OPTIMAL and np.abs(solved.u - exact.u).max() < 1e-7
