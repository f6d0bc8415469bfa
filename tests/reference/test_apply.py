"""The qp.csv record of one solve and the fallback of failed solves (reference.qp.apply)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from falsify.search.strategies.qp import local_qp_problems
from reference.qp.apply import Fallback, qp_record, solve_all
from reference.qp.problem import LocalSolution, SolveStatus

_VALUES = st.floats(allow_nan=True, allow_infinity=True, width=64)


@given(problem=local_qp_problems(max_neighbours=3, max_obstacles=3), data=st.data())
def test_a_record_reads_its_blocks_through_the_variable_layout(problem, data):
    layout = problem.layout
    z = np.array(data.draw(st.lists(_VALUES, min_size=layout.size, max_size=layout.size)))
    applied = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=2, max_size=2)))
    solution = LocalSolution(u=z[:2].copy(), status=SolveStatus.INACCURATE, objective=1.25, z=z, solve_time=0.5)
    row = qp_record(problem, solution, applied, True)
    alphas, delta = z[layout.alphas], z[layout.block("delta")]
    want_min = float(np.min(alphas)) if alphas.size else math.nan
    want_max = float(np.max(alphas)) if alphas.size else math.nan
    same = lambda a, b: (math.isnan(a) and math.isnan(b)) or a == b          # noqa: E731
    assert same(row["alpha_min"], want_min) and same(row["alpha_max"], want_max)
    assert same(row["delta_p"], float(delta[0])) and same(row["delta_theta"], float(delta[1]))
    assert (row["v"], row["omega"]) == (float(applied[0]), float(applied[1]))
    assert (row["n_obstacles"], row["n_neighbours"], row["n_connected"]) == (layout.m, layout.n, layout.c)
    assert (row["agent"], row["status"], row["fallback"], row["objective"], row["solve_time"]) == \
        (problem.agent, "inaccurate", 1, 1.25, 0.5)
    assert all(type(row[k]) is float for k in ("v", "omega", "delta_p", "delta_theta", "alpha_min", "alpha_max"))


@given(problem=local_qp_problems(max_neighbours=3, max_obstacles=3))
def test_a_record_without_z_has_nan_blocks(problem):
    row = qp_record(problem, LocalSolution(u=np.full(2, np.nan), status=SolveStatus.INFEASIBLE), np.zeros(2), True)
    assert all(math.isnan(row[k]) for k in ("delta_p", "delta_theta", "alpha_min", "alpha_max"))


class _Fails:
    """Solves nothing: every answer is INFEASIBLE."""

    def solve(self, problem):
        return LocalSolution(u=np.full(2, np.nan), status=SolveStatus.INFEASIBLE)


@pytest.mark.parametrize("fallback", list(Fallback))
@given(problem=local_qp_problems(max_neighbours=2, max_obstacles=2))
def test_a_failed_solve_applies_the_fallback_and_says_so(fallback, problem):
    controls, solutions, records = solve_all(_Fails(), [problem], fallback=fallback)
    want = problem.u_prev if fallback is Fallback.PREVIOUS else np.zeros(2)
    assert controls.tolist() == [want.tolist()] and records[0]["fallback"] == 1
    assert (records[0]["v"], records[0]["omega"]) == tuple(want.tolist())
    assert solutions[0].status is SolveStatus.INFEASIBLE


def test_an_unknown_fallback_is_refused():
    with pytest.raises(ValueError, match="fallback must be one of"):
        solve_all(_Fails(), [], fallback="halt")
