"""Time series of a trace for the plots: distances to the safety bounds,
lambda2 per group, mean speed per group.

These are the quick sample-time curves a person reads next to the stored
verdicts; the verdicts themselves (certified, between samples) come from
``summary.json`` and are only *marked* on these curves, never recomputed.
The sample-time quantities (distances, lambda2, mean speed, the bounds
2 d_m and d_m) come from :mod:`reference.metrics` and ``reference.Params``;
only the maintained graph of ``edges.csv`` is assembled here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import reference
from reference.metrics import (laplacian_lambda2, mean_speed, pair_distances, proximity_adjacency,
                               sample_agent_distances, sample_obstacle_distances)
from reference.proximity import pairs_within

__all__ = ["TraceSeries", "trace_series", "pose_at", "proximity_edges", "MAX_LAMBDA2_ENTRIES"]

# lambda2 is computed at every sample unless the Laplacians of a group would
# hold more entries than this in total; then at evenly spaced samples (and the
# marked ones). Enough for a plot, bounded in memory and time.
MAX_LAMBDA2_ENTRIES = 4_000_000


@dataclass(frozen=True, eq=False)
class TraceSeries:
    """Sample-time curves of one trace (K control periods, N agents, G groups).

    Attributes
    ----------
    t : ndarray, shape (K + 1,)
        Sampling instants (s).
    min_agent_distance : ndarray (K + 1,) or None
        Smallest inter-agent distance at each sample (m); None for one agent.
    min_obstacle_distance : ndarray (K + 1,) or None
        Smallest agent-obstacle distance at each sample (m); None without obstacles.
    agent_bound, obstacle_bound : float
        The safety bounds 2 d_m and d_m (m), Problem 1.1.
    groups : tuple of int
        Group ids with at least two agents (those lambda2 is defined for).
    lambda2_steps : ndarray (M,) of int
        Samples at which lambda2 was computed.
    lambda2_proximity : ndarray (M, G)
        lambda2 of each group's proximity graph (edges <= R_s).
    lambda2_maintained : ndarray (M, G) or None
        lambda2 of each group's maintained graph (``edges.csv``, edges longer
        than R_s left out), at the steps < K; None when not recorded.
    speed_groups : tuple of int
        Every group id.
    mean_speed : ndarray (K, G')
        Mean |v| of each group's held controls over [t_k, t_{k+1}) (m/s),
        the quantity Algorithm 1 compares with u_min.
    u_min : float
        Algorithm 1's mean-speed threshold (m/s).
    """

    t: np.ndarray
    min_agent_distance: np.ndarray | None
    min_obstacle_distance: np.ndarray | None
    agent_bound: float
    obstacle_bound: float
    groups: tuple[int, ...]
    lambda2_steps: np.ndarray
    lambda2_proximity: np.ndarray
    lambda2_maintained: np.ndarray | None
    speed_groups: tuple[int, ...]
    mean_speed: np.ndarray
    u_min: float


def pose_at(trace: reference.Trace, step: int | None, t: float | None) -> np.ndarray:
    """Poses (N, 3) at time ``t`` (on the held-input arc of period ``step``) or at sample ``step``."""
    k = 0 if step is None else int(min(max(step, 0), trace.poses.shape[0] - 1))
    if t is None or k >= trace.n_steps:
        return trace.poses[k]
    tau = float(t) - float(trace.t[k])
    if tau <= 0 or tau >= float(trace.t[k + 1] - trace.t[k]):
        return trace.poses[k]
    return reference.arc(trace.poses[k], trace.controls[k], tau)


def proximity_edges(scenario: reference.Scenario, positions: np.ndarray) -> np.ndarray:
    """Same-group pairs within R_s (the rule of ``reference.proximity``), shape (E, 2), i < j."""
    pairs, _ = pairs_within(positions, scenario.params.sensing_radius)
    groups = scenario.groups
    return pairs[groups[pairs[:, 0]] == groups[pairs[:, 1]]]


def _lambda2_steps(k1: int, largest: int, extra: tuple[int, ...]) -> np.ndarray:
    budget = max(200, MAX_LAMBDA2_ENTRIES // max(largest * largest, 1))
    if k1 <= budget:
        return np.arange(k1)
    steps = np.unique(np.concatenate([np.linspace(0, k1 - 1, budget).round().astype(int),
                                      np.clip(np.asarray(extra, dtype=int), 0, k1 - 1)]))
    return steps


def trace_series(trace: reference.Trace, marked_steps: tuple[int, ...] = ()) -> TraceSeries:
    """The curves of ``trace`` (``marked_steps`` are always among the lambda2 samples).

    Parameters
    ----------
    trace : reference.Trace
    marked_steps : tuple of int
        Witness steps to include in a subsampled lambda2 curve.

    Returns
    -------
    TraceSeries
    """
    scenario = trace.scenario
    params = scenario.params
    positions = trace.poses[..., :2]
    k1, n = positions.shape[:2]
    agent_d = sample_agent_distances(positions) if n >= 2 else None
    obstacle_d = sample_obstacle_distances(scenario, positions) if scenario.obstacles else None
    groups_all = tuple(int(g) for g in scenario.group_ids)
    members = {g: scenario.group_members(g) for g in groups_all}
    groups = tuple(g for g in groups_all if len(members[g]) >= 2)
    largest = max((len(members[g]) for g in groups), default=1)
    steps = _lambda2_steps(k1, largest, marked_steps)
    radius = params.sensing_radius
    prox = np.full((len(steps), len(groups)), np.nan)
    maintained = None if trace.edges is None else np.full((len(steps), len(groups)), np.nan)
    for col, g in enumerate(groups):
        m = members[g]
        dist = pair_distances(positions[steps][:, m])
        adjacency = proximity_adjacency(dist, radius)
        idx = np.arange(len(m))
        prox[:, col] = laplacian_lambda2(adjacency)
        if maintained is not None:
            local = -np.ones(n, dtype=int)
            local[m] = idx
            adj = np.zeros_like(adjacency)
            valid = steps < trace.n_steps
            for row, k in enumerate(steps):
                if k >= trace.n_steps:
                    continue
                e = np.asarray(trace.edges[k]).reshape(-1, 2)
                a, b = local[e[:, 0]], local[e[:, 1]]
                keep = (a >= 0) & (b >= 0)
                a, b = a[keep], b[keep]
                short = dist[row, a, b] <= radius
                adj[row, a[short], b[short]] = 1.0
                adj[row, b[short], a[short]] = 1.0
            values = laplacian_lambda2(adj)
            maintained[:, col] = np.where(valid, values, np.nan)
    controls = trace.controls if trace.n_steps else np.zeros((0, n, 2))
    speeds = np.stack([mean_speed(controls[:, members[g]]) for g in groups_all], axis=1) if groups_all \
        else np.zeros((trace.n_steps, 0))
    return TraceSeries(
        t=np.asarray(trace.t, dtype=float), min_agent_distance=agent_d, min_obstacle_distance=obstacle_d,
        agent_bound=params.agent_clearance, obstacle_bound=params.obstacle_clearance, groups=groups,
        lambda2_steps=steps, lambda2_proximity=prox, lambda2_maintained=maintained, speed_groups=groups_all,
        mean_speed=speeds, u_min=params.u_min,
    )
