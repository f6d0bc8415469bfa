"""Sample-time quantities of a trace: the one place they are computed outside ``properties``.

Every figure here is read at the samples t_k, k = 0..K, of a trace whose
poses have shape (K + 1, N, 3) (x, y in m, theta in rad).  The simulator's
``summary.json`` (:func:`reference.summarize`), the reports' time series
(``reports.series``) and the outcome of a run (``falsify.experiments.outcomes``) all take
them from this module:

* the smallest inter-agent distance per sample, compared with
  ``2 d_m`` (Problem 1.1; ``Params.agent_clearance``);
* the smallest agent-obstacle distance per sample, compared with ``d_m``
  (Problem 1.1; ``Params.obstacle_clearance``);
* lambda2 of each group's proximity graph, edges ``||p_i - p_j|| <= R_s``
  (Sec. II, Problem 1.2; the rule of :mod:`reference.proximity`);
* the team's mean speed ``(1/N) sum_i |v_i|`` per period, the quantity
  Algorithm 1 compares with ``u_min`` (and Appendix I's deadlock speaks of);
* who is within the goal tolerance of the goal in force (Problem 1.3).

The rigorous verdicts (between samples, certified margins, witnesses) are
the job of the ``properties`` package, which computes the same quantities
with its own code -- the independent oracle; a test compares the two.
"""

from __future__ import annotations

import numpy as np

from .obstacles import distances
from .scenario import Scenario

__all__ = [
    "sample_agent_distances", "sample_obstacle_distances", "min_agent_distance", "min_obstacle_distance",
    "pair_distances", "proximity_adjacency", "laplacian_lambda2", "proximity_lambda2", "mean_speed",
    "trailing_count", "at_goal", "agents_at_goal",
]


def sample_agent_distances(poses: np.ndarray) -> np.ndarray:
    """Smallest inter-agent distance ``min_{i<j} ||p_i - p_j||`` at each sample (m).

    Parameters
    ----------
    poses : ndarray, shape (K + 1, N, 2) or (K + 1, N, 3)

    Returns
    -------
    ndarray, shape (K + 1,)
        +inf at every sample when N < 2 (no pair).  Problem 1.1 asks for
        at least ``Params.agent_clearance`` = 2 d_m.
    """
    from scipy.spatial import cKDTree  # here, not at import: `falsify paper --help` reads falsify.experiments.outcomes

    positions = np.asarray(poses, dtype=float)[..., :2]
    out = np.full(positions.shape[0], np.inf)
    if positions.shape[1] < 2:
        return out
    for k, frame in enumerate(positions):
        d, _ = cKDTree(frame).query(frame, k=2)
        out[k] = d[:, 1].min()
    return out


def sample_obstacle_distances(scenario: Scenario, poses: np.ndarray) -> np.ndarray:
    """Smallest agent-obstacle distance ``min_{i,l} dist(p_i, O_l)`` at each sample (m).

    Parameters
    ----------
    scenario : Scenario
        Its obstacles O_l (distance 0 inside one).
    poses : ndarray, shape (K + 1, N, 2) or (K + 1, N, 3)

    Returns
    -------
    ndarray, shape (K + 1,)
        +inf at every sample without obstacles.  Problem 1.1 asks for at
        least ``Params.obstacle_clearance`` = d_m.
    """
    positions = np.asarray(poses, dtype=float)[..., :2]
    k1, n = positions.shape[:2]
    if not scenario.obstacles:
        return np.full(k1, np.inf)
    flat = positions.reshape(-1, 2)
    return np.min([distances(o, flat) for o in scenario.obstacles], axis=0).reshape(k1, n).min(axis=1)


def min_agent_distance(poses: np.ndarray) -> float:
    """Smallest distance (m) between two agents over all samples (+inf for one agent).

    Parameters
    ----------
    poses : ndarray, shape (K + 1, N, 3)
    """
    return float(sample_agent_distances(poses).min())


def min_obstacle_distance(scenario: Scenario, poses: np.ndarray) -> float:
    """Smallest distance (m) from an agent to an obstacle over all samples (+inf without obstacles).

    Parameters
    ----------
    scenario : Scenario
    poses : ndarray, shape (K + 1, N, 3)
    """
    return float(sample_obstacle_distances(scenario, poses).min())


def pair_distances(positions: np.ndarray) -> np.ndarray:
    """All pairwise distances ``||p_i - p_j||`` (m), the distance of :mod:`reference.proximity`.

    Parameters
    ----------
    positions : ndarray, shape (..., n, 2)

    Returns
    -------
    ndarray, shape (..., n, n)
    """
    p = np.asarray(positions, dtype=float)
    return np.linalg.norm(p[..., :, None, :] - p[..., None, :, :], axis=-1)


