"""The exact path on the compiled kernel (reference.qp.exact, solver "exact")
against answers worked out on paper and against the DAQP arbiter."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, given, note, strategies as st

import reference
from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.qp.arbiter import ARBITER_TOLERANCES, DAQPArbiter
from reference.qp.certificate import certify
from reference.qp.exact import ExactKernelSolver
from reference.qp.problem import QPParams, SolveStatus
from tests.reference.qp_cases import HEAD_ON_V, connectivity_edge, connectivity_edge_v, free_path, head_on, make_problem

U_EXACT = 1e-7   # both answers pass the arbiter's KKT check (see test_compiled_kernel)


def test_the_hand_derived_cases_are_solved_by_the_kernel():
    solver = ExactKernelSolver()
    head, edge, free = solver.solve_many([head_on(), connectivity_edge(1e-2), free_path()])
    assert head.u[0] == pytest.approx(HEAD_ON_V, abs=1e-13)
    assert edge.u[0] == pytest.approx(connectivity_edge_v(1e-2), rel=1e-12)
    assert free.u[0] == pytest.approx(QPParams().v_max, abs=1e-15)
    for sol, problem in ((head, head_on()), (edge, connectivity_edge(1e-2)), (free, free_path())):
        assert sol.status is SolveStatus.OPTIMAL and sol.info["method"] == "kernel"
        assert sol.info["prim_res"] <= ARBITER_TOLERANCES.primal and sol.info["dual_res"] <= ARBITER_TOLERANCES.dual
        assert certify(problem, sol).ok
    assert solver.stats == {"kernel": 3, "fallback": 0}


def test_an_empty_feasible_set_goes_to_the_arbiter():
    params = QPParams(alpha_min=0.0, alpha_max=5.0)
    p = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[0.2, 0.0, math.pi]], controls=[[0.4, 0.0]],
                     params=params)
    solver = ExactKernelSolver()
    sol = solver.solve(p)
    assert sol.status is SolveStatus.INFEASIBLE and not np.isfinite(sol.u).any()
    assert solver.stats == {"kernel": 0, "fallback": 1}


PROBLEMS = st.one_of(
    local_qp_problems(max_neighbours=8, max_obstacles=4),
    local_qp_problems(max_neighbours=6, max_obstacles=3, max_violation=0.01),
    local_qp_problems(max_neighbours=4, max_obstacles=2, params=qp_params()),
    local_qp_problems(max_neighbours=5, max_obstacles=3, heading_masks=True),
)


@given(problems=st.lists(PROBLEMS, min_size=1, max_size=4))
def test_the_exact_path_agrees_with_the_arbiter(problems):
    answers = ExactKernelSolver().solve_many(problems)
    arbiter = DAQPArbiter()
    for problem, sol in zip(problems, answers):
        exact = arbiter.solve(problem)
        note(f"exact: {sol.status} {sol.u} {sol.info}; arbiter: {exact.status} {exact.u}")
        if exact.status is SolveStatus.OPTIMAL and sol.status is SolveStatus.OPTIMAL:
            assert np.abs(sol.u - exact.u).max() <= U_EXACT
            # with a neighbour at exactly 2 d_m, B of its (3d) row is +-1e-18 and the sign of that rounding
            # decides whether the row pins its alpha: two answers within the tolerances can then differ by
            # 0.5 in the objective through that alpha alone; the certificate (its own assembly) takes one
            if certify(problem, sol).ok and certify(problem, exact).ok:
                assert abs(sol.objective - exact.objective) <= U_EXACT * (1 + abs(exact.objective))
        elif sol.info.get("method") == "kernel":
            # the kernel's answer passed the arbiter's own check: only an inexact arbiter can disagree
            assert exact.status is not SolveStatus.INFEASIBLE
            event(f"arbiter {exact.status.value}")
        else:
            assert sol.status is exact.status          # the fallback is the arbiter itself


@pytest.mark.parametrize("name", ["crossing-discs", "narrow-wide"])
def test_a_closed_loop_on_the_exact_path_is_the_arbiter_loop(name):
    scenario = reference.builtin_scenario(name)
    traces = [reference.simulate(scenario, reference.make_controller("cbfqp", scenario, solver=s), steps=25)
              for s in ("exact", "daqp")]
    assert np.abs(traces[0].controls - traces[1].controls).max() <= 1e-9
