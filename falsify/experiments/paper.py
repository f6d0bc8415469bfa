"""Reproduce the paper's evaluation (Sec. IV, Figs. 3-5, Table I).

Runs the built-in scenarios with the paper's four methods -- the proposed
hierarchical controller and the CBF-QP baseline (both with the local-QP
solver ``osqp``), and the centralized MPC with horizons T = 10 and T = 20 --
and measures each run's outcome (:mod:`falsify.experiments.outcomes`), time to
completion, safety and connectivity margins and controller time per agent
and step, next to the paper's Table I.

Run time is bounded per run by a step cap and a wall-time cap: a centralized
MPC over 24 agents and 20 steps on ``narrow`` would otherwise take hours.  A
run that stalls (mean speed below ``u_min`` for the deadlock window) is
stopped early: it is deadlocked by definition and further steps cannot
change that verdict unless the controller would recover, which is what the
window's length is for.  Capped and stopped runs are reported as such.
"""

from __future__ import annotations

import os
import time
import traceback
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping

import numpy as np

import reference
from reference.json_numbers import json_finite
from reference.metrics import at_goal, mean_speed
from reference.reading_apply import applies, prepare, select, selection_label
from reference.readings import reading

from .outcomes import Margins, Outcome, classify, margins

__all__ = [
    "Method", "METHODS", "TABLE_I", "Budget", "PaperConfig", "RunResult", "quick_config", "full_config",
    "run_one", "run_paper", "method_availability", "RESULT_COLUMNS",
]


@dataclass(frozen=True)
class Method:
    """One compared method.

    Attributes
    ----------
    key : str
        Short name used on the command line and in the files.
    label : str
        Row label of Table I.
    controller : str
        ``reference.make_controller`` kind.
    solver : str or None
        Local-QP solver, for QP-based controllers.
    options : mapping
        Controller options (``horizon`` for MPC).
    """

    key: str
    label: str
    controller: str
    solver: str | None = None
    options: Mapping[str, Any] = field(default_factory=dict)

    @property
    def is_mpc(self) -> bool:
        return self.controller == "mpc"


METHODS: tuple[Method, ...] = (
    Method("proposed", "Proposed method", "hierarchical", "osqp"),
    Method("cbfqp", "CBF-QP", "cbfqp", "osqp"),
    Method("mpc10", "MPC (T = 10)", "mpc", None, {"horizon": 10}),
    Method("mpc20", "MPC (T = 20)", "mpc", None, {"horizon": 20}),
)

TABLE_I: dict[tuple[str, str], float] = {
    ("apartment", "proposed"): 0.01, ("apartment", "cbfqp"): 0.0092,
    ("apartment", "mpc10"): 0.1, ("apartment", "mpc20"): 0.3,
    ("crossing", "proposed"): 0.0051, ("crossing", "cbfqp"): 0.0036,
    ("crossing", "mpc10"): 0.3, ("crossing", "mpc20"): 0.8,
    ("narrow", "proposed"): 0.0089, ("narrow", "cbfqp"): 0.0059,
    ("narrow", "mpc10"): 0.45, ("narrow", "mpc20"): 1.9,
}
"""Table I of the paper: average computation time per agent and step (s),
on an Intel Xeon Platinum 8260 at 2.4 GHz; MPC there used SNOPT."""


@dataclass(frozen=True)
class Budget:
    """Caps of one run: ``steps`` (None: ``params.max_steps``) and ``wall`` (s, None: none)."""

    steps: int | None = None
    wall: float | None = None


@dataclass(frozen=True)
class PaperConfig:
    """What ``falsify paper`` runs.

    Attributes
    ----------
    scenarios : tuple of str
        Built-in scenario names.
    methods : tuple of str
        ``Method.key`` values.
    budgets : mapping of (scenario, method key) to Budget
        Missing pairs use ``default_budget``; a pair mapped to None is skipped.
    default_budget : Budget
    deadlock_window : int
        Steps of mean speed below ``u_min`` that make a run deadlocked (and stop it).
    name : str
        ``"quick"``, ``"full"`` or ``"custom"``, recorded in the results.
    reading_set : str or None
        A named set of readings of the paper (``reference.readings``); None: the default set.
    reading_overrides : mapping
        Single readings on top of it (name -> value).
    """

    scenarios: tuple[str, ...]
    methods: tuple[str, ...]
    budgets: Mapping[tuple[str, str], Budget | None] = field(default_factory=dict)
    default_budget: Budget = Budget()
    deadlock_window: int = 100
    name: str = "custom"
    reading_set: str | None = None
    reading_overrides: Mapping[str, Any] = field(default_factory=dict)

    def budget(self, scenario: str, method: str) -> Budget | None:
        return self.budgets.get((scenario, method), self.default_budget)

    def readings(self, method: Method) -> dict[str, Any]:
        """The readings ``method``'s controller runs under (those that concern it)."""
        kind = method.controller
        overrides = {k: v for k, v in self.reading_overrides.items() if applies(reading(k), kind)}
        return select(self.reading_set, overrides, kind)


