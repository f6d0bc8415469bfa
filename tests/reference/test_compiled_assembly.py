"""The compiled assembly of QP (3) (reference.qp.compiled.assembly) against the NumPy one.

``osqp_assembly.assemble`` is the oracle: every array of the batch must be
equal, bit for bit (signed zeros included), on hand-built problems,
generated ones and every problem of closed-loop runs.  No ulp slack is
allowed where NumPy's float64 atan2, cos and sin are the C library's, as the
kernel's are (checked by :func:`_numpy_trig_is_the_kernels`).  Where they are
not -- NumPy's AVX-512 SVML kernels are up to 4 ulp from the C library -- the
entries built from them (the module docstring of
reference.qp.compiled.assembly lists them) are compared with a tolerance of
1e-9 (relative and absolute): a few ulp in atan2 is an absolute error of
about 1e-15 in eps, which the rows multiply by g, up to 1/||q||^2; every
other entry must still be bit for bit.  ``NPY_DISABLE_CPU_FEATURES=AVX512_SKX``
makes NumPy use the C library there too.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import subprocess
import sys

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reference.qp import osqp_assembly
from reference.qp.compiled.assembly import PARAM_COLUMNS, assemble_compiled
from reference.qp.osqp_assembly import BlockPattern, Padding, padding_for
from reference.qp.problem import LocalProblem, QPParams
from tests.reference.qp_cases import connectivity_edge, free_path, head_on, make_problem

_ARRAYS = ("P", "q", "A", "l", "u", "var_mask", "row_mask", "counts")


@functools.cache
def _numpy_trig_is_the_kernels() -> bool:
    """Whether NumPy's float64 cos, sin, arctan2 round as numba's math.cos, sin, atan2 here."""
    import numba

    @numba.njit(fastmath=False, error_model="numpy")
    def trig(x, y):
        out = np.empty((3, x.size))
        for i in range(x.size):
            out[0, i], out[1, i], out[2, i] = math.cos(x[i]), math.sin(x[i]), math.atan2(y[i], x[i])
        return out

    rng = np.random.default_rng(3)
    x, y = rng.uniform(-8.0, 8.0, 20_000), rng.uniform(-8.0, 8.0, 20_000)
    return np.array_equal(trig(x, y), np.stack((np.cos(x), np.sin(x), np.arctan2(y, x))))


@functools.cache
def _trig_free(pattern: BlockPattern) -> dict[str, np.ndarray]:
    """Entries of A, l, u that no cos, sin or atan2 enters, per array (bool masks)."""
    R, nc = pattern.n_rows, pattern.n_rows - 2
    A = np.ones(pattern.nnz, dtype=bool)
    A[pattern.pos_v] = A[pattern.pos_w] = False             # d.e, g.e, eps
    heading = np.isin(pattern.row_kind, (1, 3, 5))           # (3c), (3e), (3g): 1/2 eps^2
    A[pattern.pos_alpha[heading]] = False
    lo = np.ones(pattern.n_con, dtype=bool)
    lo[:nc] = pattern.row_kind == 0                          # (3b): d.pdot_j with pdot_j = 0
    hi = np.ones(pattern.n_con, dtype=bool)
    hi[nc + 1] = False                                       # (3i): V_theta
    return {"A": A, "l": lo, "u": hi}


def _assert_same(problems, padding):
    """Both assemblies of ``problems`` on ``padding`` agree bit for bit (see the module docstring)."""
    want = osqp_assembly.assemble(problems, padding)
    got = assemble_compiled(problems, padding)
    assert got.pattern is want.pattern
    exact = _numpy_trig_is_the_kernels()
    for name in _ARRAYS:
        a, b = getattr(got, name), getattr(want, name)
        assert a.dtype == b.dtype and a.shape == b.shape, name
        if a.dtype != np.float64:
            np.testing.assert_array_equal(a, b, err_msg=name)
            continue
        bitwise = np.ones(a.shape, dtype=bool) if exact else np.broadcast_to(
            _trig_free(got.pattern).get(name, np.ones(a.shape[1:], dtype=bool)), a.shape)
        np.testing.assert_array_equal(a[bitwise], b[bitwise], err_msg=name)
        differ = (a.view(np.uint64) != b.view(np.uint64)) & bitwise
        assert not differ.any(), (f"{name}: bits differ at {np.argwhere(differ)[:5].tolist()}: "
                                  f"{a[differ][:5]} vs {b[differ][:5]}")
        np.testing.assert_allclose(a[~bitwise], b[~bitwise], rtol=1e-9, atol=1e-9, err_msg=name)


def test_numpy_and_the_kernel_share_their_trigonometry_here():
    # not a requirement (see the module docstring), but where it fails the
    # comparisons below are no longer bit for bit: say so
    if not _numpy_trig_is_the_kernels():
        pytest.xfail("NumPy's float64 cos/sin/arctan2 are not the C library's here: trig entries within 1e-9 only")


def _bounded(problems) -> bool:
    return any(math.isfinite(p.params.alpha_min) or math.isfinite(p.params.alpha_max) for p in problems)


def _fit(problems) -> Padding:
    """The exact padding of ``problems`` (no headroom)."""
    return Padding(max(p.n_obstacles for p in problems), max(p.n_neighbours for p in problems),
                   max(p.n_connected for p in problems), _bounded(problems))


def _build_padding(problems) -> Padding:
    """The padding the OSQP build grows to for ``problems``."""
    return padding_for(max(p.n_obstacles for p in problems), max(p.n_neighbours for p in problems),
                       max(p.n_connected for p in problems), _bounded(problems))


# -- hand-built problems ----------------------------------------------------------------------

def _mixed() -> LocalProblem:
    return make_problem([0.0, 0.0, 0.3], [1.0, 1.0], u_prev=[0.2, -0.1],
                        neighbours=[[0.5, 0.1, 1.0], [0.2, -0.4, 0.0]], controls=[[0.3, 0.5], [-0.2, 0.0]],
                        n_connected=1, obstacle_points=[[1.0, 0.0], [0.0, -0.5]], curvature=[math.inf, 0.7],
                        params=QPParams(alpha_min=-5.0, alpha_max=5.0))


def _degenerate() -> LocalProblem:
    # agent on its goal, a neighbour on top of it, an obstacle point at the agent, rho = 0
    return make_problem([0.0, 0.0, 0.0], [0.0, 0.0], neighbours=[[0.0, 0.0, 1.0]], n_connected=1,
                        obstacle_points=[[0.0, 0.0]], curvature=[0.0])


def _near_goal(offset: float) -> LocalProblem:
    return make_problem([1.0, 2.0, -2.5], [1.0 + offset, 2.0], obstacle_points=[[1.3, 2.0]], curvature=[1e-310])


_CASES = {
    "head_on": head_on, "connectivity_edge": connectivity_edge, "free_path": free_path, "mixed": _mixed,
    "degenerate": _degenerate, "goal_within_resolution": lambda: _near_goal(0.9e-8),
    "goal_beyond_resolution": lambda: _near_goal(1.1e-8),
    "behind": lambda: connectivity_edge(gap=0.3, u_prev=-0.2),
}


@pytest.mark.parametrize("name", sorted(_CASES))
@pytest.mark.parametrize("grow, bounds", [((0, 0, 0), None), ((0, 0, 0), True), ((2, 3, 1), None), ((1, 2, 2), True)],
                         ids=["fit", "fit+bounds", "larger", "larger+bounds"])
def test_a_hand_built_problem_alone(name, grow, bounds):
    p = _CASES[name]()
    fit = _fit([p])
    padding = Padding(fit.obstacles + grow[0], fit.neighbours + grow[1], fit.connected + grow[2],
                      fit.alpha_bounds if bounds is None else bounds)
    _assert_same([p], padding)


@pytest.mark.parametrize("padding", [None, Padding(3, 3, 2), Padding(5, 7, 4, True)], ids=["fit", "larger", "bounds"])
def test_the_hand_built_problems_together(padding):
    problems = [f() for f in _CASES.values()]
    _assert_same(problems, padding or _fit(problems))
    _assert_same(problems[::-1], padding or _fit(problems))


def test_heading_rows_out_of_scope_keep_their_alpha():
    base = _mixed()
    p = dataclasses.replace(base, obstacle_heading_active=np.array([False, True]),
                            agent_heading_active=np.array([True, False]))
    assert p.heading_masked
    for padding in (_fit([p]), Padding(3, 3, 3, True)):
        _assert_same([p], padding)
        _assert_same([base, p, head_on()], padding)
    batch = assemble_compiled([p], _fit([p]))
    assert batch.var_mask[0].all() and batch.row_mask[0].all()


def test_params_that_differ_between_problems():
    problems = [dataclasses.replace(_mixed(), params=QPParams(safety_distance=d, theta_threshold=t, weight_alpha=w))
                for d, t, w in ((0.1, 0.5, 1.0), (0.137, 0.3, 2.5), (0.05, 1.1, 0.25))]
    _assert_same(problems, _fit(problems))
    # equal but distinct instances count as shared
    twins = [dataclasses.replace(_mixed(), params=QPParams(safety_distance=0.137)) for _ in range(3)]
    _assert_same(twins, _fit(twins))


def test_more_connected_than_neighbours_reads_the_unused_slots_alike():
    # not a valid problem (c <= n), but both assemblies must still agree: the
    # connectivity rows then read unused neighbour slots, and with Cp = Np + 1
    # the goal slot
    base = dataclasses.replace(_mixed(), pose=np.array([0.3, -0.2, 0.3]))
    for c, padding in ((3, Padding(2, 2, 3)), (4, Padding(2, 3, 4, True)), (4, Padding(3, 4, 5))):
        p = dataclasses.replace(base, n_connected=c)
        _assert_same([p], padding)
        _assert_same([head_on(), p], padding)


def test_a_padding_with_more_connected_slots_than_neighbour_slots_plus_one_is_refused():
    # its connectivity rows would read slots that do not exist (assemble: IndexError)
    for padding in (Padding(1, 1, 3), Padding(0, 0, 2)):
        with pytest.raises(IndexError):
            osqp_assembly.assemble([free_path()], padding)
        with pytest.raises(IndexError, match="connected slots"):
            assemble_compiled([free_path()], padding)


def _pow_differs_from_product() -> float:
    """A value whose ``x ** 2`` (C pow) and ``x * x`` differ in the last bit."""
    rng = np.random.default_rng(7)
    for x in rng.uniform(0.05, 0.5, 100_000).tolist():
        if x ** 2 != x * x:
            return x
    raise AssertionError("no such value found")


def test_shared_params_are_squared_like_python_and_differing_ones_like_numpy():
    # osqp_assembly squares a shared safety distance with Python's ** and
    # per-problem ones as arrays (x * x); the kernel must follow both
    d_m = _pow_differs_from_product()
    assert (-0.5 * d_m ** 2) != (-0.5 * np.array([d_m]) ** 2)[0]
    params = QPParams(safety_distance=d_m, theta_threshold=d_m, theta_goal_threshold=d_m, connect_radius=d_m,
                      theta_connect_threshold=d_m)
    p = dataclasses.replace(_mixed(), params=params)
    # every target at the agent: each alpha coefficient and the V_theta bound is
    # the squared constant itself, so a last-bit difference cannot round away
    here = [0.3, -0.2]
    at_agent = make_problem([*here, 0.3], here, neighbours=[[*here, 1.0], [*here, 0.0]], n_connected=1,
                            obstacle_points=[here], curvature=[0.5], params=params)
    for problems in ([p], [at_agent], [p, at_agent]):            # one shared QPParams
        _assert_same(problems, _fit(problems))
    other = dataclasses.replace(head_on(), params=QPParams())
    for problems in ([p, other], [at_agent, other]):             # differing QPParams
        _assert_same(problems, _fit(problems))


# -- generated problems -----------------------------------------------------------------------

_coord = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
_angle = st.floats(-7.0, 7.0, allow_nan=False, allow_infinity=False)
_curvature = st.one_of(st.sampled_from([0.0, math.inf, 1e-310, 5e-324]), st.floats(1e-3, 10.0))
_qp_params = st.builds(
    QPParams,
    safety_distance=st.floats(0.01, 0.5), connect_radius=st.floats(0.5, 3.0), v_max=st.floats(0.1, 1.0),
    omega_max=st.floats(0.5, 3.0), v_min=st.floats(-1.0, 0.0), lambda_p=st.floats(0.1, 3.0),
    lambda_theta=st.floats(0.1, 3.0), theta_threshold=st.floats(0.05, 1.5),
    theta_goal_threshold=st.floats(0.01, 0.2), theta_connect_threshold=st.floats(0.5, 7.0),
    weight_v=st.floats(0.1, 5.0), weight_omega=st.floats(0.1, 5.0), weight_alpha=st.floats(0.1, 5.0),
    weight_delta=st.floats(0.1, 5.0),
    alpha_min=st.one_of(st.just(-math.inf), st.floats(-20.0, -0.1)),
    alpha_max=st.one_of(st.just(math.inf), st.floats(0.1, 20.0)),
)


@st.composite
def _points_near(draw, x: float, y: float):
    """The agent's own position, a point within about 1e-8 m of it, or anywhere."""
    kind = draw(st.sampled_from(["same", "near", "far"]))
    if kind == "same":
        return x, y
    if kind == "near":
        r = draw(st.sampled_from([0.5e-8, 0.999e-8, 1e-8, 1.001e-8, 2e-8]))
        a = draw(_angle)
        return x + r * math.cos(a), y + r * math.sin(a)
    return draw(_coord), draw(_coord)


