"""Hand-built traces for the property tests (no simulator, no controller)."""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import pandas as pd

import reference
from properties.arcs import arc_poses


def scenario(starts: Sequence[Sequence[float]], goals: Sequence[Sequence[float]] | None = None,
             groups: Sequence[int] | None = None, obstacles: Sequence[Any] = (), **params: Any) -> reference.Scenario:
    """A validated scenario; goals default to far-apart points, params override Params' defaults."""
    starts = [tuple(float(c) for c in (list(s) + [0.0])[:3]) for s in starts]
    n = len(starts)
    if goals is None:
        goals = [(10.0 + 3.0 * k, 10.0) for k in range(n)]
    groups = list(groups) if groups is not None else [0] * n
    agents = tuple(reference.Agent(s, tuple(map(float, g)), int(gr)) for s, g, gr in zip(starts, goals, groups))
    return reference.Scenario("test", reference.Params(**params), agents, tuple(obstacles))


def rollout(scen: reference.Scenario, controls: np.ndarray, *, dt: float | None = None) -> np.ndarray:
    """Poses (K+1, N, 3) from the scenario's starts under held controls (K, N, 2), exact arcs."""
    controls = np.asarray(controls, dtype=float)
    dt = scen.params.dt if dt is None else dt
    poses = [scen.starts.copy()]
    for u in controls:
        poses.append(arc_poses(poses[-1], u, dt))
    return np.stack(poses)


def trace(scen: reference.Scenario, controls: np.ndarray | None = None, *, poses: np.ndarray | None = None,
          goals: np.ndarray | None = None, dt: float | None = None, edges: Sequence[Any] | None = None,
          qp: pd.DataFrame | None = None, events: Sequence[dict] | None = None,
          columns: dict[str, np.ndarray] | None = None) -> reference.Trace:
    """A Trace from held controls (poses rolled out exactly) or from given poses."""
    dt = scen.params.dt if dt is None else dt
    if poses is None:
        poses = rollout(scen, controls, dt=dt)
    poses = np.asarray(poses, dtype=float)
    k1, n = poses.shape[:2]
    if controls is None:
        controls = np.zeros((k1 - 1, n, 2))
    if goals is None:
        goals = np.broadcast_to(scen.goals, (k1, n, 2)).copy()
    edge_arrays = None if edges is None else tuple(np.asarray(e, dtype=int).reshape(-1, 2) for e in edges)
    return reference.Trace(
        scenario=scen, t=np.arange(k1) * dt, poses=poses, controls=np.asarray(controls, dtype=float),
        goals=np.asarray(goals, dtype=float), edges=edge_arrays, qp=qp,
        events=None if events is None else tuple(events), columns=columns or {},
    )


def still(n_steps: int, n_agents: int) -> np.ndarray:
    """Zero controls, shape (K, N, 2)."""
    return np.zeros((n_steps, n_agents, 2))


def half_turn(radius: float, dt: float) -> tuple[float, float]:
    """(v, omega) that turn by pi in dt along a circle of the given radius."""
    omega = math.pi / dt
    return radius * omega, omega
