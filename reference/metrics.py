"""Headline figures of a trace at its samples (``summary.json``).

These are the quick numbers a person reads first; the rigorous verdicts
(between samples, certified margins, witnesses) are the job of the
``properties`` package, which computes them with its own code.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .obstacles import distances
from .scenario import Scenario

__all__ = ["min_agent_distance", "min_obstacle_distance", "proximity_lambda2", "agents_at_goal"]


def min_agent_distance(poses: np.ndarray) -> float:
    """Smallest distance (m) between two agents over all samples.

    Parameters
    ----------
    poses : ndarray, shape (K + 1, N, 3)
    """
    if poses.shape[1] < 2:
        return float("inf")
    best = np.inf
    for frame in poses[..., :2]:
        d, _ = cKDTree(frame).query(frame, k=2)
        best = min(best, float(d[:, 1].min()))
    return best


def min_obstacle_distance(scenario: Scenario, poses: np.ndarray) -> float:
    """Smallest distance (m) from an agent to an obstacle over all samples."""
    points = poses[..., :2].reshape(-1, 2)
    return min((float(distances(o, points).min()) for o in scenario.obstacles), default=float("inf"))


def proximity_lambda2(scenario: Scenario, poses: np.ndarray, max_group: int = 400) -> np.ndarray:
    """lambda2 of each group's proximity graph (edges within R_s) at each sample.

    Returns
    -------
    ndarray, shape (K + 1, G)
        Algebraic connectivity per step and group (0 for a disconnected
        graph, +inf for a group of one agent, NaN for a group larger than
        ``max_group``, whose dense eigendecomposition would be too costly).
    """
    radius = scenario.params.sensing_radius
    out = np.full((poses.shape[0], len(scenario.group_ids)), np.nan)
    for col, g in enumerate(scenario.group_ids):
        members = scenario.group_members(g)
        if len(members) == 1:
            out[:, col] = np.inf
            continue
        if len(members) > max_group:
            continue
        p = poses[:, members, :2]
        adjacency = (np.linalg.norm(p[:, :, None] - p[:, None], axis=-1) <= radius).astype(float)
        idx = np.arange(len(members))
        adjacency[:, idx, idx] = 0.0
        laplacian = np.einsum("kij->ki", adjacency)[..., None] * np.eye(len(members)) - adjacency
        out[:, col] = np.linalg.eigvalsh(laplacian)[:, 1]
    return out


def agents_at_goal(poses: np.ndarray, goals: np.ndarray, tolerance: float) -> int:
    """Number of agents within ``tolerance`` (m) of their goal at the last sample."""
    return int(np.sum(np.linalg.norm(poses[-1, :, :2] - goals[-1], axis=1) <= tolerance))