@st.composite
def _problem(draw, params: QPParams):
    x, y, theta = draw(_coord), draw(_coord), draw(_angle)
    m, n = draw(st.integers(0, 3)), draw(st.integers(0, 3))
    points = [draw(_points_near(x, y)) for _ in range(m)]
    neighbours = [(*draw(_points_near(x, y)), draw(_angle)) for _ in range(n)]
    controls = [(draw(st.floats(-0.5, 0.5)), draw(st.floats(-2.0, 2.0))) for _ in range(n)]
    masked = draw(st.booleans())
    return LocalProblem(
        agent=0, pose=np.array([x, y, theta]), goal=np.array(draw(_points_near(x, y))),
        u_prev=np.array([draw(st.floats(-0.5, 0.5)), draw(st.floats(-2.0, 2.0))]),
        neighbour_ids=np.arange(1, n + 1), neighbour_poses=np.array(neighbours, dtype=float).reshape(n, 3),
        neighbour_controls=np.array(controls, dtype=float).reshape(n, 2), n_connected=draw(st.integers(0, n)),
        obstacle_ids=np.arange(m), obstacle_points=np.array(points, dtype=float).reshape(m, 2),
        obstacle_curvature=np.array([draw(_curvature) for _ in range(m)], dtype=float), params=params,
        obstacle_heading_active=draw(st.lists(st.booleans(), min_size=m, max_size=m)) if masked else None,
        agent_heading_active=draw(st.lists(st.booleans(), min_size=n, max_size=n)) if masked else None,
    )


