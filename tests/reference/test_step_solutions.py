"""A step's OPTIMAL answers as whole-step arrays (reference.qp.step_solutions), as the exact path and the
OSQP build hand them back, and as solve_all and the bench read them."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from falsify.experiments.bench import TimingSolver
from reference.qp.apply import solve_all
from reference.qp.arbiter import ARBITER_TOLERANCES
from reference.qp.certificate import certify, dense_qp
from reference.qp.exact import ExactKernelSolver
from reference.qp.osqp_build import OSQPBuildSolver
from reference.qp.osqp_workspace import EXACT_INFO
from reference.qp.problem import QPParams, SolveStatus
from reference.qp.step_solutions import StepSolutions
from tests.reference.qp_cases import free_path, head_on, make_problem
from tests.reference.test_step_problems import _step


class _AsList:
    """The same solver, its answers handed back as a plain list (the general path of every reader)."""

    def __init__(self, inner) -> None:
        self.inner = inner

    def solve(self, problem):
        return self.inner.solve(problem)

    def solve_many(self, problems):
        return list(self.inner.solve_many(problems))


def _settled(solver, step):
    """``solver``'s answers to ``step``, after one call that gives the OSQP build a hot start."""
    solver.solve_many(step)
    return solver.solve_many(step)


@pytest.mark.parametrize("make", [ExactKernelSolver, OSQPBuildSolver], ids=["exact", "osqp"])
@pytest.mark.parametrize("name", ["apartment", "narrow"])
def test_a_settled_step_comes_back_as_arrays_whose_items_are_its_answers(make, name):
    step = _step(name, 5, 0.2)
    answers = _settled(make(), step)
    assert isinstance(answers, StepSolutions) and len(answers) == len(step)
    for problem, sol in zip(step, answers):
        qp = dense_qp(problem)
        assert sol.status is SolveStatus.OPTIMAL and certify(problem, sol).ok
        assert sol.z.shape == (problem.layout.size,) and sol.duals.shape == (len(qp.lower),)
        assert sol.objective == pytest.approx(qp.objective(sol.z), rel=1e-12, abs=1e-12)
        assert sol.u.tolist() == sol.z[:2].tolist() and not np.shares_memory(sol.u, sol.z)
        assert [sol.info[k] for k in ("prim_res", "dual_res", "comp_res")] == \
            answers.residuals[problem.agent].tolist()
    assert answers.u.tolist() == [s.u.tolist() for s in answers]


def test_the_osqp_builds_info_is_the_exact_solves_with_the_residuals_then_the_check():
    solver = OSQPBuildSolver()
    step = _step("crossing", 2, 0.2)
    answers = _settled(solver, step)
    for k, sol in enumerate(answers):
        how = sol.info["settled_by"]
        assert how in ("hot-start", "active-set")
        r_p, r_d, r_c = answers.residuals[k].tolist()
        assert list(sol.info.items()) == [*EXACT_INFO[how].items(), ("prim_res", r_p), ("dual_res", r_d),
                                          ("comp_res", r_c), ("kkt_passed", True), ("mode", "per-agent")]
    assert solver.stats["hot_starts"] > 0


def test_a_step_the_kernel_does_not_settle_in_full_comes_back_as_a_list():
    empty = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[0.2, 0.0, math.pi]], controls=[[0.4, 0.0]],
                         params=QPParams(alpha_min=0.0, alpha_max=5.0))
    solver = ExactKernelSolver()
    answers = solver.solve_many([head_on(), empty, free_path()])
    assert type(answers) is list
    assert [s.status for s in answers] == [SolveStatus.OPTIMAL, SolveStatus.INFEASIBLE, SolveStatus.OPTIMAL]
    for settled in (answers[0], answers[2]):
        assert settled.info["method"] == "kernel" and settled.info["prim_res"] <= ARBITER_TOLERANCES.primal
        assert settled.info["dual_res"] <= ARBITER_TOLERANCES.dual and settled.u.tolist() == settled.z[:2].tolist()
    assert solver.stats == {"kernel": 2, "fallback": 1}


