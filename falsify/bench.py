"""Benchmarks of the local QP (3) solvers in closed loop (``falsify bench``).

Every solver runs the same controller on the same scenario for the same
number of steps, each in its own closed loop, in one process, so that the
ratios to the cvxpy reference are measured under the same load.  Timings
are wall-clock (``time.perf_counter``) and summarized by median and p90:

* per agent-QP: the solver's own time per problem, assembly and the KKT
  check included (a ``solve_many`` call is divided by its problem count);
* per agent-step: the controller's ``step`` time divided by the number of
  agents (sensing, every QP of the step, planner and auction included).

The scaling run times the cbfqp controller with the OSQP build on generated
scenarios of N agents at a fixed density (:func:`grid_scenario`).
"""

from __future__ import annotations

import math
import os
import platform
import time
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Mapping, Sequence

import numpy as np

import reference

from .throughput import CAMPAIGN, Throughput, run_throughput

if TYPE_CHECKING:  # the QP stack is imported where it runs, not by `falsify bench --help`
    from reference.qp.problem import LocalProblem, LocalSolution

__all__ = [
    "BENCH_SOLVERS", "KERNEL_SOLVERS", "THROUGHPUT_SOLVERS", "PAPER_TABLE_I", "TimingSolver", "NaiveOSQPSolver", "QPTiming", "LoopResult",
    "ScalingResult", "BenchResult", "machine", "grid_scenario", "run_loop", "run_scaling", "run_bench", "render",
]

PAPER_TABLE_I = {
    # scenario: (agents, proposed method s, CBF-QP s) -- Table I, per agent per step
    "apartment": (5, 0.01, 0.0092),
    "crossing": (10, 0.0051, 0.0036),
    "narrow": (24, 0.0089, 0.0059),
}
"""Table I of the paper: average time per agent per step (s)."""


class NaiveOSQPSolver:
    """OSQP as a straightforward implementation uses it: matrices built and
    ``setup`` called for every problem, no warm start, OSQP's status trusted."""

    name = "osqp-naive"

    def solve(self, problem: LocalProblem) -> LocalSolution:
        import osqp

        from reference.qp.osqp_assembly import Padding, assemble
        from reference.qp.problem import LocalSolution, SolveStatus

        began = time.perf_counter()
        bounded = math.isfinite(problem.params.alpha_min) or math.isfinite(problem.params.alpha_max)
        batch = assemble([problem], Padding(problem.n_obstacles, problem.n_neighbours, problem.n_connected, bounded))
        pat = batch.pattern
        solver = osqp.OSQP()
        solver.setup(pat.P_matrix(batch.P[0]), batch.q[0], pat.A_matrix(batch.A[0]), batch.l[0], batch.u[0],
                     verbose=False, eps_abs=1e-6, eps_rel=1e-6, polishing=True)
        res = solver.solve(raise_error=False)
        ok = res.info.status_val == 1
        z = np.asarray(res.x, float)
        return LocalSolution(u=z[:2].copy() if ok else np.full(2, np.nan),
                             status=SolveStatus.OPTIMAL if ok else SolveStatus.INACCURATE,
                             objective=float(batch.objective(z[None])[0]) if ok else math.nan,
                             z=z if ok else None, solve_time=time.perf_counter() - began)


BENCH_SOLVERS: dict[str, Callable[[], Any]] = {
    "cvxpy": lambda: reference.make_solver("cvxpy"),
    "osqp-naive": NaiveOSQPSolver,
    "osqp": lambda: reference.make_solver("osqp"),
    "osqp-numpy": lambda: reference.make_solver("osqp-numpy"),
    "osqp-block": lambda: _build(mode="block"),
    "daqp": lambda: reference.make_solver("daqp"),
    "exact": lambda: reference.make_solver("exact"),
}
"""The solvers ``falsify bench`` compares: the cvxpy reference, naive OSQP,
the OSQP build (per-agent workspaces with the compiled kernel, the default;
the same with the NumPy hot start; block-diagonal), the exact DAQP arbiter,
and the exact path on the compiled kernel."""