@st.composite
def _batch(draw):
    K = draw(st.integers(1, 4))
    sharing = draw(st.sampled_from(["one", "equal", "differ"]))
    shared = draw(_qp_params)
    params = [shared if sharing == "one" else dataclasses.replace(shared) if sharing == "equal" else draw(_qp_params)
              for _ in range(K)]
    problems = [draw(_problem(p)) for p in params]
    grow = draw(st.tuples(st.integers(0, 2), st.integers(0, 2), st.integers(0, 2)))
    fit = _fit(problems)
    padding = Padding(fit.obstacles + grow[0], fit.neighbours + grow[1],
                      min(fit.connected + grow[2], fit.neighbours + grow[1]),
                      draw(st.booleans()))        # alpha bounds with or without finite alpha_min/max
    return problems, padding


@settings(deadline=None)
@given(_batch())
def test_generated_batches(case):
    problems, padding = case
    _assert_same(problems, padding)
    _assert_same(problems[:1], padding)


# -- closed loops -----------------------------------------------------------------------------

class _Recorder:
    """A local-QP solver that records every problem it is given, then delegates."""

    def __init__(self, inner):
        self.inner = inner
        self.steps: list[list[LocalProblem]] = []     # the problems of each solve_many call
        self.single: list[LocalProblem] = []

    def solve_many(self, problems):
        self.steps.append(list(problems))
        return self.inner.solve_many(problems)

    def solve(self, problem):
        self.single.append(problem)
        return self.inner.solve(problem)

    def __getattr__(self, name):
        return getattr(self.inner, name)


