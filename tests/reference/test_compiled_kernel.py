"""The compiled per-step kernel of the OSQP build (reference.qp.compiled):
its exact solves against answers worked out on paper and against the exact
arbiter, its KKT check against the NumPy one, and its hand-backs."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import event, given, note, strategies as st

from falsify.search.strategies.qp import local_qp_problems, qp_params
from reference.qp.arbiter import DAQPArbiter
from reference.qp.compiled.active_set import ActiveSetStatus, dual_active_set, solve_on_working_set
from reference.qp.compiled.kkt import block_residuals
from reference.qp.compiled.step import Settled, solve_step
from reference.qp.hot_start import active_signs, solve_on_active_set
from reference.qp.kkt import KKTTolerances, kkt_residuals
from reference.qp.osqp_assembly import Padding, assemble, padding_for
from reference.qp.osqp_build import OSQPBuildSolver
from reference.qp.osqp_settings import KKT_CHECK
from reference.qp.problem import LocalProblem, QPParams, SolveStatus
from tests.reference.qp_cases import HEAD_ON_V, connectivity_edge, connectivity_edge_v, free_path, head_on, make_problem

EXACT = KKTTolerances(primal=1e-11, dual=1e-9, complementarity=1e-13)
U_EXACT = 1e-7


def _batch(problems, padding=None):
    padding = padding or padding_for(max(p.n_obstacles for p in problems), max(p.n_neighbours for p in problems),
                                     max(p.n_connected for p in problems),
                                     any(math.isfinite(p.params.alpha_max) for p in problems))
    return assemble(problems, padding)


def _cold(batch, tolerances=KKT_CHECK):
    K = batch.size
    return solve_step(batch, np.zeros((K, batch.pattern.n_con), np.int8), np.zeros(K, bool), tolerances)


def _dual_active_set(batch, k, tol=1e-12, max_iter=200):
    pat = batch.pattern
    z, y, held = np.empty(pat.nz), np.empty(pat.n_con), np.zeros(pat.n_con, np.int8)
    status = dual_active_set(batch.P[k], batch.q[k], batch.A[k], batch.l[k], batch.u[k], batch.row_mask[k],
                             pat.row_pos, pat.row_col, z, y, held, tol, max_iter)
    return ActiveSetStatus(status), z, y, held


# --- answers worked out on paper ----------------------------------------------------------------------------------

def test_the_head_on_case_is_solved_on_both_its_active_rows():
    """qp_cases.head_on: (3d) and (3h) active, 154 v + 14.4 = 0."""
    batch = _batch([head_on()])
    step = _cold(batch, EXACT)
    assert step.settled[0] == Settled.ACTIVE_SET
    assert step.z[0, 0] == pytest.approx(HEAD_ON_V, abs=1e-13)
    # (3d) is a lower bound held, (3h) an upper bound held: multipliers of OSQP's signs
    R = batch.pattern.n_rows
    assert step.held[0, 0] == -1 and step.y[0, 0] < 0
    assert step.held[0, R - 2] == 1 and step.y[0, R - 2] > 0
    # with the heading straight at the goal (eps = eps_g = 0) the heading rows (3e), (3i) hold their slacks at
    # alpha_theta = 0 (B < 0, F = -1 pushes it up) and delta_theta = lambda_theta V_theta: four rows in all
    Np = batch.pattern.padding.neighbours
    assert {int(r): int(step.held[0, r]) for r in np.flatnonzero(step.held[0])} == {0: -1, Np: -1, R - 2: 1, R - 1: 1}


@pytest.mark.parametrize("gap", [1e-3, 1e-2, 0.1])
def test_the_connectivity_edge_is_solved_exactly(gap):
    step = _cold(_batch([connectivity_edge(gap)]), EXACT)
    assert step.settled[0] == Settled.ACTIVE_SET
    assert step.z[0, 0] == pytest.approx(connectivity_edge_v(gap), rel=1e-12)


def test_a_free_path_saturates_the_speed_at_the_box():
    batch = _batch([free_path()])
    step = _cold(batch, EXACT)
    R = batch.pattern.n_rows
    assert step.settled[0] == Settled.ACTIVE_SET
    assert step.z[0, 0] == pytest.approx(QPParams().v_max, abs=1e-15) and abs(step.z[0, 1]) <= 1e-15
    assert step.held[0, R] == 1 and step.y[0, R] > 0


def test_an_empty_feasible_set_is_handed_back_as_infeasible():
    """A neighbour at exactly 2 d_m coming at the agent with bounded alphas
    (B = 0 on (3d)): v <= -0.4 contradicts the input box."""
    params = QPParams(alpha_min=0.0, alpha_max=5.0)
    p = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[0.2, 0.0, math.pi]], controls=[[0.4, 0.0]],
                     params=params)
    batch = _batch([p])
    status, *_ = _dual_active_set(batch, 0)
    assert status is ActiveSetStatus.INFEASIBLE
    assert _cold(batch).settled[0] == Settled.NO
    # the build's recovery proves it (the exact emptiness test), as without the kernel
    assert OSQPBuildSolver().solve(p).status is SolveStatus.INFEASIBLE


def test_an_iteration_cap_hands_the_block_back():
    batch = _batch([head_on()])
    status, *_ = _dual_active_set(batch, 0, max_iter=1)
    assert status is ActiveSetStatus.MAX_ITER
    assert solve_step(batch, np.zeros((1, batch.pattern.n_con), np.int8), np.zeros(1, bool), KKT_CHECK,
                      max_iter=1).settled[0] == Settled.NO


def _nearly_parallel_rows():
    """Found by the differential test: a neighbour 3.2e-7 rad off the agent's
    heading makes (3e) ``-3.2e-7 omega - 0.5 alpha >= 0`` nearly parallel to
    the bound alpha >= 0 (A7); both are active at the optimum omega = 0, with
    multipliers ~3e6."""
    return LocalProblem(
        agent=0, pose=np.array([0.0, 0.0, 0.0]), goal=np.array([0.0, 0.0]), u_prev=np.array([0.0, 1.0]),
        neighbour_ids=np.array([1]), neighbour_poses=np.array([[0.2, 6.47605181e-08, -3.14159233]]),
        neighbour_controls=np.array([[0.0, 0.0]]), n_connected=0, obstacle_ids=np.array([], dtype=int),
        obstacle_points=np.zeros((0, 2)), obstacle_curvature=np.zeros(0),
        params=QPParams(theta_threshold=1.0, weight_alpha=0.5, alpha_min=0.0, alpha_max=1.0),
        obstacle_heading_active=np.zeros(0, bool), agent_heading_active=np.array([True]))


def test_a_nearly_dependent_working_set_is_solved_to_rounding_by_refinement():
    """On that working set the plain solve's multipliers are off by ~1e3 and
    omega by 4e-4, yet that answer passes the KKT check with the held rows
    exempt; iterative refinement (hot_start.REFINEMENT_STEPS) brings omega to
    the optimum."""
    batch = _batch([_nearly_parallel_rows()])
    pat = batch.pattern
    heading_row = pat.padding.neighbours                                   # (3e) of the neighbour
    alpha_bound = pat.n_rows + 2 + heading_row                              # its alpha's bound row (A7)
    signs = active_signs(batch.padded_duals(0, DAQPArbiter().solve(_nearly_parallel_rows()).duals)[None])[0]
    assert signs[heading_row] == signs[alpha_bound] == -1
    z, y, held = np.empty(pat.nz), np.empty(pat.n_con), np.zeros(pat.n_con, np.int8)
    assert solve_on_working_set(batch.P[0], batch.q[0], batch.A[0], batch.l[0], batch.u[0], batch.row_mask[0],
                                pat.row_pos, pat.row_col, signs, z, y, held)
    assert abs(z[1]) <= 1e-12
    z_np, _, _ = solve_on_active_set(batch, signs[None])
    assert abs(z_np[0, 1]) <= 1e-12


def test_the_nearly_dependent_block_is_solved_exactly_by_the_build():
    problem = _nearly_parallel_rows()
    step = _cold(_batch([problem]))
    exact = DAQPArbiter().solve(problem)
    assert exact.status is SolveStatus.OPTIMAL and abs(exact.u[1]) <= 1e-12
    if step.settled[0] != Settled.NO:                                     # settled: then it is the optimum
        assert np.abs(step.z[0, :2] - exact.u).max() <= U_EXACT
    sol = OSQPBuildSolver().solve(problem)
    assert sol.status is SolveStatus.OPTIMAL and np.abs(sol.u - exact.u).max() <= U_EXACT


# --- the hot start ------------------------------------------------------------------------------------------------

def test_the_hot_start_on_the_optimal_active_set_is_the_optimum():
    problems = [head_on(), connectivity_edge(), free_path()]
    batch = _batch(problems)
    cold = _cold(batch, EXACT)
    hot = solve_step(batch, active_signs(cold.y), np.ones(3, bool), EXACT)
    assert (hot.settled == Settled.HOT_START).all()
    np.testing.assert_allclose(hot.z, cold.z, rtol=0, atol=1e-14)


def test_a_wrong_hot_start_falls_back_to_the_active_set_method():
    """The head-on case guessed free (no row held): the unconstrained optimum
    violates (3d), the dual method then finds its two rows."""
    batch = _batch([head_on()])
    step = solve_step(batch, np.zeros((1, batch.pattern.n_con), np.int8), np.ones(1, bool), EXACT)
    assert step.settled[0] == Settled.ACTIVE_SET
    assert step.z[0, 0] == pytest.approx(HEAD_ON_V, abs=1e-13)


def test_the_working_set_solve_is_the_numpy_hot_start():
    problems = [head_on(), connectivity_edge(2e-3), free_path()]
    batch = _batch(problems, Padding(2, 3, 2, True))
    signs = active_signs(_cold(batch, EXACT).y)
    signs[2, 0] = -1                               # a wrong guess too: both must give the same KKT point
    z_np, y_np, held_np = solve_on_active_set(batch, signs)
    pat = batch.pattern
    for k in range(3):
        z, y, held = np.empty(pat.nz), np.empty(pat.n_con), np.zeros(pat.n_con, np.int8)
        assert solve_on_working_set(batch.P[k], batch.q[k], batch.A[k], batch.l[k], batch.u[k], batch.row_mask[k],
                                    pat.row_pos, pat.row_col, signs[k], z, y, held)
        np.testing.assert_allclose(z, z_np[k], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(y, y_np[k], rtol=1e-10, atol=1e-13)
        np.testing.assert_array_equal(held, held_np[k])


def test_dependent_held_rows_are_singular():
    """An obstacle at exactly d_m (B = 0 on (3b)) makes (3b) a row on v alone;
    held with the box's bound on v, the two rows are dependent."""
    p = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], obstacle_points=[[0.1, 0.0]], curvature=[math.inf])
    batch = _batch([p])
    pat = batch.pattern
    assert batch.A[0, pat.pos_alpha[0]] == 0.0
    signs = np.zeros(pat.n_con, np.int8)
    signs[0] = -1                                  # (3b): -0.1 v >= 0
    signs[pat.n_rows] = -1                         # (3j): v >= v_min
    z, y, held = np.empty(pat.nz), np.empty(pat.n_con), np.zeros(pat.n_con, np.int8)
    ok = solve_on_working_set(batch.P[0], batch.q[0], batch.A[0], batch.l[0], batch.u[0], batch.row_mask[0],
                              pat.row_pos, pat.row_col, signs, z, y, held)
    assert not ok and np.isnan(z).all() and np.isnan(y).all()
    # the kernel then hands a hot start on that guess to the dual method, which solves it
    step = solve_step(batch, signs[None], np.ones(1, bool), EXACT)
    assert step.settled[0] == Settled.ACTIVE_SET and step.z[0, 0] == pytest.approx(0.0, abs=1e-14)


