"""Small helpers that read a trace the same way for every property."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .arcs import arc_positions
from .graphs import SEARCH_SLACK, within
from .options import Options

__all__ = ["periods", "arc_ends", "goal_tolerance", "period_speeds", "pairs_within", "group_of"]


def periods(trace) -> np.ndarray:
    """Lengths t_{k+1} - t_k (s) of the K periods, shape (K,)."""
    return np.diff(np.asarray(trace.t, dtype=float))


def arc_ends(trace) -> np.ndarray:
    """Where each held-input arc ends: the pose at t_{k+1}^- predicted from
    the pose at t_k and the control on row k; positions, shape (K, N, 2)."""
    w = periods(trace)
    return arc_positions(trace.poses[:-1], trace.controls, w[:, None])


def goal_tolerance(trace, options: Options) -> float:
    """The goal tolerance in m (the option, else ``params.goal_tolerance``)."""
    return float(options.goal_tolerance if options.goal_tolerance is not None else trace.scenario.params.goal_tolerance)


def period_speeds(trace, source: str) -> np.ndarray:
    """Speed |p_i'| of each agent over each period (m/s), shape (K, N).

    ``controls``: |v| of the held control (exact along the arc);
    ``poses``: the chord ||p_{k+1} - p_k|| / (t_{k+1} - t_k);
    ``min``: the smaller of the two.
    """
    by_control = np.abs(trace.controls[..., 0])
    if source == "controls":
        return by_control
    w = periods(trace)
    chord = np.linalg.norm(np.diff(trace.poses[..., :2], axis=0), axis=-1) / w[:, None]
    return chord if source == "poses" else np.minimum(chord, by_control)


def pairs_within(points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All pairs of agents within ``radius`` at the same step, over all steps.

    One k-d tree over (x, y, k S) with S larger than the radius and the
    spread of the positions, so that points of different steps are never
    within the radius (differences in z are exact: k S is the same float).

    Parameters
    ----------
    points : ndarray, shape (K, N, 2)

    Returns
    -------
    step, i, j : ndarray of int, shape (P,) with i < j
    """
    k1, n = points.shape[:2]
    if n < 2 or k1 == 0:
        empty = np.empty(0, dtype=int)
        return empty, empty, empty
    flat = points.reshape(-1, 2)
    spread = float(np.ptp(flat, axis=0).max()) if len(flat) else 0.0
    scale = 2.0 * (spread + radius) + 1.0
    z = np.repeat(np.arange(k1, dtype=float) * scale, n)
    tree = cKDTree(np.column_stack((flat, z)))
    # the tree's own arithmetic is not the rule: search a little wider, then decide by the rule
    pairs = tree.query_pairs(radius * (1 + SEARCH_SLACK) + 1e-12, output_type="ndarray")
    if len(pairs) == 0:
        empty = np.empty(0, dtype=int)
        return empty, empty, empty
    a, b = np.minimum(pairs[:, 0], pairs[:, 1]), np.maximum(pairs[:, 0], pairs[:, 1])
    keep = within(flat[a], flat[b], radius)
    a, b = a[keep], b[keep]
    return a // n, a % n, b % n


def group_of(trace) -> np.ndarray:
    """Group index of each agent, shape (N,)."""
    return np.asarray(trace.scenario.groups, dtype=int)
