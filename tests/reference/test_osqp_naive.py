"""The naive OSQP solver of ``falsify bench`` (reference.qp.osqp_naive): a fresh setup per problem."""

from __future__ import annotations

import math

import numpy as np

import reference
from reference.qp.osqp_naive import NaiveOSQPSolver
from tests.reference.qp_cases import head_on


def test_naive_osqp_agrees_with_the_build():
    naive = NaiveOSQPSolver().solve(head_on())
    build = reference.make_solver("osqp").solve(head_on())
    assert naive.status.ok and build.status.ok
    assert abs(naive.u[0] - build.u[0]) < 1e-6


def test_every_solve_reports_its_time_objective_and_iterate():
    solver = NaiveOSQPSolver()
    first, second = solver.solve(head_on()), solver.solve(head_on())
    for sol in (first, second):
        assert sol.solve_time > 0 and math.isfinite(sol.objective) and sol.z is not None
        np.testing.assert_array_equal(sol.u, sol.z[:2])
    assert solver.name == "osqp-naive"
