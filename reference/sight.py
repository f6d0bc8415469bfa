"""Line of sight and clearance along segments, for the planner's rules (A21).

A segment from an agent to a point is *in line of sight* when, sampled every
<= d_m, it keeps d_m from every obstacle -- or no less than the agent's own
distance to an obstacle it is already closer to than d_m, so that an agent
grazing a wall can still see away from it.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .obstacles import Obstacle, distances

__all__ = ["segment_samples", "segment_slack", "clearance"]


def segment_samples(origin: np.ndarray, points: np.ndarray, spacing: float) -> np.ndarray:
    """Samples of the segments origin -> points[k], excluding the origin.

    Returns
    -------
    ndarray, shape (S, K, 2)
        ``S = max(2, ceil(longest / spacing))`` samples per segment at
        fractions 1/S, ..., 1 (so at most ``spacing`` apart on the longest).
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    origin = np.asarray(origin, dtype=float)[:2]
    length = float(np.max(np.linalg.norm(points - origin, axis=1), initial=0.0))
    n = max(2, int(math.ceil(length / spacing)))
    frac = np.linspace(0.0, 1.0, n + 1)[1:]
    return origin + frac[:, None, None] * (points - origin)[None]


def segment_slack(obstacles: Sequence[Obstacle], origin: np.ndarray, points: np.ndarray,
                  obstacle_clearance: float) -> np.ndarray:
    """Least slack of each segment origin -> points[k] over its samples and the obstacles (m).

    The slack of a sample is its distance to an obstacle minus
    ``min(d_m, the origin's distance to that obstacle)``; >= 0 is in line of
    sight (module docstring).  +inf without obstacles.  Shape (K,).
    ``obstacle_clearance`` is d_m (m), ``Params.obstacle_clearance``; the
    samples are at most that far apart.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    origin = np.asarray(origin, dtype=float)[:2]
    samples = segment_samples(origin, points, obstacle_clearance)
    slack = np.full(len(points), np.inf)
    points_and_origin = np.vstack((samples.reshape(-1, 2), origin[None]))
    for obstacle in obstacles:
        d = distances(obstacle, points_and_origin)
        here = float(d[-1])
        slack = np.minimum(slack, d[:-1].reshape(samples.shape[:2]).min(axis=0) - min(obstacle_clearance, here))
    return slack


def clearance(obstacles: Sequence[Obstacle], points: np.ndarray) -> np.ndarray:
    """Distance (m) of each point to the nearest obstacle, shape (K,); +inf without obstacles."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    out = np.full(len(points), np.inf)
    for obstacle in obstacles:
        out = np.minimum(out, distances(obstacle, points))
    return out