# --- against the exact arbiter ------------------------------------------------------------------------------------

PROBLEMS = st.one_of(
    local_qp_problems(max_neighbours=8, max_obstacles=4),
    local_qp_problems(max_neighbours=6, max_obstacles=3, max_violation=0.01),
    local_qp_problems(min_neighbours=10, max_neighbours=14, max_obstacles=2),
    local_qp_problems(max_neighbours=4, max_obstacles=2, params=qp_params()),
    local_qp_problems(max_neighbours=5, max_obstacles=3, heading_masks=True),
)


@given(problems=st.lists(PROBLEMS, min_size=1, max_size=4))
def test_every_settled_block_is_the_exact_arbiter_answer(problems):
    """Both answers pass a KKT check, so they agree within what the check
    admits (the bound of the OSQP build's differential test, U_EXACT; on
    near-degenerate blocks two answers that both pass the arbiter's own
    tolerances differ by ~1e-9, elsewhere by ~1e-13)."""
    batch = _batch(problems)
    step = _cold(batch)
    arbiter = DAQPArbiter()
    for k, problem in enumerate(problems):
        exact = arbiter.solve(problem)
        note(f"block {k}: settled {step.settled[k]} arbiter {exact.status} {exact.u} kernel {step.z[k, :2]}")
        if exact.status is SolveStatus.INFEASIBLE:
            assert step.settled[k] == Settled.NO
        elif exact.status is not SolveStatus.OPTIMAL:
            event(f"arbiter {exact.status.value}")
        elif step.settled[k] != Settled.NO:
            assert np.abs(step.z[k, :2] - exact.u).max() <= U_EXACT
        else:
            # a block handed back must be one the kernel cannot certify: its answer fails the check
            assert not step.residuals.passed(KKT_CHECK)[k]


