"""The CBF-QP baseline controller: wiring (who is connected, u_prev, neighbour
controls, fallback), registry, and closed loops on ``apartment``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

import reference
from reference.cbfqp import CBFQPController
from reference.controller import State
from reference.dynamics import integrate
from reference.qp.cvxpy_ref import CvxpyReferenceSolver
from reference.qp.problem import LocalSolution, QPParams, SolveStatus


class Spy:
    """A solver that records every problem it is given."""

    def __init__(self, inner=None, fail_after: int | None = None):
        self.inner = inner or CvxpyReferenceSolver()
        self.problems = []
        self.fail_after = fail_after

    def solve(self, problem):
        self.problems.append(problem)
        if self.fail_after is not None and len(self.problems) > self.fail_after:
            return LocalSolution(u=np.full(2, np.nan), status=SolveStatus.INFEASIBLE, info={"why": "test"})
        return self.inner.solve(problem)


def _shape(obstacle):
    if obstacle.kind == "circle":
        return shapely.Point(obstacle.center).buffer(obstacle.radius, 256)
    if obstacle.kind == "box":
        return shapely.box(*obstacle.min, *obstacle.max)
    return shapely.Polygon(obstacle.vertices)


def sample_clearances(trace):
    """Smallest agent-agent and agent-obstacle distances over all samples,
    computed with numpy and shapely (not with the controller's geometry)."""
    p = trace.poses[..., :2]
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)
    n = p.shape[1]
    d[:, np.arange(n), np.arange(n)] = np.inf
    shapes = [_shape(o) for o in trace.scenario.obstacles]
    obstacle = min(float(s.distance(shapely.Point(q))) for s in shapes for q in p.reshape(-1, 2))
    return float(d.min()), obstacle


def assert_trace_consistent(trace):
    dt = trace.scenario.params.dt
    for k in range(trace.n_steps):
        expected = integrate(trace.poses[k], trace.controls[k], dt)
        assert np.allclose(trace.poses[k + 1], expected, atol=1e-12), f"step {k}"


def test_registered_as_cbfqp_with_the_cvxpy_solver():
    scenario = reference.builtin_scenario("apartment")
    assert "cbfqp" in reference.controller_names() and reference.uses_solver("cbfqp")
    assert "cvxpy" in reference.solver_names()
    controller = reference.make_controller("cbfqp", scenario, solver="cvxpy")
    assert isinstance(controller, CBFQPController)
    assert isinstance(controller.solver, CvxpyReferenceSolver)
    with pytest.raises(reference.ControllerError, match="unknown solver"):
        reference.make_controller("cbfqp", scenario, solver="no-such-solver")
    with pytest.raises(reference.ControllerError, match="fallback"):
        CBFQPController(scenario, solver="cvxpy", fallback="explode")
    with pytest.raises(reference.ControllerError, match="neighbour_velocity"):
        CBFQPController(scenario, solver="cvxpy", neighbour_velocity="psychic")


def test_problems_carry_u_prev_neighbour_controls_and_all_same_group_connections():
    scenario = reference.builtin_scenario("crossing")  # two groups of five
    spy = Spy()
    controller = CBFQPController(scenario, solver=spy, neighbour_velocity="previous")
    trace = reference.simulate(scenario, controller, steps=3)
    n = scenario.n_agents
    assert len(spy.problems) == 3 * n
    radius = scenario.params.sensing_radius
    for k in range(3):
        for problem in spy.problems[k * n:(k + 1) * n]:
            i = problem.agent
            expected_prev = np.zeros(2) if k == 0 else trace.controls[k - 1, i]
            assert np.array_equal(problem.u_prev, expected_prev)
            applied = np.zeros((n, 2)) if k == 0 else trace.controls[k - 1]
            assert np.array_equal(problem.neighbour_controls, applied[problem.neighbour_ids])
            dist = np.linalg.norm(trace.poses[k, :, :2] - trace.poses[k, i, :2], axis=1)
            in_range = {j for j in range(n) if j != i and dist[j] <= radius}
            assert set(problem.neighbour_ids.tolist()) == in_range
            same = {j for j in in_range if scenario.groups[j] == scenario.groups[i]}
            assert set(problem.neighbour_ids[:problem.n_connected].tolist()) == same
            assert np.array_equal(problem.goal, scenario.goals[i])


def test_default_takes_neighbours_as_still():
    scenario = reference.builtin_scenario("crossing")
    spy = Spy()
    reference.simulate(scenario, CBFQPController(scenario, solver=spy), steps=3)
    assert all(not p.neighbour_controls.any() for p in spy.problems)


def test_failed_solves_get_the_fallback_and_are_recorded():
    scenario = reference.builtin_scenario("apartment")
    n = scenario.n_agents
    stop = CBFQPController(scenario, solver=Spy(fail_after=n))  # step 0 solves, then every solve fails
    trace = reference.simulate(scenario, stop, steps=3)
    assert np.all(trace.controls[1:] == 0.0)
    assert (trace.qp[trace.qp.step > 0].fallback == 1).all()
    assert (trace.qp[trace.qp.step > 0].status == "infeasible").all()
    assert (trace.qp[trace.qp.step == 0].status == "optimal").all()
    hold = CBFQPController(scenario, solver=Spy(fail_after=n), fallback="previous")
    trace = reference.simulate(scenario, hold, steps=3)
    assert np.any(trace.controls[0] != 0.0)
    assert np.array_equal(trace.controls[1], trace.controls[0])
    assert np.array_equal(trace.controls[2], trace.controls[0])


