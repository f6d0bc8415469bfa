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
scenarios of N agents at a fixed density (:func:`grid_scenario`).  The
records are printed as text tables by :func:`reports.bench_text.render_bench`.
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
from reference import schemas

from .grid import grid_scenario
from .throughput import CAMPAIGN, Throughput, run_throughput

if TYPE_CHECKING:  # the QP stack is imported where it runs, not by `falsify bench --help`
    from reference.qp.problem import LocalProblem, LocalSolution

__all__ = [
    "BENCH_SOLVERS", "KERNEL_SOLVERS", "THROUGHPUT_SOLVERS", "PAPER_TABLE_I", "TimingSolver", "QPTiming", "LoopResult",
    "ScalingResult", "BenchResult", "machine", "grid_scenario", "run_loop", "run_scaling", "run_bench",
]

PAPER_TABLE_I = {
    # scenario: (agents, proposed method s, CBF-QP s) -- Table I, per agent per step
    "apartment": (5, 0.01, 0.0092),
    "crossing": (10, 0.0051, 0.0036),
    "narrow": (24, 0.0089, 0.0059),
}
"""Table I of the paper: average time per agent per step (s)."""


def _naive() -> Any:
    from reference.qp.osqp_naive import NaiveOSQPSolver

    return NaiveOSQPSolver()


BENCH_SOLVERS: dict[str, Callable[[], Any]] = {
    "cvxpy": lambda: reference.make_solver("cvxpy"),
    "osqp-naive": _naive,
    "osqp": lambda: reference.make_solver("osqp"),
    "osqp-numpy": lambda: reference.make_solver("osqp-numpy"),
    "osqp-block": lambda: _build(mode="block"),
    "daqp": lambda: reference.make_solver("daqp"),
    "exact": lambda: reference.make_solver("exact"),
}
"""The solvers ``falsify bench`` compares: the cvxpy reference, naive OSQP
(:mod:`reference.qp.osqp_naive`), the OSQP build (per-agent workspaces with
the compiled kernel, the default; the same with the NumPy hot start;
block-diagonal), the exact DAQP arbiter, and the exact path on the compiled
kernel."""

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
        from reference.qp.step_solutions import StepSolutions, solution_sequence   # not at `bench --help`

        self._arrays, self._sequence = StepSolutions, solution_sequence
        self.inner = inner
        self.times: list[float] = []
        self.cpu: list[float] = []
        self.statuses: dict[str, int] = {}
        self.recovered = 0
        self.hot_started = 0
        if callable(getattr(inner, "solve_many", None)):
            self.solve_many = self._solve_many

    def _record(self, solutions: Sequence[LocalSolution]) -> None:
        # a StepSolutions is read from its arrays, as the simulator reads it, without an object per answer
        pairs = (zip(solutions.statuses, solutions.notes) if isinstance(solutions, self._arrays)
                 else ((s.status, s.info) for s in solutions))
        for status, info in pairs:
            self.statuses[status.value] = self.statuses.get(status.value, 0) + 1
            if isinstance(info, Mapping):
                self.recovered += bool(info.get("recovered_by"))
                self.hot_started += bool(info.get("hot_start"))

    def solve(self, problem: LocalProblem) -> LocalSolution:
        began, cpu = time.perf_counter(), time.thread_time()
        sol = self.inner.solve(problem)
        self.times.append(time.perf_counter() - began)
        self.cpu.append(time.thread_time() - cpu)
        self._record([sol])
        return sol

    def _solve_many(self, problems: Sequence[LocalProblem]) -> Sequence[LocalSolution]:
        began, cpu = time.perf_counter(), time.thread_time()
        sols = self._sequence(self.inner.solve_many(problems))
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
    :mod:`falsify.experiments.throughput`.
    """

    machine: dict[str, Any]
    loops: tuple[LoopResult, ...]
    scaling: tuple[ScalingResult, ...]
    readings: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    compile_seconds: float | None = None
    throughput: tuple[Throughput, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {"schema": schemas.BENCH, "machine": self.machine, "loops": [asdict(r) for r in self.loops],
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