def _rounding_scales(batch, k, z, y):
    """Per residual, the sum of the magnitudes of the terms it adds (the scale of its rounding)."""
    A = batch.pattern.A_matrix(batch.A[k]).toarray()
    zz = np.where(batch.var_mask[k], z, 0.0)
    row_terms = np.abs(A) @ np.abs(zz)
    column_terms = np.abs(batch.P[k] * zz) + np.abs(batch.q[k]) + np.abs(A).T @ np.abs(y)
    primal = (row_terms / np.maximum(np.abs(A).max(axis=1), 1e-300))[batch.row_mask[k]].max(initial=0.0)
    dual = column_terms[batch.var_mask[k]].max(initial=0.0)
    comp = (np.abs(y) * row_terms)[batch.row_mask[k]].max(initial=0.0)
    return primal, dual, comp


@given(problems=st.lists(PROBLEMS, min_size=1, max_size=3), seed=st.integers(0, 2**32 - 1))
def test_the_compiled_kkt_check_is_the_numpy_one(problems, seed):
    """At the exact answers and at perturbed points, with and without held
    rows: the same residuals, up to the rounding of their terms."""
    batch = _batch(problems)
    rng = np.random.default_rng(seed)
    step = _cold(batch)
    pat = batch.pattern
    eps = np.finfo(float).eps
    for z, y, held in ((step.z, step.y, step.held),
                       (step.z + rng.normal(0, 1e-3, step.z.shape), step.y * rng.uniform(0.5, 2, step.y.shape),
                        np.zeros_like(step.held))):
        want = kkt_residuals(batch, z, y, held=held)
        for k in range(batch.size):
            got = block_residuals(batch.P[k], batch.q[k], batch.A[k], batch.l[k], batch.u[k], batch.row_mask[k],
                                  batch.var_mask[k], pat.row_pos, pat.row_col, pat.A_indptr, pat.row_of, z[k], y[k],
                                  held[k])
            scales = _rounding_scales(batch, k, z[k], y[k])
            for g, w, scale in zip(got, (want.primal[k], want.dual[k], want.complementarity[k]), scales):
                if math.isnan(w):      # a block the cold solve did not settle (an empty feasible set): z is NaN
                    assert math.isnan(g), (g, w)
                    continue
                assert abs(g - w) <= 1e-12 * abs(w) + 8 * eps * scale, (g, w, scale)