KERNEL_SOLVERS = frozenset({"osqp", "exact"})
"""Bench solvers that run the compiled kernel (compiled, or loaded from the cache, before the loops)."""

THROUGHPUT_SOLVERS = ("osqp", "osqp-numpy")
"""The campaign throughput compares the OSQP build with and without its compiled kernel."""


def _build(**settings: Any) -> Any:
    from reference.qp.osqp_build import OSQPBuildSolver

    return OSQPBuildSolver(**settings)


class TimingSolver:
    """Wraps a QP plug-in and records the time of every problem it solves."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.times: list[float] = []
        self.cpu: list[float] = []
        self.statuses: dict[str, int] = {}
        self.recovered = 0
        self.hot_started = 0
        if callable(getattr(inner, "solve_many", None)):
            self.solve_many = self._solve_many

    def _record(self, solutions: Sequence[LocalSolution]) -> None:
        for s in solutions:
            self.statuses[s.status.value] = self.statuses.get(s.status.value, 0) + 1
            if isinstance(s.info, dict):
                self.recovered += bool(s.info.get("recovered_by"))
                self.hot_started += bool(s.info.get("hot_start"))

    def solve(self, problem: LocalProblem) -> LocalSolution:
        began, cpu = time.perf_counter(), time.thread_time()
        sol = self.inner.solve(problem)
        self.times.append(time.perf_counter() - began)
        self.cpu.append(time.thread_time() - cpu)
        self._record([sol])
        return sol

    def _solve_many(self, problems: Sequence[LocalProblem]) -> list[LocalSolution]:
        began, cpu = time.perf_counter(), time.thread_time()
        sols = list(self.inner.solve_many(problems))
        if problems:
            self.times.extend([(time.perf_counter() - began) / len(problems)] * len(problems))
            self.cpu.extend([(time.thread_time() - cpu) / len(problems)] * len(problems))
        self._record(sols)
        return sols


class TimingController:
    """Wraps a controller and records the wall and CPU time of every step."""

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.times: list[float] = []
        self.cpu: list[float] = []

    def step(self, state: Any) -> Any:
        began, cpu = time.perf_counter(), time.thread_time()
        out = self.inner.step(state)
        self.times.append(time.perf_counter() - began)
        self.cpu.append(time.thread_time() - cpu)
        return out


@dataclass(frozen=True)
class QPTiming:
    """Median and p90 of a list of times (s), and how many there were."""

    median: float
    p90: float
    count: int

    @classmethod
    def of(cls, times: Sequence[float]) -> "QPTiming":
        t = np.asarray(times, float)
        if not t.size:
            return cls(math.nan, math.nan, 0)
        return cls(float(np.median(t)), float(np.percentile(t, 90)), int(t.size))


@dataclass(frozen=True)
class LoopResult:
    """One closed loop: scenario, controller, solver and its timings."""

    scenario: str
    controller: str
    solver: str
    agents: int
    steps: int
    per_qp: QPTiming
    per_agent_step: QPTiming
    per_qp_cpu: QPTiming
    per_agent_step_cpu: QPTiming
    statuses: dict[str, int] = field(default_factory=dict)
    recovered: int = 0
    hot_started: int = 0


@dataclass(frozen=True)
class ScalingResult:
    """Time per agent-step of cbfqp + the OSQP build on a generated scenario of N agents."""

    agents: int
    obstacles: int
    steps: int
    per_agent_step: QPTiming
    per_qp: QPTiming
    per_agent_step_cpu: QPTiming
    mean_neighbours: float


@dataclass(frozen=True)
class BenchResult:
    """Everything one ``falsify bench`` run measured.

    ``compile_seconds`` is the time the compiled kernel took to be ready
    before the loops (a compile, or a load from numba's on-disk cache;
    None when no timed solver uses it); ``throughput`` the campaign runs of
    :mod:`falsify.throughput`.
    """

    machine: dict[str, Any]
    loops: tuple[LoopResult, ...]
    scaling: tuple[ScalingResult, ...]
    readings: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    compile_seconds: float | None = None
    throughput: tuple[Throughput, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {"schema": "bench/1", "machine": self.machine, "loops": [asdict(r) for r in self.loops],
                "scaling": [asdict(r) for r in self.scaling], "paper_table_i": PAPER_TABLE_I,
                "readings": {k: dict(v) for k, v in self.readings.items()}, "compile_seconds": self.compile_seconds,
                "throughput": [{**asdict(t), "per_minute": t.per_minute} for t in self.throughput],
                "throughput_campaign": asdict(CAMPAIGN)}


def machine() -> dict[str, Any]:
    """nproc, CPU model (``/proc/cpuinfo``), load average, Python and the solver versions."""
    model = "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    versions = {}
    for mod in ("numpy", "scipy", "osqp", "cvxpy", "clarabel"):
        try:
            versions[mod] = __import__(mod).__version__
        except Exception:  # noqa: BLE001 - a missing package is reported, not fatal
            versions[mod] = None
    try:
        load = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        load = None
    return {"nproc": os.cpu_count(), "cpu": model, "load_average": load, "python": platform.python_version(),
            "versions": versions}


def grid_scenario(n_agents: int, *, spacing: float = 0.6, group_size: int = 4, obstacle_every: int = 6,
                  seed: int = 0) -> reference.Scenario:
    """N agents at a fixed density: a jittered square grid of pitch ``spacing``.

    Groups of up to ``group_size`` consecutive agents on a row (connected at
    t = 0, pitch < R_s); every goal is its start moved by (2 spacing, spacing)
    (so goals keep the starts' separations); a disc of radius 0.12 m sits in
    the middle of every ``obstacle_every``-th grid cell that is clear of all
    starts and goals.  Density: 1 / spacing^2 agents per m^2 whatever N.
    """
    rng = np.random.default_rng(seed)
    side = int(math.ceil(math.sqrt(n_agents)))
    ij = np.array([(i, j) for j in range(side) for i in range(side)][:n_agents], float)
    starts = ij * spacing + rng.uniform(-0.05, 0.05, ij.shape)
    shift = np.array([2 * spacing, spacing])
    goals = starts + shift
    heading = math.atan2(shift[1], shift[0])
    per_row = -(-side // group_size)
    group = ij[:, 1].astype(int) * per_row + ij[:, 0].astype(int) // group_size   # groups never wrap a row
    agents = tuple(reference.Agent((float(x), float(y), heading), (float(gx), float(gy)), int(g))
                   for (x, y), (gx, gy), g in zip(starts, goals, group))
    cells = np.array([(i + 0.5, j + 0.5) for j in range(-1, side + 2) for i in range(-1, side + 3)]) * spacing
    pts = np.vstack((starts, goals))
    obstacles = []
    for k, c in enumerate(cells):
        if k % obstacle_every == 0 and np.min(np.linalg.norm(pts - c, axis=1)) >= 0.12 + 0.15:
            obstacles.append(reference.Circle((float(c[0]), float(c[1])), 0.12))
    return reference.Scenario(f"grid-{n_agents}", reference.Params(max_steps=1000), agents, tuple(obstacles))


def run_loop(scenario: reference.Scenario, controller: str, solver_name: str, steps: int,
             readings: Mapping[str, Any] | None = None) -> LoopResult:
    """Run ``controller`` with the named bench solver for ``steps`` steps and time it,
    under ``readings`` of the paper (resolved for ``controller``; none: the default set)."""
    from reference.reading_apply import prepare

    solver = TimingSolver(BENCH_SOLVERS[solver_name]())
    prepared = prepare(scenario, controller, readings or {}, {})
    scenario = prepared.scenario
    ctrl = TimingController(reference.make_controller(controller, scenario, solver=solver, **prepared.options))
    trace = reference.simulate(scenario, ctrl, steps=steps, stop_at_goal=False)
    n = scenario.n_agents
    return LoopResult(scenario.name, controller, solver_name, n, trace.n_steps,
                      QPTiming.of(solver.times), QPTiming.of(np.asarray(ctrl.times) / n),
                      QPTiming.of(solver.cpu), QPTiming.of(np.asarray(ctrl.cpu) / n),
                      dict(solver.statuses), solver.recovered, solver.hot_started)


def run_scaling(n_agents: int, steps: int) -> ScalingResult:
    """cbfqp + the OSQP build on :func:`grid_scenario` (``n_agents``) for ``steps`` steps.

    The first step (every workspace set up) is left out of the medians.
    """
    scenario = grid_scenario(n_agents)
    solver = TimingSolver(BENCH_SOLVERS["osqp"]())
    ctrl = TimingController(reference.make_controller("cbfqp", scenario, solver=solver))
    trace = reference.simulate(scenario, ctrl, steps=steps, stop_at_goal=False)
    from reference.qp import neighbour_sets

    nb = np.mean([len(s) for s in neighbour_sets(trace.poses[-1], scenario.params.sensing_radius)])
    skip = 1 if len(ctrl.times) > 1 else 0
    return ScalingResult(n_agents, len(scenario.obstacles), trace.n_steps,
                         QPTiming.of(np.asarray(ctrl.times[skip:]) / n_agents),
                         QPTiming.of(solver.times[skip * n_agents:]),
                         QPTiming.of(np.asarray(ctrl.cpu[skip:]) / n_agents), float(nb))


def run_bench(*, scenarios: Sequence[str], controllers: Sequence[str], solvers: Sequence[str],
              steps: int, cvxpy_steps: int, scaling: Sequence[int], scaling_steps: Sequence[int],
              progress: Callable[[int, int, str], None] | None = None,
              readings: Mapping[str, Mapping[str, Any]] | None = None, throughput: int = 0) -> BenchResult:
    """The compiled kernel made ready, every (scenario, controller, solver) loop, the scaling runs,
    then the campaign throughput (``throughput`` scenarios per solver of :data:`THROUGHPUT_SOLVERS`).

    ``readings`` maps a controller to the readings its loops run under.

    ``cvxpy_steps`` (<= ``steps``) limits the reference's loops, which are
    two orders of magnitude slower; medians need far fewer samples than
    the loop has QPs.
    """
    compile_seconds = None
    if KERNEL_SOLVERS & set(solvers) or scaling or throughput:      # the scaling runs use the OSQP build
        from reference.qp.compiled import warm

        compile_seconds = warm()
    jobs = [(s, c, v) for s in scenarios for c in controllers for v in solvers]
    total = len(jobs) + len(scaling) + (len(THROUGHPUT_SOLVERS) if throughput else 0)
    loops = []
    for k, (s, c, v) in enumerate(jobs):
        if progress:
            progress(k, total, f"{s}/{c}/{v}")
        n = cvxpy_steps if v == "cvxpy" else steps
        loops.append(run_loop(reference.builtin_scenario(s), c, v, n, (readings or {}).get(c)))
    runs = []
    for k, (n, st) in enumerate(zip(scaling, scaling_steps)):
        if progress:
            progress(len(jobs) + k, total, f"scaling N={n}")
        runs.append(run_scaling(n, st))
    rates = []
    for k, solver in enumerate(THROUGHPUT_SOLVERS if throughput else ()):
        if progress:
            progress(len(jobs) + len(scaling) + k, total, f"campaign throughput {solver}")
        rates.append(run_throughput(solver, throughput))
    if progress:
        progress(total, total, "done")
    return BenchResult(machine(), tuple(loops), tuple(runs), dict(readings or {}), compile_seconds, tuple(rates))


def _us(x: float) -> str:
    return "-" if not math.isfinite(x) else (f"{x * 1e6:8.0f}" if x * 1e6 >= 10 else f"{x * 1e6:8.1f}")


def render(result: BenchResult) -> str:
    """The benchmark as text tables: per-QP and per-agent-step times (wall
    and CPU), ratios to the cvxpy reference of the same run, Table I, and
    the scaling run."""
    m = result.machine
    out = [f"machine: {m['nproc']} cores, {m['cpu']}, load average {m.get('load_average')}, Python {m['python']}, "
           + ", ".join(f"{k} {v}" for k, v in m["versions"].items() if v)]
    out.append("times in microseconds, median (p90 in the JSON); wall = perf_counter, cpu = this thread's CPU time "
               "(robust to other load on the machine); ratio = cvxpy median / this median, same run")
    if result.compile_seconds is not None:
        out.append(f"compiled kernel ready in {result.compile_seconds:.1f} s before the loops (a first compile on "
                   "this machine, or a load from numba's on-disk cache)")
    by = {(r.scenario, r.controller, r.solver): r for r in result.loops}
    order = list(PAPER_TABLE_I)
    combos = sorted({(r.scenario, r.controller) for r in result.loops},
                    key=lambda t: (order.index(t[0]) if t[0] in order else len(order), t[1]))
    for scen, ctrl in combos:
        rows = [r for r in result.loops if r.scenario == scen and r.controller == ctrl]
        ref = by.get((scen, ctrl, "cvxpy"))
        agents, proposed, cbfqp = PAPER_TABLE_I.get(scen, (rows[0].agents, math.nan, math.nan))
        paper = cbfqp if ctrl == "cbfqp" else proposed
        out.append("")
        out.append(f"{scen} ({agents} agents), controller {ctrl}; paper Table I: {paper * 1e6:.0f} us per agent-step "
                   f"({'CBF-QP' if ctrl == 'cbfqp' else 'proposed method'})")
        out.append(f"  {'solver':<11} {'steps':>5} {'QP wall':>8} {'p90':>8} {'QP cpu':>8} {'ratio':>7} "
                   f"{'stp wall':>8} {'stp cpu':>8} {'ratio':>7} {'paper/x':>7}  statuses")
        for r in rows:
            def ratio(a: float, b: float) -> float:
                return a / b if math.isfinite(a) and b > 0 else math.nan
            q_ratio = ratio(ref.per_qp_cpu.median, r.per_qp_cpu.median) if ref else math.nan
            s_ratio = ratio(ref.per_agent_step_cpu.median, r.per_agent_step_cpu.median) if ref else math.nan
            st = ", ".join(f"{k} {v}" for k, v in sorted(r.statuses.items()))
            if r.hot_started:
                st += f" (hot-started {r.hot_started})"
            if r.recovered:
                st += f" (recovered {r.recovered})"
            out.append(f"  {r.solver:<11} {r.steps:>5} {_us(r.per_qp.median)} {_us(r.per_qp.p90)} {_us(r.per_qp_cpu.median)} "
                       f"{q_ratio:7.1f} {_us(r.per_agent_step.median)} {_us(r.per_agent_step_cpu.median)} {s_ratio:7.1f} "
                       f"{ratio(paper, r.per_agent_step.median):7.1f}  {st}")
    if result.scaling:
        out.append("")
        out.append("scaling: cbfqp + OSQP build on generated grids (fixed density: 1 agent per 0.36 m^2)")
        out.append(f"  {'N':>5} {'obstacles':>9} {'steps':>5} {'nbrs':>5} {'QP wall':>8} {'stp wall':>8} {'p90':>8} "
                   f"{'stp cpu':>8} {'cpu/N0':>6}")
        base = result.scaling[0].per_agent_step_cpu.median
        for r in result.scaling:
            out.append(f"  {r.agents:>5} {r.obstacles:>9} {r.steps:>5} {r.mean_neighbours:5.1f} {_us(r.per_qp.median)} "
                       f"{_us(r.per_agent_step.median)} {_us(r.per_agent_step.p90)} {_us(r.per_agent_step_cpu.median)} "
                       f"{r.per_agent_step_cpu.median / base:6.2f}")
    if result.throughput:
        out.append("")
        c = CAMPAIGN
        out.append(f"campaign throughput: {c.controller}, {c.agents}-agent grids, {c.steps} steps, default properties, "
                   "no shrinking; scenarios per CPU minute")
        base = result.throughput[-1].per_minute
        for t in result.throughput:
            out.append(f"  {t.solver:<11} {t.scenarios:>3} scenarios {t.steps:>6} steps {t.cpu_seconds:8.1f} s cpu "
                       f"{t.per_minute:8.1f} per minute  x{t.per_minute / base:.2f}")
    return "\n".join(out)
