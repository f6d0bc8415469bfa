"""The OSQP build's vectorized assembly of QP (3) (reference.qp.osqp_assembly)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference.qp.kkt import KKTTolerances, kkt_residuals
from reference.qp.osqp_assembly import Padding, assemble, padding_for, pattern_for
from reference.qp.problem import QPParams
from tests.reference.qp_cases import connectivity_edge, free_path, head_on, make_problem


def _rows(problem, padding=None):
    padding = padding or Padding(problem.n_obstacles, problem.n_neighbours, problem.n_connected)
    return assemble([problem], padding).dense(0)


def test_head_on_rows_match_the_hand_derivation():
    # qp_cases: (3d) -0.3 v + 0.025 a >= d.pdot_j = (-0.3)(-0.3) ; (3h) -3 v - delta_p <= -4.5
    H, f, G, lo, hi = _rows(head_on())
    layout = head_on().layout
    ap = layout.block("alpha_agent_p").start
    r3d = 0
    assert G[r3d, 0] == pytest.approx(-0.3)
    assert G[r3d, ap] == pytest.approx(0.5 * 0.09 - 0.5 * 0.04)
    assert lo[r3d] == pytest.approx(0.09)
    r3h = G.shape[0] - 2
    assert G[r3h, 0] == pytest.approx(-3.0)
    assert G[r3h, layout.size - 2] == -1.0
    assert hi[r3h] == pytest.approx(-4.5)
    assert np.array_equal(H, np.ones(layout.size))
    assert f[0] == pytest.approx(-0.3) and f[-1] == 1.0 and f[2] == -1.0


def test_connectivity_rows_mirror_the_distance_rows():
    p = connectivity_edge(gap=1e-3)
    H, f, G, lo, hi = _rows(p)
    layout = p.layout
    D = 1.7 - 1e-3
    r3f = 2 * p.n_neighbours       # after (3d), (3e)
    assert G[r3f, 0] == pytest.approx(-D)
    assert G[r3f, layout.block("alpha_conn_p").start] == pytest.approx(0.5 * 1.7**2 - 0.5 * D**2)


def test_padding_does_not_change_the_active_block():
    problems = [head_on(), connectivity_edge(), free_path()]
    small = assemble(problems, padding_for(0, 1, 1))
    big = assemble(problems, Padding(5, 7, 4, True))
    for k in range(3):
        for a, b in zip(small.dense(k), big.dense(k)):
            np.testing.assert_array_equal(a, b)
    assert big.pattern.nnz > small.pattern.nnz


def test_every_row_and_column_of_the_pattern_has_an_entry():
    pat = pattern_for(Padding(3, 4, 2, True))
    assert np.all(np.diff(pat.A_indptr) > 0)
    assert np.all(np.diff(pat.csr_indptr) > 0)
    assert pat.nz == 2 + 2 * (3 + 4 + 2) + 2


def test_duals_roundtrip_in_the_certificate_order():
    p = make_problem([0, 0, 0.3], [1, 1], neighbours=[[0.5, 0.1, 1.0], [0.2, -0.4, 0.0]], n_connected=1,
                     obstacle_points=[[1.0, 0.0]], curvature=[math.inf], params=QPParams(alpha_min=-5, alpha_max=5))
    batch = assemble([p, head_on()], Padding(2, 3, 2, True))
    rng = np.random.default_rng(1)
    n_rows = 2 * 1 + 2 * 2 + 2 * 1 + 2
    duals = rng.normal(size=n_rows + 2 + (p.layout.size - 4))
    assert batch.alpha_rows(0) and not batch.alpha_rows(1)
    np.testing.assert_array_equal(batch.spec_duals(0, batch.padded_duals(0, duals)), duals)
    z = rng.normal(size=p.layout.size)
    np.testing.assert_array_equal(batch.spec_z(0, batch.padded_z(0, z)), z)


def test_degenerate_geometry_is_finite():
    # agent on its goal, a neighbour on top of it, an obstacle point at the agent
    p = make_problem([0.0, 0.0, 0.0], [0.0, 0.0], neighbours=[[0.0, 0.0, 1.0]], n_connected=1,
                     obstacle_points=[[0.0, 0.0]], curvature=[0.0])
    H, f, G, lo, hi = _rows(p)
    assert np.isfinite(G).all() and not np.isnan(lo).any() and not np.isnan(hi).any()


def test_kkt_check_rejects_a_point_outside_a_row():
    p = head_on()
    batch = assemble([p], Padding(0, 1, 0))
    z = np.zeros((1, batch.pattern.nz))
    y = np.zeros((1, batch.pattern.n_con))
    res = kkt_residuals(batch, z, y)
    assert not res.passed(KKTTolerances())[0]
    assert res.primal[0] > 0


def test_both_assemblies_read_the_goal_bearing_to_the_same_resolution():
    """A8 is stated twice, on purpose (the build shares no assembly code with
    the reference): the two statements must say the same."""
    from reference import barriers
    from reference.qp import osqp_assembly

    assert osqp_assembly.GOAL_RESOLUTION == barriers.GOAL_RESOLUTION == 1e-8
    pose = np.array([0.0, 0.0, 1.0])
    for distance, at_goal in ((0.9e-8, True), (1.1e-8, False)):
        value = barriers.goal_heading_lyapunov(pose, np.array([distance, 0.0]), 0.05)
        assert value.grad[2] == (0.0 if at_goal else 1.0)  # eps_g: 0 at the goal, else theta_i - 0 = 1 rad