def test_a_non_finite_point_fails_the_compiled_check():
    batch = _batch([head_on()])
    pat = batch.pattern
    z, y = np.zeros(pat.nz), np.zeros(pat.n_con)
    y[3] = math.nan
    got = block_residuals(batch.P[0], batch.q[0], batch.A[0], batch.l[0], batch.u[0], batch.row_mask[0],
                          batch.var_mask[0], pat.row_pos, pat.row_col, pat.A_indptr, pat.row_of, z, y,
                          np.zeros(pat.n_con, np.int8))
    assert all(math.isnan(r) for r in got)


# --- in the build -------------------------------------------------------------------------------------------------

def test_the_build_names_how_each_answer_was_settled():
    solver = OSQPBuildSolver()
    first = solver.solve(head_on())
    assert first.info["settled_by"] == "active-set" and first.info["hot_start"] is False
    again = solver.solve(head_on())
    assert again.info["settled_by"] == "hot-start" and again.info["hot_start"] is True
    assert solver.stats == {**solver.stats, "hot_starts": 1, "active_set": 1, "setups": 0}
    assert again.status is SolveStatus.OPTIMAL and again.u[0] == pytest.approx(HEAD_ON_V, abs=1e-13)


def test_an_unknown_kernel_is_refused():
    with pytest.raises(ValueError, match="kernel must be one of"):
        OSQPBuildSolver(kernel="fortran")