_RUNS = {
    **{name: {} for name in ("apartment", "crossing", "narrow", "apartment-sealed", "crossing-discs", "narrow-wide")},
    "apartment@radius": {"heading_scope": "radius", "heading_radius": 0.5},
    "narrow@cone": {"heading_scope": "cone", "heading_cone": 0.8},
}
_harvested: dict[str, _Recorder] = {}


def _harvest(run: str) -> _Recorder:
    """The problems of 30 closed-loop steps of the hierarchical controller (OSQP build)."""
    if run not in _harvested:
        import reference
        from falsify.controllers import ControllerSpec

        scenario = reference.builtin_scenario(run.split("@")[0])
        controller = ControllerSpec("hierarchical", "osqp", options=_RUNS[run]).build(scenario)
        controller.solver = recorder = _Recorder(controller.solver)
        reference.simulate(scenario, controller, steps=30)
        _harvested[run] = recorder
    return _harvested[run]


def test_the_closed_loop_runs_cover_the_builtin_scenarios():
    import reference

    assert set(reference.builtin_names()) <= {run.split("@")[0] for run in _RUNS}


@pytest.mark.parametrize("run", sorted(_RUNS))
def test_every_problem_of_a_closed_loop(run):
    recorder = _harvest(run)
    n_agents = len(recorder.steps[0])
    # one call per step with every agent's QP (3), and the auctions' calls with their QP(N~_i minus j)
    assert sum(len(step) == n_agents for step in recorder.steps) >= 30 and len(recorder.steps) > 30
    for step in recorder.steps:
        _assert_same(step, _build_padding(step))
        for problem in step:
            _assert_same([problem], _build_padding([problem]))
    for problem in recorder.single:
        _assert_same([problem], _build_padding([problem]))
    if "@" in run:
        assert any(p.heading_masked for step in recorder.steps for p in step)


