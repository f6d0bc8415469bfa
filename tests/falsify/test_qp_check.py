"""Naming the constraint rows in which two solutions of QP (3) differ (falsify.gate.qp_check)."""

from __future__ import annotations

import numpy as np

import reference
from falsify.gate.qp_check import diagnose_rows, sample_problems
from reference.qp.build import local_problems


def _crowded_problem():
    """Agent 1 of three in a row 0.25 m apart, neighbours on both sides."""
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "row", "params": {},
        "agents": [{"start": [0, 0, 0], "goal": [2, 0], "group": 0},
                   {"start": [0.25, 0, 0], "goal": [2, 0.3], "group": 0},
                   {"start": [0.5, 0, 0], "goal": [2, 0.6], "group": 0}], "obstacles": []})
    problems = local_problems(s, s.starts, np.zeros((3, 2)), np.zeros((3, 2)), s.goals)
    return problems[1]


def test_equal_solutions_differ_in_no_row():
    problem = _crowded_problem()
    exact = reference.make_solver("daqp").solve(problem)
    assert diagnose_rows(problem, exact.z, exact.z) == []


def test_a_violated_row_is_named_with_the_neighbour_it_is_about():
    problem = _crowded_problem()
    exact = reference.make_solver("daqp").solve(problem)
    layout = problem.layout
    z = exact.z.copy()
    k = layout.block("alpha_agent_p").start + 1          # the alpha of (3d) for neighbour slot 1
    z[k] -= 1e3                                          # B > 0: the row's left side drops far below its bound
    rows = diagnose_rows(problem, z, exact.z)
    assert rows == [f"3d[1] (agent {int(problem.neighbour_ids[1])})"]


def test_missing_or_misshapen_solutions_give_no_rows():
    problem = _crowded_problem()
    exact = reference.make_solver("daqp").solve(problem)
    assert diagnose_rows(problem, None, exact.z) == []
    assert diagnose_rows(problem, exact.z[:-1], exact.z) == []


def test_sampling_is_seeded_and_keeps_the_pool_order():
    pool = list(range(50))
    a, b = sample_problems(pool, 10, seed=3), sample_problems(pool, 10, seed=3)
    assert a == b and a == sorted(a) and len(set(a)) == 10
    assert sample_problems(pool[:5], 10, seed=3) == pool[:5]