def quick_config() -> PaperConfig:
    """The ``--quick`` configuration: under 10 minutes on 2 cores.

    Apartment and crossing with all four methods, narrow with the two QP
    methods only.  Step caps: QP methods 1000 steps (100 s simulated) on
    apartment and crossing and 600 on narrow; MPC 300 (T = 10) and 250
    (T = 20) steps on apartment, 150 and 100 on crossing.  Wall-time caps:
    45 s per QP run and 60 s per MPC run, so that the caps sum to 8.5
    minutes whatever the machine's load.  Deadlock window 50 steps (5 s).
    """
    budgets: dict[tuple[str, str], Budget | None] = {}
    for scenario in ("apartment", "crossing"):
        budgets[(scenario, "proposed")] = budgets[(scenario, "cbfqp")] = Budget(steps=1000, wall=40.0)
    budgets[("apartment", "mpc10")] = Budget(steps=300, wall=72.0)
    budgets[("apartment", "mpc20")] = Budget(steps=250, wall=72.0)
    budgets[("crossing", "mpc10")] = Budget(steps=150, wall=72.0)
    budgets[("crossing", "mpc20")] = Budget(steps=100, wall=72.0)
    budgets[("narrow", "mpc10")] = None
    budgets[("narrow", "mpc20")] = None
    return PaperConfig(
        scenarios=("apartment", "crossing", "narrow"),
        methods=tuple(m.key for m in METHODS),
        budgets=budgets,
        default_budget=Budget(steps=600, wall=40.0),
        deadlock_window=50,
        name="quick",
    )


def full_config() -> PaperConfig:
    """The default configuration: every scenario and method to ``params.max_steps``,
    except MPC, capped at 600 steps and 30 minutes of wall time per run."""
    budgets = {(s, m): Budget(steps=600, wall=1800.0) for s in reference.PAPER_SCENARIOS for m in ("mpc10", "mpc20")}
    return PaperConfig(
        scenarios=reference.PAPER_SCENARIOS,
        methods=tuple(m.key for m in METHODS),
        budgets=budgets,
        default_budget=Budget(),
        deadlock_window=100,
        name="full",
    )


@dataclass(frozen=True)
class RunResult:
    """One scenario x method run (one row of the comparison).

    Attributes
    ----------
    scenario, method, label : str
    outcome : Outcome
    steps : int
        Control periods simulated.
    completion_time : float or None
        ``steps dt`` (s) for a completed run.
    agents, agents_at_goal : int
    margin_agents, margin_obstacles, margin_connectivity : float or None
        :class:`falsify.experiments.outcomes.Margins` (m).
    min_lambda2 : float or None
        Smallest algebraic connectivity of a group's proximity graph.
    s_per_agent_step, cpu_s_per_agent_step : float or None
        Mean controller wall and process-CPU time per agent and step (s).
    paper_s_per_agent_step : float or None
        Table I.
    step_cap : int or None
        The run's step cap when below ``params.max_steps``.
    wall_cap : float or None
        The run's wall-time cap (s).
    stop_reason : str
        ``""``, ``"deadlock"`` (stopped by the deadlock window), ``"wall cap"``
        or ``"step cap"``.
    solver_failures : int
        Steps whose centralized solve failed (MPC) or agent-steps whose QP
        fell back (QP methods), from ``qp.csv``.
    wall_time : float
        Wall time of the whole run (s), controller construction included.
    readings : str
        The selected readings of the paper (``literal``, ``name=value, ...``;
        empty: the default set).
    note : str
        Why a run is unavailable or errored.
    trace : Trace or None
        In memory only.
    """

    scenario: str
    method: str
    label: str
    outcome: Outcome
    steps: int = 0
    completion_time: float | None = None
    agents: int = 0
    agents_at_goal: int = 0
    margin_agents: float | None = None
    margin_obstacles: float | None = None
    margin_connectivity: float | None = None
    min_lambda2: float | None = None
    s_per_agent_step: float | None = None
    cpu_s_per_agent_step: float | None = None
    paper_s_per_agent_step: float | None = None
    step_cap: int | None = None
    wall_cap: float | None = None
    stop_reason: str = ""
    solver_failures: int = 0
    wall_time: float = 0.0
    readings: str = ""
    note: str = ""
    trace: reference.Trace | None = field(default=None, repr=False, compare=False)

    def to_json(self) -> dict[str, Any]:
        """The JSON/CSV record (no trace); floats are rounded to 6 significant digits."""
        out: dict[str, Any] = {}
        for name in RESULT_COLUMNS:
            value = getattr(self, name)
            if isinstance(value, Outcome):
                value = value.value
            elif isinstance(value, float):
                value = json_finite(value)
                value = None if value is None else float(f"{value:.6g}")
            out[name] = value
        return out


