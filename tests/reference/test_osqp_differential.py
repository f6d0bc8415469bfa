"""Differential tests: the OSQP build against the exact arbiter and the cvxpy reference.

Bounds, chosen with the arbiter (``falsify bench`` and the measurements in
``reference/qp/osqp_build.py``):

* OSQP build vs arbiter: ``|u - u*| <= U_EXACT`` (1e-7).  An OPTIMAL
  answer of the build passed a KKT check whose stationarity part bounds
  ``||z - z*||`` by ~1e-7; measured: <= 3e-10 on thousands of instances.
* ADMM's own answers (the build without its hot start, and the
  block-diagonal mode, which has none) vs arbiter: ``|u - u*| <= U_ADMM``
  (1e-5), objectives within ``U_ADMM (1 + |obj|)``.  Polished and taken on
  the same KKT check, they are within roughly kappa 1e-6 of the optimum
  (``reference/qp/osqp_build.py``); where the optimum is flat in omega
  that is several 1e-6: 3.8e-6 on ``data/osqp_flat_omega.json``, with the
  objective 3e-11 from the arbiter's.
* OSQP build vs cvxpy reference: ``|u_osqp - u_cvxpy| <= U_CVXPY`` (1e-3),
  objectives within ``OBJ_CVXPY (1 + |obj|)`` (1e-4).  The slack is the
  reference's: Clarabel at its default tolerances is off from the exact
  solution by up to ~4e-5 in u here (up to 7e-4 reported on QPs of this
  shape), the build by ~1e-10.
* Status: when both are decisive (OPTIMAL or INFEASIBLE) they agree, or the
  build's OPTIMAL answer is certified (A13) where the reference claims
  INFEASIBLE (a barrier at rounding level, alpha ~ 1/B); when
  the reference is INACCURATE or ERROR where the arbiter is OPTIMAL, the
  reference is the one that is off (recorded as a hypothesis event, not a
  failure of the build).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import event, given, note, strategies as st

import reference
from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.qp.arbiter import DAQPArbiter
from reference.qp.certificate import certify
from reference.qp.cvxpy_ref import CvxpyReferenceSolver
from reference.qp.osqp_build import OSQPBuildSolver
from reference.qp.problem import LocalProblem, SolveStatus

U_EXACT = 1e-7
U_ADMM = 1e-5
U_CVXPY = 1e-3
OBJ_CVXPY = 1e-4
DECISIVE = (SolveStatus.OPTIMAL, SolveStatus.INFEASIBLE)

# each test its own solvers: an example is hot-started from the previous one's active set, so a
# solver shared by two tests would make one test's examples depend on which ran before it (and on
# how pytest-xdist spreads the tests over its workers)
OSQP = OSQPBuildSolver()
OSQP_AGAINST_CVXPY = OSQPBuildSolver()
OSQP_COLD = OSQPBuildSolver(hot_start=False)  # ADMM (and the recovery) alone
OSQP_BLOCK = OSQPBuildSolver(mode="block")
ARBITER = DAQPArbiter()
CVXPY = CvxpyReferenceSolver()

PROBLEMS = st.one_of(
    local_qp_problems(max_neighbours=8, max_obstacles=4),                       # on the boundaries
    local_qp_problems(max_neighbours=6, max_obstacles=3, max_violation=0.01),   # past them (sampling overshoot)
    local_qp_problems(min_neighbours=10, max_neighbours=14, max_obstacles=2),   # many neighbours
    local_qp_problems(max_neighbours=0, max_obstacles=0),                       # none
    local_qp_problems(max_neighbours=4, max_obstacles=2, params=qp_params()),   # other gains, alpha bounds
    local_qp_problems(max_neighbours=5, max_obstacles=3, heading_masks=True),   # heading rows out of scope (A38)
    local_qp_problems(max_neighbours=3, max_obstacles=2, params=qp_params(), heading_masks=True),
)


def _check_against_arbiter(problem, sol, exact, tol=U_EXACT):
    note(f"build: {sol.status} u={sol.u} info={sol.info}")
    note(f"arbiter: {exact.status} u={exact.u} info={exact.info}")
    if exact.status is SolveStatus.OPTIMAL:
        assert sol.status is SolveStatus.OPTIMAL
        assert np.abs(sol.u - exact.u).max() <= tol
        assert abs(sol.objective - exact.objective) <= tol * (1 + abs(exact.objective))
    elif exact.status is SolveStatus.INFEASIBLE:
        assert sol.status is SolveStatus.INFEASIBLE
    else:
        event(f"arbiter {exact.status.value}")


@given(problem=PROBLEMS)
def test_osqp_build_matches_the_exact_arbiter(problem):
    exact = ARBITER.solve(problem)
    _check_against_arbiter(problem, OSQP.solve(problem), exact)
    _check_against_arbiter(problem, OSQP_COLD.solve(problem), exact, tol=U_ADMM)


@given(problems=st.lists(PROBLEMS, min_size=1, max_size=4))
def test_block_diagonal_mode_matches_the_exact_arbiter(problems):
    problems = [p.__class__(**{**p.__dict__, "agent": k}) for k, p in enumerate(problems)]
    for problem, sol in zip(problems, OSQP_BLOCK.solve_many(problems)):
        _check_against_arbiter(problem, sol, ARBITER.solve(problem), tol=U_ADMM)


def test_admm_answers_are_off_a_flat_optimum_by_more_than_u_exact_but_within_u_admm():
    """The known difference between ADMM's answers and the exact optimum, on
    a recorded problem (found by a targeted search): the optimum is flat in
    omega, and the polished ADMM answer, which passes the KKT check, has an
    omega 3.8e-6 rad/s from the arbiter's at the same objective.  The default
    build settles the problem by its hot start, within U_EXACT.  Red when
    the difference grows past U_ADMM, or vanishes (then U_ADMM can shrink)."""
    problem = LocalProblem.from_json(json.loads((Path(__file__).parent / "data" / "osqp_flat_omega.json").read_text()))
    exact = DAQPArbiter().solve(problem)
    assert exact.status is SolveStatus.OPTIMAL
    for sol in (OSQPBuildSolver(mode="block").solve_many([problem])[0], OSQPBuildSolver(hot_start=False).solve(problem)):
        assert sol.status is SolveStatus.OPTIMAL and certify(problem, sol).ok
        assert U_EXACT < np.abs(sol.u - exact.u).max() <= U_ADMM
        assert abs(sol.objective - exact.objective) <= U_EXACT * (1 + abs(exact.objective))
    assert np.abs(OSQPBuildSolver().solve(problem).u - exact.u).max() <= U_EXACT


@given(problem=PROBLEMS)
def test_osqp_build_and_cvxpy_reference_agree(problem):
    sol = OSQP_AGAINST_CVXPY.solve(problem)
    ref = CVXPY.solve(problem)
    note(f"build: {sol.status} u={sol.u}; reference: {ref.status} u={ref.u} info={ref.info}")
    if sol.status in DECISIVE and ref.status in DECISIVE and sol.status is not ref.status:
        # a certified optimum refutes an infeasibility claim: the certificate assembles QP (3)
        # by its own hand (A13); it happens where a barrier is ~1e-15 (a pair exactly at R_c)
        # and alpha ~ 1/B, which rounding alone makes feasible or not
        assert sol.status is SolveStatus.OPTIMAL and ref.status is SolveStatus.INFEASIBLE
        cert = certify(problem, sol)
        assert cert.ok, cert.reason
        event("reference infeasible where the build's optimum is certified")
    elif sol.status is SolveStatus.OPTIMAL:
        exact = ARBITER.solve(problem)
        if exact.status is SolveStatus.OPTIMAL:
            assert np.abs(sol.u - exact.u).max() <= U_EXACT     # the build is right ...
            event(f"reference {ref.status.value} where the arbiter is optimal")   # ... the reference is off
    if sol.status is SolveStatus.OPTIMAL and ref.status is SolveStatus.OPTIMAL:
        assert np.abs(sol.u - ref.u).max() <= U_CVXPY
        assert abs(sol.objective - ref.objective) <= OBJ_CVXPY * (1 + abs(ref.objective))
        for s in (sol, ref):
            cert = certify(problem, s)
            assert cert.ok, cert.reason


@pytest.mark.slow
@pytest.mark.parametrize("name", reference.builtin_names())
def test_closed_loop_cbfqp_same_outcome_with_both_solvers(name, capsys):
    """cbfqp with the OSQP build and with the cvxpy reference: same outcome,
    and the largest control difference per step reported."""
    scenario = reference.builtin_scenario(name)
    steps = 200
    traces = {}
    for solver in ("osqp", "cvxpy"):
        controller = reference.make_controller("cbfqp", scenario, solver=solver)
        traces[solver] = reference.simulate(scenario, controller, steps=steps, stop_at_goal=False)
    a, b = traces["osqp"], traces["cvxpy"]
    diff = np.abs(a.controls - b.controls).max(axis=(1, 2))
    with capsys.disabled():
        print(f"\n{name}: max |u_osqp - u_cvxpy| per step: median {np.median(diff):.2e}, max {diff.max():.2e} "
              f"(step {int(diff.argmax())}); final max |p_osqp - p_cvxpy| "
              f"{np.abs(a.poses[-1, :, :2] - b.poses[-1, :, :2]).max():.2e} m")
    # The outcome: who reaches its goal, and whether safety and connectivity hold.
    # Trajectories themselves may part at a deadlock bifurcation (a 1e-4
    # difference in u flips which way an agent slides), so they are reported
    # above, not asserted.
    assert a.summary["agents_at_goal"] == b.summary["agents_at_goal"]
    p = scenario.params
    for t in (a, b):
        t_ok = (t.summary["min_agent_distance"] is None or t.summary["min_agent_distance"] >= p.agent_clearance - 1e-3,
                t.summary["min_obstacle_distance"] is None
                or t.summary["min_obstacle_distance"] >= p.obstacle_clearance - 1e-3)
        if t is a:
            outcome_a = t_ok
        else:
            assert t_ok == outcome_a
    assert (a.summary["min_lambda2"] or 0) > 0 and (b.summary["min_lambda2"] or 0) > 0 or \
        ((a.summary["min_lambda2"] or 0) > 0) == ((b.summary["min_lambda2"] or 0) > 0)