def test_decision_reports_goals_statuses_and_records():
    scenario = reference.builtin_scenario("apartment")
    controller = CBFQPController(scenario, solver="cvxpy")
    state = State(step=0, t=0.0, poses=scenario.starts.copy(), controls=np.zeros((scenario.n_agents, 2)))
    decision = controller.step(state)
    assert decision.controls.shape == (scenario.n_agents, 2)
    assert decision.qp_status == ("optimal",) * scenario.n_agents
    assert np.array_equal(decision.goals, scenario.goals)
    assert [r["agent"] for r in decision.qp] == list(range(scenario.n_agents))
    assert np.all(np.abs(decision.controls[:, 0]) <= scenario.params.v_max + 1e-9)
    assert np.all(decision.controls[:, 0] > 0)  # every agent sets off toward its goal at t = 0


def test_short_closed_loop_on_apartment_is_consistent_and_makes_progress():
    scenario = reference.builtin_scenario("apartment")
    controller = reference.make_controller("cbfqp", scenario, solver="cvxpy")
    trace = reference.simulate(scenario, controller, steps=40, solver="cvxpy", controller_name="cbfqp")
    assert_trace_consistent(trace)
    assert len(trace.qp) == 40 * scenario.n_agents
    assert set(trace.qp.status) <= {s.value for s in SolveStatus}
    assert np.all(np.abs(trace.controls[..., 0]) <= scenario.params.v_max + 1e-12)
    start = np.linalg.norm(scenario.starts[:, :2] - scenario.goals, axis=1)
    end = np.linalg.norm(trace.poses[-1, :, :2] - scenario.goals, axis=1)
    assert np.mean(start - end) > 0.3  # 4 s: the team is on its way


def test_short_closed_loop_with_reciprocal_neighbours_is_safe():
    scenario = reference.builtin_scenario("apartment")
    controller = CBFQPController(scenario, solver="cvxpy")
    assert controller.neighbour_velocity == "zero"
    trace = reference.simulate(scenario, controller, steps=80)
    assert_trace_consistent(trace)
    agents, obstacles = sample_clearances(trace)
    p = scenario.params
    assert agents >= p.agent_clearance - 1e-9, agents
    assert obstacles >= p.safety_distance - 1e-9, obstacles


@pytest.mark.slow
def test_sealed_apartment_closed_loop_with_the_default_options_is_safe_and_stalls():
    """The full run with the defaults (A11 "zero", neighbours taken as still): no sample
    within the safety distances, and, as the paper reports for the CBF-QP
    baseline, the team stalls behind the sealing wall short of the goals."""
    scenario = reference.builtin_scenario("apartment-sealed")
    controller = CBFQPController(scenario, solver="cvxpy")
    assert controller.neighbour_velocity == "zero"
    trace = reference.simulate(scenario, controller)
    assert_trace_consistent(trace)
    agents, obstacles = sample_clearances(trace)
    p = scenario.params
    assert agents >= p.agent_clearance - 1e-9, agents
    assert obstacles >= p.safety_distance - 1e-9, obstacles
    assert (trace.qp.status == "optimal").all()
    start = np.linalg.norm(scenario.starts[:, :2] - scenario.goals, axis=1)
    end = np.linalg.norm(trace.poses[-1, :, :2] - scenario.goals, axis=1)
    assert np.mean(start - end) > 1.5
    assert np.sum(end <= p.goal_tolerance) < scenario.n_agents


@pytest.mark.slow
def test_finding_previous_neighbour_velocities_collide_on_sealed_apartment():
    """A11 finding: with neighbours' previously applied controls each agent
    must cancel their predicted approach by itself; with free alphas (A7) the
    QP pays alpha ~ 1/B instead, and the sampled barrier crosses zero (agents
    2 and 4 at 0.199 m at step 36 of ``apartment-sealed``)."""
    scenario = reference.builtin_scenario("apartment-sealed")
    trace = reference.simulate(scenario, CBFQPController(scenario, solver="cvxpy", neighbour_velocity="previous"),
                               steps=60)
    assert_trace_consistent(trace)
    agents, _ = sample_clearances(trace)
    assert agents < scenario.params.agent_clearance - 1e-4, agents


def test_qp_params_override():
    scenario = reference.builtin_scenario("apartment")
    params = dataclasses.replace(QPParams.from_params(scenario.params), v_min=0.0)
    spy = Spy()
    CBFQPController(scenario, solver=spy, qp_params=params).step(
        State(step=0, t=0.0, poses=scenario.starts.copy(), controls=np.zeros((scenario.n_agents, 2))))
    assert all(pr.params.v_min == 0.0 for pr in spy.problems)
