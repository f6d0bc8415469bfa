"""The closed loop: a scenario and a controller in, a trace out.

At each sampling instant t_k = k dt the controller sees all poses and the
last applied controls, returns controls, which are clipped to the input
bounds (3j) and held over [t_k, t_k + dt) along the exact unicycle arc.
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np
import pandas as pd

from .controller import Controller, Decision, State
from .dynamics import clip_controls, integrate
from .errors import ControllerError
from .events import event_json
from .json_numbers import json_finite
from .metrics import agents_at_goal, min_agent_distance, min_obstacle_distance, proximity_lambda2
from .scenario import Scenario
from .trace import Trace

__all__ = ["simulate", "summarize"]


def _checked_decision(decision: Any, step: int, n: int) -> Decision:
    if not isinstance(decision, Decision):
        raise ControllerError(f"step {step}: controller returned {type(decision).__name__}, expected a Decision")
    controls = np.asarray(decision.controls, dtype=float)
    if controls.shape != (n, 2):
        raise ControllerError(f"step {step}: controls have shape {controls.shape}, expected ({n}, 2)")
    bad = np.flatnonzero(~np.isfinite(controls).all(axis=1))
    if bad.size:
        raise ControllerError(f"step {step}: agent {bad[0]}: control {controls[bad[0]].tolist()} is not finite")
    if decision.goals is not None and np.shape(decision.goals) != (n, 2):
        raise ControllerError(f"step {step}: goals have shape {np.shape(decision.goals)}, expected ({n}, 2)")
    return decision


def simulate(
    scenario: Scenario,
    controller: Controller,
    *,
    steps: int | None = None,
    seed: int = 0,
    controller_name: str = "",
    solver: str | None = None,
    stop_at_goal: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> Trace:
    """Run ``controller`` on ``scenario`` in closed loop.

    Parameters
    ----------
    scenario : Scenario
    controller : Controller
        Built for ``scenario``; its ``step`` is called once per period.
    steps : int, optional
        Number of periods K (default ``params.max_steps``).
    seed : int
        Recorded in the summary; the loop itself is deterministic.
    controller_name, solver : str
        Recorded in the summary.
    stop_at_goal : bool
        End early once every agent is within ``goal_tolerance`` of its goal.
    progress : callable(done, total), optional

    Returns
    -------
    Trace

    Raises
    ------
    ControllerError
        When the controller returns something that is not a valid decision
        (wrong shape, NaN or infinite controls).
    """
    p = scenario.params
    total = p.max_steps if steps is None else int(steps)
    if total < 1:
        raise ControllerError(f"steps: expected a positive number of steps, got {total}")
    n = scenario.n_agents
    poses = [scenario.starts.copy()]
    goals = [scenario.goals.copy()]
    controls: list[np.ndarray] = []
    edges: list[np.ndarray | None] = []
    qp_rows: list[dict[str, Any]] = []
    events: list[dict[str, Any]] = []
    decisions: list[dict[str, Any]] = []
    columns: dict[str, list[np.ndarray]] = {}
    step_times: list[float] = []
    last = np.zeros((n, 2))
    for k in range(total):
        state = State(step=k, t=k * p.dt, poses=poses[-1].copy(), controls=last.copy())
        began = time.perf_counter()
        decision = _checked_decision(controller.step(state), k, n)
        step_times.append(time.perf_counter() - began)
        last = clip_controls(decision.controls, p.v_max, p.omega_max)
        controls.append(last)
        current_goals = goals[-1] if decision.goals is None else np.asarray(decision.goals, dtype=float)
        goals[-1] = current_goals.copy()
        edges.append(None if decision.maintained_edges is None else np.asarray(decision.maintained_edges, dtype=int).reshape(-1, 2))
        records = decision.qp
        if records is None and decision.qp_status is not None:
            records = tuple({"agent": a, "status": s} for a, s in enumerate(decision.qp_status))
        for record in records or ():
            qp_rows.append({"step": k, **record})
        for event in decision.events:
            events.append({"step": k, **event_json(event)})
        for record in decision.decisions:
            decisions.append({"step": k, **(record.to_json() if hasattr(record, "to_json") else dict(record))})
        extra = dict(decision.columns)
        if decision.leaders is not None:
            extra["leader"] = np.asarray(decision.leaders)
        for name, values in extra.items():
            columns.setdefault(name, [np.full(n, np.nan)] * k).append(np.asarray(values, dtype=float))
        for name, values in columns.items():
            if len(values) < k + 1:
                values.append(np.full(n, np.nan))
        poses.append(integrate(poses[-1], last, p.dt))
        goals.append(current_goals.copy())
        if progress is not None:
            progress(k + 1, total)
        if stop_at_goal and np.all(np.linalg.norm(poses[-1][:, :2] - current_goals, axis=1) <= p.goal_tolerance):
            break
    k1 = len(poses)
    for values in columns.values():
        values.append(np.full(n, np.nan))
    recorded_edges = None
    if any(e is not None for e in edges):
        recorded_edges = tuple(np.empty((0, 2), dtype=int) if e is None else e for e in edges)
    trace = Trace(
        scenario=scenario,
        t=np.round(np.arange(k1) * p.dt, 9),  # whole nanoseconds: 11.1 s, not 11.100000000000001
        poses=np.stack(poses),
        controls=np.stack(controls),
        goals=np.stack(goals),
        edges=recorded_edges,
        qp=pd.DataFrame(qp_rows) if qp_rows else None,
        events=tuple(events),
        decisions=tuple(decisions),
        columns={name: np.stack(values) for name, values in columns.items()},
        step_times=np.asarray(step_times),
    )
    summary = summarize(trace, controller=controller_name, solver=solver, seed=seed)
    return Trace(**{**trace.__dict__, "summary": summary})


def summarize(trace: Trace, *, controller: str, solver: str | None, seed: int) -> dict[str, Any]:
    """The headline figures of ``summary.json`` (docs/trace-format.md), at the samples.

    Distances are in m; infinities (no pair, no obstacle) are written as null.
    """
    s = trace.scenario
    lam = proximity_lambda2(s, trace.poses)
    finite = lam[np.isfinite(lam)]
    elapsed = float(np.sum(trace.step_times)) if trace.step_times is not None else float("nan")
    agent_steps = max(trace.n_agents * trace.n_steps, 1)
    return {
        "scenario": s.name,
        "controller": controller,
        "solver": solver,
        "seed": seed,
        "steps": trace.n_steps,
        "duration_s": round(trace.n_steps * s.params.dt, 10),
        "agents": trace.n_agents,
        "agents_at_goal": agents_at_goal(trace.poses, trace.goals, s.params.goal_tolerance),
        "min_agent_distance": json_finite(min_agent_distance(trace.poses)),
        "min_obstacle_distance": json_finite(min_obstacle_distance(s, trace.poses)),
        "min_lambda2": float(finite.min()) if finite.size else None,
        "ms_per_agent_step": json_finite(1000.0 * elapsed / agent_steps),
    }