def test_importing_the_project_does_not_import_numba():
    code = ("import sys, reference, falsify.cli, properties, reports; "
            "from reference.qp.osqp_build import OSQPBuildSolver; OSQPBuildSolver(kernel='numpy').solve("
            "__import__('tests.reference.qp_cases', fromlist=['x']).head_on()); "
            "print('numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_the_kernels_run_when_loaded_from_the_on_disk_cache():
    """The second process loads every kernel from numba's cache (the first compiles them if it must)
    and solves with them: a kernel that numba can compile but not reload (a self-recursive function,
    for one) crashes here instead of in the first campaign worker."""
    for _ in range(2):
        out = subprocess.run([sys.executable, "-m", "reference.qp.compiled"], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-2000:]
        assert out.stdout.startswith("compiled kernel ready in ")


def test_warm_compiles_every_entry_point_the_solvers_call():
    """After ``warm()`` a process solves with the OSQP build and the exact path -- settled steps, a block
    the kernel hands back to OSQP, the block mode -- without compiling anything more: a solver's first
    step never pays a compilation (the gate's step timeout counts on it)."""
    code = """
import json, math
from reference.qp.compiled import warm
from reference.qp.compiled import assembly, pipeline
from reference.qp.exact import ExactKernelSolver
from reference.qp.osqp_build import OSQPBuildSolver
from reference.qp.problem import QPParams
from tests.reference.qp_cases import connectivity_edge, free_path, head_on, make_problem
warm()
entry = {"pipeline": pipeline._pipeline, "assembly": assembly._assemble_blocks}
before = {k: len(f.signatures) for k, f in entry.items()}
empty = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[0.2, 0.0, math.pi]], controls=[[0.4, 0.0]],
                     params=QPParams(alpha_min=0.0, alpha_max=5.0))
step = [head_on(), connectivity_edge(1e-2), free_path()]
for solver in (OSQPBuildSolver(), ExactKernelSolver()):
    for _ in range(2):
        solver.solve_many(step)
    solver.solve_many([*step, empty])          # one block the kernel hands back
OSQPBuildSolver(mode="block").solve_many(step)
print(json.dumps({"before": before, "after": {k: len(f.signatures) for k, f in entry.items()}}))
"""
    for _ in range(2):                         # the second process loads every kernel from the on-disk cache
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-2000:]
        counts = json.loads(out.stdout.strip().splitlines()[-1])
        assert counts["before"] == counts["after"] == {"pipeline": 1, "assembly": 1}