RESULT_COLUMNS = (
    "scenario", "method", "label", "outcome", "steps", "completion_time", "agents", "agents_at_goal",
    "margin_agents", "margin_obstacles", "margin_connectivity", "min_lambda2", "s_per_agent_step",
    "cpu_s_per_agent_step", "paper_s_per_agent_step", "step_cap", "wall_cap", "stop_reason",
    "solver_failures", "wall_time", "note", "readings",
)
"""Columns of ``paper.csv`` and of each record of ``paper.json``."""


def method_availability(method: Method) -> str:
    """Empty when ``method`` can run here, else why not (for the report)."""
    if method.controller not in reference.controller_names():
        known = ", ".join(reference.controller_names())
        return f"controller {method.controller!r} is not registered (registered: {known})"
    if method.solver is not None and method.solver not in reference.solver_names():
        known = ", ".join(reference.solver_names()) or "none"
        return f"QP solver {method.solver!r} is not registered (registered: {known})"
    return ""


class _Supervised:
    """Wraps a controller: process-CPU time per step, wall cap and deadlock stop.

    Once it decides to stop (at step ``stopped_at``), it returns zero input
    with every agent's goal set to its current position, so that the
    simulator ends the run at once; :func:`_truncate` then removes that step.
    """

    def __init__(self, inner: reference.Controller, scenario: reference.Scenario, *, wall: float | None,
                 window: int) -> None:
        self.inner = inner
        self.scenario = scenario
        self.wall = wall
        self.window = window
        self.cpu: list[float] = []
        self.started = time.perf_counter()
        self.stopped_at: int | None = None
        self.stop_reason = ""
        self._stalled = 0
        self._goals = scenario.goals.copy()

    def _should_stop(self, state: reference.State) -> str:
        if state.step == 0:
            return ""
        arrived = at_goal(state.poses, self._goals, self.scenario.params.goal_tolerance)
        slow = float(mean_speed(state.controls)) < self.scenario.params.u_min
        self._stalled = self._stalled + 1 if slow and not arrived.all() else 0
        if self._stalled >= self.window:
            return "deadlock"
        if self.wall is not None and time.perf_counter() - self.started > self.wall:
            return "wall cap"
        return ""

    def step(self, state: reference.State) -> reference.Decision:
        if self.stopped_at is None:
            reason = self._should_stop(state)
            if reason:
                self.stopped_at, self.stop_reason = state.step, reason
        if self.stopped_at is not None:
            return reference.Decision(controls=np.zeros((self.scenario.n_agents, 2)), goals=state.poses[:, :2].copy())
        began = time.process_time()
        decision = self.inner.step(state)
        self.cpu.append(time.process_time() - began)
        if decision.goals is not None:
            self._goals = np.asarray(decision.goals, dtype=float).copy()
        return decision


def _truncate(trace: reference.Trace, k: int, controller: str, solver: str | None) -> reference.Trace:
    """``trace`` cut to its first ``k`` control periods (summary recomputed)."""
    goals = trace.goals[: k + 1].copy()
    goals[k] = goals[k - 1]
    qp = trace.qp
    if qp is not None:
        qp = qp[qp["step"] < k].reset_index(drop=True)
    cut = reference.Trace(
        scenario=trace.scenario,
        t=trace.t[: k + 1],
        poses=trace.poses[: k + 1],
        controls=trace.controls[:k],
        goals=goals,
        edges=None if trace.edges is None else trace.edges[:k],
        qp=qp,
        events=None if trace.events is None else tuple(e for e in trace.events if e.get("step", 0) < k),
        columns={name: values[: k + 1] for name, values in trace.columns.items()},
        step_times=None if trace.step_times is None else trace.step_times[:k],
    )
    summary = reference.summarize(cut, controller=controller, solver=solver, seed=0)
    return replace(cut, summary=summary)


def _solver_failures(trace: reference.Trace, method: Method) -> int:
    qp = trace.qp
    if qp is None or "fallback" not in qp:
        return 0
    if method.is_mpc:
        return int(qp.loc[qp["fallback"] == 1, "step"].nunique())
    return int((qp["fallback"] == 1).sum())


