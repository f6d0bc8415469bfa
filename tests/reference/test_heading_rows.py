"""Heading rows (3c), (3e) out of the heading-barrier scope (A38): every
assembly of QP (3) -- the cvxpy reference, the OSQP build, the exact arbiter
(on the build's matrices) and the certificate's dense rows -- leaves such a
row in place with no bounds, and they agree."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, note

from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.qp.arbiter import DAQPArbiter
from reference.qp.certificate import certify, dense_qp, row_labels
from reference.qp.cvxpy_ref import CvxpyReferenceSolver
from reference.qp.osqp_build import OSQPBuildSolver
from reference.qp.problem import LocalProblem, SolveStatus

from .qp_cases import HEAD_ON_V, head_on, make_problem

OSQP = OSQPBuildSolver()
ARBITER = DAQPArbiter()
CVXPY = CvxpyReferenceSolver()
SOLVERS = {"osqp": OSQP, "daqp": ARBITER, "cvxpy": CVXPY}
THR = math.pi / 6


def _masked(problem: LocalProblem, obstacles=None, agents=None) -> LocalProblem:
    return dataclasses.replace(problem, obstacle_heading_active=obstacles, agent_heading_active=agents)


@pytest.mark.parametrize("name", sorted(SOLVERS))
def test_head_on_heading_row_out_of_scope(name):
    """head_on: the neighbour dead ahead (eps = 0) makes (3e) read B a >= 0 with
    B = -thr^2 / 2 < 0, so alpha_agent_theta = 0 with multiplier y = 1 / B =
    -2 / thr^2 (stationarity a - 1 + B y = 0).  Out of scope, the row has no
    bound: y = 0 and alpha takes its free value 1 (min a^2/2 - a), the
    objective drops by 1/2; u is the same (the row involves no input here)."""
    full = head_on()
    masked = _masked(full, agents=[False])
    a_full, a_masked = SOLVERS[name].solve(full), SOLVERS[name].solve(masked)
    assert a_full.status is SolveStatus.OPTIMAL and a_masked.status is SolveStatus.OPTIMAL
    layout = full.layout
    row = row_labels(full).index("3e[0]")
    assert a_masked.z.shape == a_full.z.shape and a_masked.duals.shape == a_full.duals.shape
    assert a_full.z[layout.block("alpha_agent_theta")][0] == pytest.approx(0.0, abs=1e-6)
    assert a_full.duals[row] == pytest.approx(-2 / THR**2, rel=1e-5)
    assert a_masked.z[layout.block("alpha_agent_theta")][0] == pytest.approx(1.0, abs=1e-6)
    assert a_masked.duals[row] == pytest.approx(0.0, abs=1e-8)
    assert a_masked.u[0] == pytest.approx(HEAD_ON_V, abs=1e-6) and a_full.u[0] == pytest.approx(HEAD_ON_V, abs=1e-6)
    assert a_masked.objective == pytest.approx(a_full.objective - 0.5, abs=1e-6)
    assert certify(masked, a_masked).ok
    assert not certify(full, a_masked).ok   # alpha = 1 violates the row that is in scope


def test_a_binding_obstacle_heading_row_out_of_scope_frees_the_turn():
    """Agent heading 0.1 rad left of a flat wall 0.5 m ahead, goal 0.6 rad to
    the right: eps = 0.1 < thr, so (3c) (B < 0) resists the turn across the
    obstacle direction.  Out of scope, the row no longer binds (the answer
    moves by more than 1e-3), and the three solvers agree on the new answer,
    each certified by the dense rows."""
    pose = [0.0, 0.0, 0.1]
    problem = make_problem(pose, [math.cos(-0.6), math.sin(-0.6)], obstacle_points=[[0.5, 0.0]],
                           curvature=[math.inf])
    masked = _masked(problem, obstacles=[False])
    answers = {name: s.solve(masked) for name, s in SOLVERS.items()}
    for name, sol in answers.items():
        assert sol.status is SolveStatus.OPTIMAL, name
        assert certify(masked, sol).ok, name
    assert np.abs(answers["osqp"].u - answers["daqp"].u).max() <= 1e-7
    assert np.abs(answers["osqp"].u - answers["cvxpy"].u).max() <= 1e-4
    full = ARBITER.solve(problem)
    assert np.abs(full.u - answers["daqp"].u).max() > 1e-3     # the row did bind


def test_dense_rows_of_an_inactive_heading_row_have_no_bounds():
    problem = _masked(head_on(), agents=[False])
    qp = dense_qp(problem)
    r = qp.labels.index("3e[0]")
    assert qp.lower[r] == -math.inf and qp.upper[r] == math.inf
    r_d = qp.labels.index("3d[0]")
    assert math.isfinite(qp.lower[r_d])


def test_masks_follow_the_neighbours_through_without_connection_and_json():
    problem = make_problem([0, 0, 0], [1, 0], neighbours=[[0.5, 0, 0], [0, 0.5, 0], [-0.5, 0, 0]], n_connected=2)
    problem = _masked(problem, agents=[True, False, True])
    sub = problem.without_connection(0)   # neighbour 1 moves behind the connected ones
    assert sub.neighbour_ids.tolist() == [2, 1, 3]
    assert sub.agent_heading_active.tolist() == [False, True, True]
    back = LocalProblem.from_json(problem.to_json())
    assert back.agent_heading_active.tolist() == [True, False, True]
    assert "agent_heading_active" not in head_on().to_json()   # all in scope: the old format
    with pytest.raises(ValueError, match="agent_heading_active"):
        _masked(head_on(), agents=[True, True])


@given(problem=local_qp_problems(max_neighbours=5, max_obstacles=3, heading_masks=True))
def test_three_assemblies_agree_with_heading_rows_out_of_scope(problem):
    exact = ARBITER.solve(problem)
    build = OSQP.solve(problem)
    ref = CVXPY.solve(problem)
    note(f"masks {problem.obstacle_heading_active} {problem.agent_heading_active}")
    note(f"arbiter {exact.status} {exact.u}; build {build.status} {build.u}; cvxpy {ref.status} {ref.u}")
    labels = row_labels(problem)
    off = [labels.index(f"3c[{k}]") for k in np.flatnonzero(~problem.obstacle_heading_active)]
    off += [labels.index(f"3e[{k}]") for k in np.flatnonzero(~problem.agent_heading_active)]
    if exact.status is SolveStatus.OPTIMAL:
        assert build.status is SolveStatus.OPTIMAL
        assert np.abs(build.u - exact.u).max() <= 1e-7
        cert = certify(problem, build)
        assert cert.ok, cert.reason
        assert np.abs(build.duals[off]).max(initial=0.0) <= 1e-9
    if ref.status is SolveStatus.OPTIMAL and build.status is SolveStatus.OPTIMAL:
        assert np.abs(ref.u - build.u).max() <= 1e-3
        assert np.abs(ref.duals[off]).max(initial=0.0) <= 1e-6
        assert certify(problem, ref).ok


@given(problem=local_qp_problems(max_neighbours=3, max_obstacles=2, params=qp_params(), heading_masks=True))
def test_masked_rows_with_alpha_bounds_agree(problem):
    exact = ARBITER.solve(problem)
    build = OSQP.solve(problem)
    if exact.status is SolveStatus.OPTIMAL:
        assert build.status is SolveStatus.OPTIMAL
        assert np.abs(build.u - exact.u).max() <= 1e-7
        assert certify(problem, build).ok
