"""The OSQP build of QP (3) (reference.qp.osqp_build) and the exact arbiter (reference.qp.arbiter)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest

import reference
from falsify.evaluate import evaluate
from falsify.search.counterexample import Counterexample
from reference.qp import local_problems
from reference.qp.arbiter import DAQPArbiter
from reference.qp.certificate import certify
from reference.qp.cvxpy_ref import CvxpyReferenceSolver
from reference.qp.osqp_build import OSQPBuildSolver
from reference.qp.problem import LocalProblem, QPParams, SolveStatus
from tests.reference.qp_cases import HEAD_ON_V, connectivity_edge, connectivity_edge_v, free_path, head_on, make_problem

DATA = Path(__file__).parent / "data"
SOLVERS = {"osqp": OSQPBuildSolver, "osqp-block": lambda: OSQPBuildSolver(mode="block"), "daqp": DAQPArbiter}


@pytest.mark.parametrize("name", SOLVERS)
def test_hand_worked_instances(name):
    solver = SOLVERS[name]()
    sol = solver.solve(head_on())
    assert sol.status is SolveStatus.OPTIMAL
    assert sol.u[0] == pytest.approx(HEAD_ON_V, abs=1e-9)
    assert sol.u[1] == pytest.approx(0.0, abs=1e-9)
    sol = solver.solve(connectivity_edge(gap=1e-3))
    assert sol.u[0] == pytest.approx(connectivity_edge_v(1e-3), rel=1e-8)
    sol = solver.solve(free_path())
    assert sol.u[0] == pytest.approx(0.3, abs=1e-9)


@pytest.mark.parametrize("name", SOLVERS)
def test_solution_record_is_complete_and_certified(name):
    p = make_problem([0, 0, 0.3], [2, 1], u_prev=[0.1, 0.2], neighbours=[[0.5, 0.1, 1.0], [0.2, -0.4, 0.0]],
                     controls=[[0.2, 0.0], [0.1, 0.5]], n_connected=1, obstacle_points=[[1.0, 0.0]],
                     curvature=[math.inf])
    sol = SOLVERS[name]().solve(p)
    assert sol.status is SolveStatus.OPTIMAL
    assert sol.z.shape == (p.layout.size,)
    np.testing.assert_array_equal(sol.u, sol.z[:2])
    Q = np.ones(p.layout.size)
    F = np.r_[-p.u_prev, -np.ones(p.layout.size - 4), 1.0, 1.0]
    assert sol.objective == pytest.approx(0.5 * sol.z @ (Q * sol.z) + F @ sol.z, abs=1e-12)
    cert = certify(p, sol)
    assert cert.ok, cert.reason
    assert sol.solve_time > 0
    assert {"prim_res", "dual_res", "comp_res"} <= set(sol.info)


def test_infeasible_instance_is_reported_infeasible():
    # the cvxpy reference's infeasible case: B_{ij,p} = 0 and bounded alphas
    params = QPParams(alpha_min=0.0, alpha_max=5.0)
    p = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[0.2, 0.0, math.pi]], controls=[[0.4, 0.0]], params=params)
    for solver in (OSQPBuildSolver(), DAQPArbiter()):
        sol = solver.solve(p)
        assert sol.status is SolveStatus.INFEASIBLE
        assert not np.isfinite(sol.u).any()


def test_false_infeasibility_claim_is_recovered():
    # found by hypothesis: OSQP claims "primal infeasible" (with a Farkas
    # certificate that passes a 1e-6 check) on a feasible QP; the arbiter
    # solves it exactly.
    p = LocalProblem.from_json(json.loads((DATA / "osqp_false_infeasibility.json").read_text()))
    exact = DAQPArbiter().solve(p)
    sol = OSQPBuildSolver().solve(p)
    assert exact.status is SolveStatus.OPTIMAL
    assert sol.status is SolveStatus.OPTIMAL
    assert np.abs(sol.u - exact.u).max() <= 1e-7


def test_a_connected_pair_one_ulp_inside_r_c_is_feasible_and_certified():
    """Found by hypothesis: agent 0 at its goal, its connected neighbour 2.2e-16 m
    inside R_c and moving away at 0.25 m/s.  The connectivity barrier is
    ~1e-15 > 0, so the free alpha of (3f) can be ~1/B: QP (3) is feasible,
    with an objective ~1e30.  The build and the arbiter find that optimum and
    the certificate (another assembly) accepts it; Clarabel, at that scale,
    calls the QP infeasible.  A disagreement of rounding, settled for the
    build by the certificate (tests/reference/test_osqp_differential.py)."""
    from reference.qp.certificate import certify

    p = LocalProblem.from_json(json.loads((DATA / "pair-one-ulp-inside-r_c.json").read_text()))
    gap = p.params.connect_radius - float(np.linalg.norm(p.neighbour_poses[0, :2] - p.pose[:2]))
    assert 0 < gap < 1e-15
    for sol in (OSQPBuildSolver().solve(p), DAQPArbiter().solve(p)):
        assert sol.status is SolveStatus.OPTIMAL and sol.objective > 1e25
        assert certify(p, sol).ok


def test_touching_agents_are_solved_exactly():
    # from a campaign (3 agents on a circle, touching at 2 d_m: B ~ 0, multipliers ~3e5):
    # ADMM, DAQP and the reduced method each missed the KKT check by rounding; one
    # exact re-solve on the candidate's active set passes it
    p = LocalProblem.from_json(json.loads((DATA / "osqp_touching_agents.json").read_text()))
    exact = DAQPArbiter().solve(p)
    sol = OSQPBuildSolver(hot_start=False).solve(p)
    ref = CvxpyReferenceSolver().solve(p)
    assert exact.status is SolveStatus.OPTIMAL and sol.status is SolveStatus.OPTIMAL
    assert np.abs(sol.u - exact.u).max() <= 1e-9
    assert sol.info["recovered_by"].endswith("active-set")
    assert ref.status is SolveStatus.OPTIMAL and np.abs(sol.u - ref.u).max() <= 1e-3
    # the compiled kernel's dual active-set method settles it before OSQP is called
    kernel = OSQPBuildSolver().solve(p)
    assert kernel.status is SolveStatus.OPTIMAL and kernel.info["settled_by"] == "active-set"
    assert np.abs(kernel.u - exact.u).max() <= 1e-9


def test_the_campaign_divergence_run_has_every_solve_certified():
    # the closed loop the campaign flagged (160 of 600 solves INACCURATE where cvxpy certified all)
    data = json.loads((DATA / "divergence-feasibility-38d518dbe2f5.json").read_text())
    cex = Counterexample.from_json(data)
    run = evaluate(cex.scenario, cex.controller, property_ids=("feasibility",), steps=cex.steps)
    assert cex.controller.solver == "osqp"
    assert run.violated == () and run.margins["feasibility"] == 1.0


def test_solve_and_solve_many_and_both_modes_agree():
    s = reference.builtin_scenario("narrow")
    rng = np.random.default_rng(3)
    poses = s.starts.copy()
    poses[:, :2] += rng.normal(0, 0.02, poses[:, :2].shape)
    ctrl = rng.uniform(-0.2, 0.2, (s.n_agents, 2))
    problems = local_problems(s, poses, ctrl, ctrl, s.goals)
    many = OSQPBuildSolver().solve_many(problems)
    block = OSQPBuildSolver(mode="block").solve_many(problems)
    single = [OSQPBuildSolver().solve(p) for p in problems]
    exact = [DAQPArbiter().solve(p) for p in problems]
    for a, b, c, e in zip(many, block, single, exact):
        assert a.status is b.status is c.status is SolveStatus.OPTIMAL
        if e.status.ok:
            for x in (a, b, c):
                assert np.abs(x.u - e.u).max() <= 1e-7


def test_padding_grows_and_workspaces_persist():
    solver = OSQPBuildSolver(hot_start=False)     # every solve goes to the workspace
    p1 = head_on()
    solver.solve(p1)
    assert solver.stats["setups"] == 1
    solver.solve(p1)
    assert solver.stats["setups"] == 1 and solver.stats["updates"] == 1
    crowded = make_problem([0, 0, 0], [3, 0], neighbours=[[0.5 + 0.3 * k, 0.5, 0.0] for k in range(6)], n_connected=3)
    sol = solver.solve(crowded)
    assert sol.status is SolveStatus.OPTIMAL
    assert solver.stats["setups"] == 2          # agent 0 outgrew its padding: set up again
    assert sol.z.shape == (crowded.layout.size,)
    again = solver.solve(p1)                    # back to one neighbour: same (larger) workspace
    assert solver.stats["setups"] == 2
    assert again.u[0] == pytest.approx(HEAD_ON_V, abs=1e-9)


def test_alpha_bounds_are_honoured():
    params = QPParams(alpha_min=-0.5, alpha_max=0.5)
    p = dataclasses.replace(head_on(), params=params)
    for solver in (OSQPBuildSolver(), DAQPArbiter()):
        sol = solver.solve(p)
        assert sol.status in (SolveStatus.OPTIMAL, SolveStatus.INFEASIBLE)
        if sol.status.ok:
            alphas = sol.z[p.layout.alphas]
            assert alphas.min() >= -0.5 - 1e-9 and alphas.max() <= 0.5 + 1e-9
            assert certify(p, sol).ok


def test_registered_solvers():
    assert {"osqp", "daqp"} <= set(reference.solver_names())
    assert isinstance(reference.make_solver("osqp"), OSQPBuildSolver)
    assert isinstance(reference.make_solver("daqp"), DAQPArbiter)
    assert reference.DEFAULT_SOLVER == "osqp"


def test_settings_are_validated():
    with pytest.raises(ValueError, match="mode"):
        OSQPBuildSolver(mode="parallel")
    with pytest.raises(ValueError, match="recover_with"):
        OSQPBuildSolver(recover_with="cvxpy")


def test_padding_grown_for_connected_neighbours_never_exceeds_the_neighbour_slots():
    """Regression (found by the gate): a persistent solver that first saw a
    problem with 2 unconnected neighbours and then one with 4 connected
    neighbours grew 6 connected slots for 4 neighbour slots and crashed."""
    import json
    from pathlib import Path

    from reference.qp import LocalProblem
    from reference.qp.osqp_assembly import Padding

    grown = Padding(6, 4, 0, False).grown(0, 4, 4, False)
    assert grown.connected <= grown.neighbours
    sequence = json.loads((Path(__file__).parent / "data" / "osqp_padding_sequence.json").read_text())
    solver = reference.make_solver("osqp")
    for data in sequence:
        solution = solver.solve(LocalProblem.from_json(data))
        assert solution.status.ok or solution.status.value in ("infeasible", "inaccurate", "max_iter")


def test_hard_rows_meeting_at_a_vertex_are_recovered_by_the_arbiter():
    """Found by a long differential run: neighbours exactly at 2 d_m (B = 0 on
    their (3d) rows) meet at v = 0; the padded block's multipliers are not
    unique and grow to ~1e30, so ADMM, DAQP and the reduced method on that
    block all miss the KKT check.  The arbiter on the unpadded problem passes
    its own check, and the build takes its answer."""
    p = LocalProblem.from_json(json.loads((DATA / "osqp_hard_rows_at_a_vertex.json").read_text()))
    exact = DAQPArbiter().solve(p)
    assert exact.status is SolveStatus.OPTIMAL
    for solver in (OSQPBuildSolver(), OSQPBuildSolver(kernel="numpy"), OSQPBuildSolver(hot_start=False)):
        sol = solver.solve(p)
        assert sol.status is SolveStatus.OPTIMAL and np.abs(sol.u - exact.u).max() <= 1e-9
        assert sol.info["recovered_by"] == "arbiter"
        assert certify(p, sol).ok


def test_agents_sliding_along_each_other_stay_within_the_safety_slack():
    """Hot starts that leave a newly binding barrier row short by the primal
    tolerance let agents sink into each other step by step: at a tolerance
    of 1e-8 this crossing run reached -4.9e-9 m within 400 steps."""
    from falsify.controllers import ControllerSpec
    from falsify.experiments.outcomes import SAFETY_SLACK

    spec = ControllerSpec("hierarchical", "osqp", {},
                          {"probe": "turned", "follower_target": "standoff", "follow_standoff": 0.3})
    prepared = spec.prepare(reference.builtin_scenario("crossing"))
    trace = reference.simulate(prepared.scenario, spec.controller_for(prepared), steps=403)
    p = trace.poses[:, :, :2]
    gap = np.linalg.norm(p[:, :, None] - p[:, None], axis=3) + 9.0 * np.eye(p.shape[1])
    margin = float(gap.min()) - prepared.scenario.params.agent_clearance
    assert -SAFETY_SLACK / 10 < margin < 1e-6      # the agents do touch, and sink less than a tenth of the slack