def proximity_adjacency(distance: np.ndarray, radius: float) -> np.ndarray:
    """Adjacency of the proximity graph, edge when ``||p_i - p_j|| <= R_s`` (Sec. II).

    Parameters
    ----------
    distance : ndarray, shape (..., n, n)
        :func:`pair_distances` (m).
    radius : float
        R_s (m).

    Returns
    -------
    ndarray of float (0 or 1), shape (..., n, n), zero diagonal
    """
    adjacency = (distance <= radius).astype(float)
    idx = np.arange(adjacency.shape[-1])
    adjacency[..., idx, idx] = 0.0
    return adjacency


def laplacian_lambda2(adjacency: np.ndarray) -> np.ndarray:
    """lambda2, the algebraic connectivity: second smallest eigenvalue of L = D - A (Problem 1.2).

    Parameters
    ----------
    adjacency : ndarray, shape (M, n, n), n >= 2
        Symmetric 0/1 adjacency matrices with zero diagonals.

    Returns
    -------
    ndarray, shape (M,)
        0 (up to rounding) for a disconnected graph.
    """
    degree = adjacency.sum(axis=-1)
    laplacian = -adjacency
    idx = np.arange(adjacency.shape[-1])
    laplacian[:, idx, idx] = degree
    return np.linalg.eigvalsh(laplacian)[:, 1]


def proximity_lambda2(scenario: Scenario, poses: np.ndarray, max_group: int | None = 400,
                      steps: np.ndarray | None = None) -> np.ndarray:
    """lambda2 of each group's proximity graph (edges within R_s) at each sample.

    Parameters
    ----------
    scenario : Scenario
        Groups and R_s (``params.sensing_radius``).
    poses : ndarray, shape (K + 1, N, 3)
    max_group : int or None
        Groups larger than this are skipped (NaN): their dense
        eigendecomposition would be too costly; None: no limit.
    steps : ndarray of int, shape (M,), optional
        The samples to compute at (default: all K + 1).

    Returns
    -------
    ndarray, shape (M, G)
        Algebraic connectivity per sample and group, columns in the order of
        ``scenario.group_ids`` (0 for a disconnected graph, +inf for a group
        of one agent, NaN for a skipped group).
    """
    radius = scenario.params.sensing_radius
    positions = np.asarray(poses, dtype=float)[..., :2]
    if steps is not None:
        positions = positions[np.asarray(steps, dtype=int)]
    out = np.full((positions.shape[0], len(scenario.group_ids)), np.nan)
    for col, g in enumerate(scenario.group_ids):
        members = scenario.group_members(g)
        if len(members) == 1:
            out[:, col] = np.inf
            continue
        if max_group is not None and len(members) > max_group:
            continue
        adjacency = proximity_adjacency(pair_distances(positions[:, members]), radius)
        out[:, col] = laplacian_lambda2(adjacency)
    return out


def mean_speed(controls: np.ndarray) -> np.ndarray:
    """Mean speed ``(1/N) sum_i |v_i|`` of the held controls (m/s), Algorithm 1 and Appendix I.

    Parameters
    ----------
    controls : ndarray, shape (..., N, 2)
        ``(v, omega)`` per agent (m/s, rad/s); e.g. (K, N, 2) for a trace
        (one value per period [t_k, t_{k+1})) or (N, 2) for one step.

    Returns
    -------
    ndarray, shape (...)
    """
    return np.abs(np.asarray(controls, dtype=float)[..., 0]).mean(axis=-1)


def trailing_count(flags: np.ndarray) -> int:
    """Number of trailing True entries of ``flags`` (shape (K,)): e.g. the steps a stall has lasted."""
    flags = np.asarray(flags, dtype=bool)
    if flags.all():
        return int(flags.size)
    return int(np.argmin(flags[::-1]))


def at_goal(positions: np.ndarray, goals: np.ndarray, tolerance: float) -> np.ndarray:
    """Which agents are within ``tolerance`` (m) of their goal (Problem 1.3).

    Parameters
    ----------
    positions : ndarray, shape (N, 2) or (N, 3)
    goals : ndarray, shape (N, 2)
        The goals in force (m).
    tolerance : float
        ``params.goal_tolerance`` (m).

    Returns
    -------
    ndarray of bool, shape (N,)
    """
    return np.linalg.norm(np.asarray(positions, dtype=float)[:, :2] - goals, axis=1) <= tolerance


def agents_at_goal(poses: np.ndarray, goals: np.ndarray, tolerance: float) -> int:
    """Number of agents within ``tolerance`` (m) of their goal at the last sample.

    Parameters
    ----------
    poses : ndarray, shape (K + 1, N, 3)
    goals : ndarray, shape (K + 1, N, 2)
        The goals in force at each sample.
    """
    return int(np.sum(at_goal(poses[-1], goals[-1], tolerance)))
