"""The dense assembly of QP (3) in the certificate: the objective (3a), the
connectivity heading rows (3g) of every connected neighbour, and the A7
alpha rows -- one unit row per alpha, on the alpha columns only."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from reference.qp.certificate import DenseQP, certify, dense_qp, row_labels
from reference.qp.problem import LocalSolution, QPParams, SolveStatus

from .qp_cases import make_problem

# At the goal, heading +x, no neighbour: z = (v, omega, delta_p, delta_theta), rows 3h, 3i, 3j[v], 3j[omega].
BARE = QPParams(v_max=0.25, v_min=-0.25, theta_goal_threshold=0.5)


def test_the_objective_is_half_zQz_plus_Fz():
    """(3a) at z = (0.25, 0, 0, -0.125), Q = I, F = (-0.375, 0, 1, 1):
    1/2 (0.0625 + 0.015625) + (-0.09375 - 0.125) = -0.1796875."""
    problem = make_problem([0.0, 0.0, 0.0], [0.0, 0.0], u_prev=[0.375, 0.0], params=BARE)
    qp = dense_qp(problem)
    assert np.array_equal(np.diag(qp.Q), [1.0, 1.0, 1.0, 1.0])
    assert np.array_equal(qp.F, [-0.375, 0.0, 1.0, 1.0])
    z = np.array([0.25, 0.0, 0.0, -0.125])
    assert qp.objective(z) == -0.1796875
    solution = LocalSolution(u=z[:2], status=SolveStatus.OPTIMAL, z=z, duals=np.array([1.0, 0.875, 0.125, 0.0]))
    assert certify(problem, solution).objective == -0.1796875


def test_the_objective_weights_the_quadratic_by_one_half_and_adds_the_linear_term():
    """Q = diag(2, 4), F = (1, -1), z = (1, 2): 1/2 (2 + 16) + (1 - 2) = 8."""
    qp = DenseQP(Q=np.diag([2.0, 4.0]), F=np.array([1.0, -1.0]), A=np.zeros((0, 2)), lower=np.zeros(0),
                 upper=np.zeros(0), labels=())
    assert qp.objective(np.array([1.0, 2.0])) == 8.0


def test_every_connectivity_heading_row_carries_its_own_alpha():
    """Two connected neighbours straight ahead (eps = 0, so c_v = c_omega = 0) with theta_c = 1:
    each (3g) row is B~ = 1/2 alpha_conn_theta[k] >= 0, on its own column."""
    problem = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[1.0, 0.0, 0.0], [0.5, 0.0, 0.0]],
                           n_connected=2, params=QPParams(theta_connect_threshold=1.0))
    qp = dense_qp(problem)
    labels = row_labels(problem)
    cn_t = problem.layout.block("alpha_conn_theta").start
    for k in range(2):
        expected = np.zeros(problem.layout.size)
        expected[cn_t + k] = 0.5
        row = labels.index(f"3g[{k}]")
        assert np.array_equal(qp.A[row], expected)
        assert qp.lower[row] == 0.0 and qp.upper[row] == np.inf


def test_alpha_bounds_add_one_unit_row_per_alpha_and_none_on_the_inputs():
    """alpha_min = 0, alpha_max = 4 with one neighbour: z = (v, omega, a_p, a_theta, d_p, d_theta),
    rows 3d, 3e, 3h, 3i, 3j[v], 3j[omega], then 0 <= a_p <= 4 and 0 <= a_theta <= 4."""
    params = dataclasses.replace(BARE, alpha_min=0.0, alpha_max=4.0)
    problem = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[1.0, 0.0, 0.0]], params=params)
    qp = dense_qp(problem)
    assert qp.A.shape == (8, 6)
    assert qp.labels == row_labels(problem)
    assert qp.labels[6:] == ("A7[alpha_agent_p][0]", "A7[alpha_agent_theta][0]")
    assert np.array_equal(qp.A[6:], [[0, 0, 1.0, 0, 0, 0], [0, 0, 0, 1.0, 0, 0]])
    assert qp.lower[6:].tolist() == [0.0, 0.0]
    assert qp.upper[6:].tolist() == [4.0, 4.0]
    assert np.array_equal(qp.A[4:6], [[1.0, 0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0, 0]])


def test_every_connectivity_distance_row_carries_its_own_alpha():
    """Connected neighbours at (1, 0) and (1/2, 0), agent at the origin heading +x, R_c = 1.7:
    (3f)[k] is -(d . e) v + B~ alpha_conn_p[k] >= 0 with d = -p_k, B~ = (1.7^2 - |p_k|^2) / 2."""
    problem = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[1.0, 0.0, 0.0], [0.5, 0.0, 0.0]],
                           n_connected=2)
    qp = dense_qp(problem)
    labels = row_labels(problem)
    cn_p = problem.layout.block("alpha_conn_p").start
    for k, x in enumerate((1.0, 0.5)):
        expected = np.zeros(problem.layout.size)
        expected[0] = x
        expected[cn_p + k] = 0.5 * (1.7**2 - x**2)
        assert qp.A[labels.index(f"3f[{k}]")] == pytest.approx(expected, abs=1e-15)


def test_heading_rows_out_of_scope_have_no_bounds_on_either_side():
    """A38: an obstacle (3c) and an agent (3e) heading row out of scope keep their place with
    lower = -inf and upper = +inf; the distance rows stay imposed."""
    problem = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[1.0, 0.5, 0.0]], obstacle_points=[[0.5, -0.5]],
                           curvature=[np.inf])
    problem = dataclasses.replace(problem, obstacle_heading_active=np.array([False]),
                                  agent_heading_active=np.array([False]))
    qp = dense_qp(problem)
    labels = row_labels(problem)
    for label in ("3c[0]", "3e[0]"):
        assert qp.lower[labels.index(label)] == -np.inf and qp.upper[labels.index(label)] == np.inf
    for label in ("3b[0]", "3d[0]"):
        assert np.isfinite(qp.lower[labels.index(label)]) and qp.upper[labels.index(label)] == np.inf
    imposed = dense_qp(dataclasses.replace(problem, obstacle_heading_active=np.array([True]),
                                           agent_heading_active=np.array([True])))
    assert np.isfinite(imposed.lower[labels.index("3c[0]")]) and np.isfinite(imposed.lower[labels.index("3e[0]")])