@pytest.mark.parametrize("make", [ExactKernelSolver, OSQPBuildSolver], ids=["exact", "osqp"])
@pytest.mark.parametrize("name", ["apartment", "crossing", "narrow"])
def test_solve_all_reads_the_arrays_as_it_reads_the_list(make, name):
    """Controls and qp.csv records from the arrays are those of the general path, value for value."""
    step = _step(name, 9, 0.3)
    fast, general = make(), _AsList(make())
    for _ in range(2):                             # the second call: the OSQP build's hot start
        got = solve_all(fast, step)
        want = solve_all(general, step)
    assert isinstance(got[1], StepSolutions) and type(want[1]) is list
    assert got[0].tobytes() == want[0].tobytes()
    strip = lambda rows: [{k: v for k, v in r.items() if k != "solve_time"} for r in rows]   # noqa: E731
    assert strip(got[2]) == strip(want[2])
    assert [list(r) for r in got[2]] == [list(r) for r in want[2]]          # the columns in qp.csv's order
    assert all(type(r["solve_time"]) is float and r["solve_time"] > 0 for r in got[2])


def test_the_bench_counts_the_arrays_as_it_counts_the_list():
    step = _step("narrow", 4, 0.2)
    fast, general = TimingSolver(OSQPBuildSolver()), TimingSolver(_AsList(OSQPBuildSolver()))
    for _ in range(2):
        assert isinstance(fast.solve_many(step), StepSolutions)
        general.solve_many(step)
    assert fast.statuses == general.statuses == {"optimal": 2 * len(step)}
    assert fast.hot_started == general.hot_started > 0 and fast.recovered == general.recovered == 0
    assert len(fast.times) == len(fast.cpu) == 2 * len(step)


def _answers(K: int = 4) -> StepSolutions:
    rng = np.random.default_rng(K)
    return StepSolutions(z=rng.normal(size=(K, 9)), n_var=np.array([7, 9, 8, 7][:K]), duals=rng.normal(size=(K, 9)),
                         n_dual=np.array([9, 6, 7, 8][:K]), objective=rng.normal(size=K),
                         residuals=rng.random((K, 3)), solve_time=2e-5,
                         notes=tuple({"method": "kernel", "k": k} for k in range(K)), tail={"mode": "test"})


def test_items_are_made_once_from_their_rows_and_indexed_as_a_list():
    answers = _answers()
    assert answers[1] is answers[1] and answers[-1] is answers[3]
    assert [s.info["k"] for s in answers] == [0, 1, 2, 3] and [s.info["k"] for s in answers[1:3]] == [1, 2]
    for bad in (4, -5):
        with pytest.raises(IndexError):
            answers[bad]
    second = answers[1]
    assert second.z.tolist() == answers.z[1, :9].tolist() and second.duals.tolist() == answers.duals[1, :6].tolist()
    assert np.shares_memory(second.z, answers.z)                   # views of the rows, as the lists held
    assert second.objective == float(answers.objective[1]) and second.solve_time == 2e-5
    assert list(second.info) == ["method", "k", "prim_res", "dual_res", "comp_res", "mode"]
    assert answers.z_rows() == [answers.z[k, :n].tolist() for k, n in enumerate([7, 9, 8, 7])]
    assert answers.statuses == (SolveStatus.OPTIMAL,) * 4


@pytest.mark.parametrize("field", ["z", "n_var", "duals", "n_dual", "residuals", "notes"])
def test_arrays_of_another_length_are_refused(field):
    good = _answers()
    short = getattr(good, field)[:3]
    kwargs = {f: getattr(good, f) for f in ("z", "n_var", "duals", "n_dual", "objective", "residuals",
                                             "solve_time", "notes", "tail")}
    with pytest.raises(ValueError, match="StepSolutions of 4 answers"):
        StepSolutions(**{**kwargs, field: short})


def test_a_closed_loop_is_the_same_with_the_arrays_or_the_lists():
    """Whole runs: every pose, control and qp.csv record, whether the solver hands back arrays or lists."""
    scenario = reference.builtin_scenario("apartment")
    runs = []
    for solver in (OSQPBuildSolver(), _AsList(OSQPBuildSolver())):
        controller = reference.make_controller("cbfqp", scenario, solver=solver)
        runs.append(reference.simulate(scenario, controller, steps=40, stop_at_goal=False))
    fast, general = runs
    assert fast.poses.tobytes() == general.poses.tobytes() and fast.controls.tobytes() == general.controls.tobytes()
    drop = ["solve_time"]
    assert fast.qp.drop(columns=drop).equals(general.qp.drop(columns=drop))
