"""The centralized MPC baseline (reference.mpc): model, constraints at the
samples, goal reaching, warm start, fallback records, registry and CLI."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import casadi as ca
import numpy as np
import pandas as pd
import pytest

import reference
from reference.mpc import QP_COLUMNS, MPCController, MPCFallbackSource, MPCStatus
from reference.mpc_geometry import faces, reach_steps, separating_halfplanes
from reference.mpc_model import connectivity_edges, safe_sinc
from reference.obstacles import distances

FALSIFY = [sys.executable, "-m", "falsify"]


def head_on() -> reference.Scenario:
    """Two agents swapping places on a line (a 0.04 m offset breaks the symmetry)."""
    return reference.Scenario(
        "head-on", reference.Params(max_steps=200),
        (reference.Agent((-1.0, 0.02, 0.0), (1.0, 0.02), 0), reference.Agent((1.0, -0.02, np.pi), (-1.0, -0.02), 1)),
    )


def obstacle_course() -> reference.Scenario:
    """One agent past a triangle, a disc and a box that graze its straight route."""
    obstacles = (
        reference.Polygon(((-0.3, 0.03), (0.3, 0.03), (0.0, 0.5))),
        reference.Circle((-0.8, -0.33), 0.3),
        reference.Box((0.6, -0.5), (0.9, -0.03)),
    )
    return reference.Scenario("course", reference.Params(max_steps=300),
                              (reference.Agent((-1.5, 0.0, 0.0), (1.5, 0.0)),), obstacles)


def first_state(s: reference.Scenario) -> reference.State:
    return reference.State(step=0, t=0.0, poses=s.starts.copy(), controls=np.zeros((s.n_agents, 2)))


# -- model --------------------------------------------------------------------


def test_safe_sinc_matches_numpy_on_both_branches_and_is_finite_at_zero() -> None:
    s = ca.SX.sym("s")
    f = ca.Function("f", [s], [safe_sinc(s), ca.jacobian(safe_sinc(s), s)])
    for value in (0.0, 1e-6, -5e-4, 1e-3, -0.05, 0.1, 1.3):
        sinc, slope = (float(x) for x in f(value))
        assert sinc == pytest.approx(np.sinc(value / np.pi), abs=1e-15)
        assert np.isfinite(slope)


def test_predicted_first_pose_is_the_simulators_exact_arc() -> None:
    s = reference.builtin_scenario("apartment")
    c = MPCController(s, horizon=10)
    decision = c.step(first_state(s))
    predicted = c.plan[0, 2:].T  # x, y, theta at t_1, shape (N, 3)
    simulated = reference.arc(s.starts, decision.controls, s.params.dt)
    assert np.abs(predicted - simulated).max() < 1e-7


# -- constraints and goals ----------------------------------------------------


def test_head_on_swap_keeps_two_d_m_at_every_sample_and_reaches_both_goals() -> None:
    s = head_on()
    c = MPCController(s, horizon=10)
    trace = reference.simulate(s, c)
    d = np.linalg.norm(trace.poses[:, 0, :2] - trace.poses[:, 1, :2], axis=1)
    assert d.min() >= s.params.agent_clearance
    assert trace.summary["agents_at_goal"] == 2
    assert all(h.status is MPCStatus.SOLVED or h.status is MPCStatus.ACCEPTABLE for h in c.history)


def test_obstacle_course_keeps_d_m_from_polygon_disc_and_box_and_reaches_the_goal() -> None:
    s = obstacle_course()
    c = MPCController(s, horizon=10)
    trace = reference.simulate(s, c)
    points = trace.poses[:, 0, :2]
    for o in s.obstacles:
        assert distances(o, points).min() >= s.params.safety_distance
    assert trace.summary["agents_at_goal"] == 1
    assert not any(h.fallback for h in c.history)


def test_connectivity_edges_are_the_initial_proximity_edges_within_each_group() -> None:
    s = reference.builtin_scenario("crossing")
    edges = connectivity_edges(s, "initial")
    assert len(edges) == 20  # two plus-shaped groups of 5, all pairs within R_s
    assert np.all(s.groups[edges[:, 0]] == s.groups[edges[:, 1]])
    tree = connectivity_edges(s, "tree")
    assert len(tree) == 8 and {tuple(e) for e in tree} <= {tuple(e) for e in edges}
    assert len(connectivity_edges(s, "none")) == 0


def test_connectivity_edges_stay_within_the_sensing_radius_at_the_samples() -> None:
    s = reference.builtin_scenario("apartment")
    c = MPCController(s, horizon=10)
    trace = reference.simulate(s, c, steps=40)
    e = c.maintained_edges
    d = np.linalg.norm(trace.poses[:, e[:, 0], :2] - trace.poses[:, e[:, 1], :2], axis=-1)
    assert d.max() <= s.params.sensing_radius


# -- geometry -----------------------------------------------------------------


@pytest.mark.parametrize("obstacle", [
    reference.Box((-0.5, -0.2), (0.4, 0.3)),
    reference.Polygon(((0.0, 0.0), (1.0, 0.2), (0.7, 0.9), (-0.2, 0.6))),
])
def test_separating_halfplanes_support_the_obstacle_and_bound_the_distance_from_below(obstacle) -> None:
    rng = np.random.default_rng(7)
    points = rng.uniform(-1.5, 2.0, size=(400, 2))
    normals, offsets = separating_halfplanes(obstacle, points)
    # Every point of the obstacle satisfies n . q <= b: checked on a dense sample of it.
    inside = rng.uniform(-1.5, 2.0, size=(20000, 2))
    inside = inside[distances(obstacle, inside) == 0]
    assert len(inside) > 100
    assert np.max(inside @ normals.T - offsets[None]) <= 1e-12
    lower = np.einsum("pk,pk->p", normals, points) - offsets
    dist = distances(obstacle, points)
    assert np.all(lower <= dist + 1e-12)
    outside = dist > 0
    assert np.allclose(lower[outside], dist[outside])
    fn, fb = faces(obstacle)
    assert np.allclose(np.linalg.norm(fn, axis=1), 1.0)
    assert np.max(inside @ fn.T - fb[None]) <= 1e-12  # outward normals: the obstacle is on the inner side


def test_reach_steps_marks_the_first_step_that_can_close_the_clearance() -> None:
    active = reach_steps(np.array([0.0, 0.05, 0.5]), 0.03, 10)
    assert active.shape == (10, 3)
    assert active[:, 0].all()
    assert np.flatnonzero(active[:, 1])[0] == 1  # 0.05 - 2 * 0.03 <= 0 at step 2
    assert not active[:, 2].any()


def test_pruning_does_not_change_the_solution() -> None:
    s = reference.builtin_scenario("crossing")
    pruned, full = MPCController(s, horizon=10), MPCController(s, horizon=10, prune=False)
    u1 = pruned.step(first_state(s)).controls
    u2 = full.step(first_state(s)).controls
    assert pruned.history[0].active_rows < full.history[0].active_rows
    assert np.abs(u1 - u2).max() < 1e-4


# -- warm start and fallback ----------------------------------------------------


def test_warm_start_needs_fewer_ipopt_iterations_on_the_second_solve() -> None:
    s = reference.builtin_scenario("apartment")
    iterations = {}
    for warm in (True, False):
        c = MPCController(s, horizon=10, warm_start=warm)
        d = c.step(first_state(s))
        poses = reference.integrate(s.starts, d.controls, s.params.dt)
        c.step(reference.State(step=1, t=s.params.dt, poses=poses, controls=d.controls))
        assert [h.start for h in c.history] == ["cold", "warm" if warm else "cold"]
        assert all(h.status is MPCStatus.SOLVED for h in c.history)
        iterations[warm] = c.history[1].iterations
    assert iterations[True] < iterations[False]


def test_failed_first_solve_applies_zero_input_and_is_recorded() -> None:
    s = reference.builtin_scenario("apartment")
    c = MPCController(s, horizon=10, max_iter=1, feasibility_tol=1e-14)
    d = c.step(first_state(s))
    assert np.all(d.controls == 0.0)
    assert len(d.qp) == s.n_agents
    for record in d.qp:
        assert set(record) == set(QP_COLUMNS)
        assert record["status"] == "mpc_failed" and record["fallback"] == 1 and record["fallback_source"] == "zero"
        assert record["return_status"] == "Maximum_Iterations_Exceeded"
    assert c.history[0].fallback_source is MPCFallbackSource.ZERO


def test_failed_later_solve_applies_the_shifted_plan_and_is_recorded() -> None:
    s = reference.builtin_scenario("apartment")
    c = MPCController(s, horizon=10)
    d0 = c.step(first_state(s))
    plan = c.plan.copy()
    real_solve = c.problem.solve
    c.problem.solve = lambda *a, **k: dataclasses.replace(real_solve(*a, **k), max_violation=np.inf)
    poses = reference.integrate(s.starts, d0.controls, s.params.dt)
    d1 = c.step(reference.State(step=1, t=s.params.dt, poses=poses, controls=d0.controls))
    assert np.allclose(d1.controls, plan[1, :2].T)
    assert c.history[1].start == "cold_retry"  # the failed warm solve was repeated cold, failed again
    assert {r["status"] for r in d1.qp} == {"mpc_failed"}
    assert {r["fallback_source"] for r in d1.qp} == {"shifted_plan"}
    assert c.history[0].fallback_source is MPCFallbackSource.NONE
    assert c.history[1].fallback_source is MPCFallbackSource.SHIFTED_PLAN
    assert np.allclose(c.plan[:-1], plan[1:]) and np.all(c.plan[-1, :2] == 0.0)


def test_qp_records_reach_the_trace_with_the_documented_columns() -> None:
    s = head_on()
    trace = reference.simulate(s, reference.make_controller("mpc", s, horizon=20), steps=3)
    assert isinstance(trace.qp, pd.DataFrame)
    assert list(trace.qp.columns) == ["step", *QP_COLUMNS]
    assert len(trace.qp) == 3 * s.n_agents
    assert set(trace.qp["horizon"]) == {20}


# -- registry and CLI -----------------------------------------------------------


def test_registry_builds_mpc_with_a_horizon_and_rejects_bad_options() -> None:
    s = head_on()
    assert "mpc" in reference.controller_names() and not reference.uses_solver("mpc")
    assert reference.make_controller("mpc", s, horizon=20).options.horizon == 20
    with pytest.raises(reference.ControllerError, match="horizon"):
        reference.make_controller("mpc", s, horizon=0)
    with pytest.raises(reference.ControllerError, match="unknown option 'bogus'"):
        reference.make_controller("mpc", s, bogus=1)
    with pytest.raises(reference.ControllerError, match="takes no solver"):
        reference.make_controller("mpc", s, solver="osqp")


def test_cli_simulate_with_mpc_and_a_horizon_writes_the_qp_records(tmp_path) -> None:
    out = tmp_path / "apt"
    result = subprocess.run([*FALSIFY, "simulate", "apartment", "--controller", "mpc", "--horizon", "10",
                             "--steps", "5", "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    qp = pd.read_csv(out / "qp.csv")
    assert set(qp["status"]) <= {s.value for s in MPCStatus}
    assert set(qp["horizon"]) == {10}
    bad = subprocess.run([*FALSIFY, "simulate", "apartment", "--controller", "nominal", "--horizon", "10",
                          "--out", str(tmp_path / "x"), "--quiet"], capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "--horizon" in bad.stderr