# -- errors and packaging ---------------------------------------------------------------------

@pytest.mark.parametrize("padding", [Padding(1, 2, 1), Padding(2, 1, 1), Padding(2, 2, 0), Padding(0, 0, 0, True)])
def test_a_problem_that_does_not_fit_raises_the_same_error(padding):
    problems = [head_on(), _mixed()]
    with pytest.raises(ValueError) as want:
        osqp_assembly.assemble(problems, padding)
    with pytest.raises(ValueError) as got:
        assemble_compiled(problems, padding)
    assert str(got.value) == str(want.value) == f"a problem does not fit {padding}"


def test_arrays_without_one_row_per_id_are_refused():
    p = dataclasses.replace(_mixed(), obstacle_points=np.array([[1.0, 0.0]]))
    with pytest.raises(ValueError, match="one row per"):
        assemble_compiled([p], _fit([p]))


def test_the_parameter_columns_are_the_qp_params():
    assert sorted(PARAM_COLUMNS) == sorted(f.name for f in dataclasses.fields(QPParams))


def test_the_parameter_array_of_an_instance_is_made_once_and_is_that_instance_s():
    from reference.qp.compiled.assembly import _PARAM_ARRAYS, _param_array

    base = QPParams()
    assert _param_array(base) is _param_array(base)
    for k in range(100):  # more instances than the cache holds, each dropped at once, so that ids are reused
        params = dataclasses.replace(base, alpha_max=1.0 + k, weight_v=0.5 * k)
        expected = [getattr(params, name) for name in PARAM_COLUMNS]
        assert _param_array(params).tolist() == [expected]
        assert len(_PARAM_ARRAYS) <= 64
        del params


def test_numba_is_not_imported_by_the_rest_of_the_project():
    code = ("import sys, reference, reference.qp.osqp_assembly, reference.qp.osqp_build, reference.qp.compiled; "
            "assert 'numba' not in sys.modules, 'numba imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