def _describe(exc: BaseException) -> str:
    """``Type: message (at file.py:line)`` of the innermost frame."""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (at {os.path.basename(frames[-1].filename)}:{frames[-1].lineno})" if frames else ""
    message = str(exc).strip()
    return f"{type(exc).__name__}{': ' + message if message else ''}{where}"


def run_one(
    scenario: reference.Scenario,
    method: Method,
    budget: Budget,
    *,
    window: int,
    progress: Callable[[int, int], None] | None = None,
    readings: Mapping[str, Any] | None = None,
) -> RunResult:
    """Run ``method`` on ``scenario`` within ``budget`` and measure it.

    ``readings`` (resolved for the method's controller, ``reference.reading_apply.select``)
    are applied to the scenario and the controller options.  Never raises
    for a controller's fault: unavailable methods and controllers that raise
    are returned as ``unavailable`` / ``error`` rows.
    """
    readings = dict(readings or {})
    base = dict(scenario=scenario.name, method=method.key, label=method.label,
                paper_s_per_agent_step=TABLE_I.get((scenario.name, method.key)), agents=scenario.n_agents,
                readings=selection_label(readings, method.controller))
    max_steps = scenario.params.max_steps
    steps = max_steps if budget.steps is None else min(budget.steps, max_steps)
    caps = dict(step_cap=steps if steps < max_steps else None, wall_cap=budget.wall)
    missing = method_availability(method)
    if missing:
        return RunResult(outcome=Outcome.UNAVAILABLE, note=missing, **base, **caps)
    began = time.perf_counter()
    try:
        prepared = prepare(scenario, method.controller, readings, method.options)
        scenario = prepared.scenario
        inner = reference.make_controller(method.controller, scenario, solver=method.solver, **prepared.options)
        supervised = _Supervised(inner, scenario, wall=budget.wall, window=window)
        trace = reference.simulate(scenario, supervised, steps=steps, controller_name=method.controller,
                                   solver=method.solver, progress=progress)
    except Exception as exc:  # a controller under test that raises is a finding, not a crash
        return RunResult(outcome=Outcome.ERROR, note=_describe(exc), wall_time=time.perf_counter() - began, **base, **caps)
    stop_reason = supervised.stop_reason
    if supervised.stopped_at is not None:
        trace = _truncate(trace, supervised.stopped_at, method.controller, method.solver)
    found: Margins = margins(trace)
    arrived = at_goal(trace.poses[-1], trace.goals[-1], scenario.params.goal_tolerance)
    hit_step_cap = trace.n_steps >= steps and steps < max_steps and not arrived.all()
    if hit_step_cap and not stop_reason:
        stop_reason = "step cap"
    capped = stop_reason in ("wall cap", "step cap")
    outcome = classify(trace, found, window=window, capped=capped)
    n_agent_steps = max(trace.n_steps * scenario.n_agents, 1)
    wall = float(np.sum(trace.step_times)) / n_agent_steps if trace.step_times is not None and trace.n_steps else None
    cpu = float(np.sum(supervised.cpu[: trace.n_steps])) / n_agent_steps if supervised.cpu else None
    return RunResult(
        outcome=outcome,
        steps=trace.n_steps,
        completion_time=round(trace.n_steps * scenario.params.dt, 10) if outcome is Outcome.COMPLETED else None,
        agents_at_goal=int(arrived.sum()),
        margin_agents=found.agents,
        margin_obstacles=found.obstacles,
        margin_connectivity=found.connectivity,
        min_lambda2=trace.summary.get("min_lambda2"),
        s_per_agent_step=wall,
        cpu_s_per_agent_step=cpu,
        stop_reason=stop_reason,
        solver_failures=_solver_failures(trace, method),
        wall_time=time.perf_counter() - began,
        trace=trace,
        **base,
        **caps,
    )


def run_paper(
    config: PaperConfig,
    *,
    on_start: Callable[[str, Method, Budget], Callable[[int, int], None] | None] | None = None,
    on_done: Callable[[RunResult], None] | None = None,
) -> tuple[RunResult, ...]:
    """Every (scenario, method) run of ``config``, in order.

    Parameters
    ----------
    config : PaperConfig
    on_start : callable(scenario, method, budget) -> progress callback, optional
    on_done : callable(RunResult), optional
    """
    by_key = {m.key: m for m in METHODS}
    results = []
    for name in config.scenarios:
        scenario = reference.builtin_scenario(name)
        for key in config.methods:
            method = by_key[key]
            budget = config.budget(name, key)
            if budget is None:
                continue
            progress = on_start(name, method, budget) if on_start else None
            result = run_one(scenario, method, budget, window=config.deadlock_window, progress=progress,
                             readings=config.readings(method))
            results.append(result)
            if on_done:
                on_done(result)
    return tuple(results)
