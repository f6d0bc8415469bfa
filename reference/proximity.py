"""Who is within a radius of whom: the one rule of the suite.

Sec. II: ``(i, j)`` is an edge of G(t) when ``||p_i - p_j|| <= R_s``.  Every
"within a radius" test of the reference (neighbour sets, the maintained
graph's proximity graph and joins, metrics, reports) is this one rule:
the distance is ``numpy.linalg.norm`` of the coordinate difference in
float64 (the square root of the sum of squares), compared with ``<=``.
Comparing squared distances with the squared radius is *not* the same rule
in floating point (at ``||d|| = 1.7`` exactly, ``2.89 > fl(1.7)**2``), which is
why candidates from the k-d tree are searched with a slightly larger radius
and then decided by the rule.  The ``properties`` package implements the
same rule with its own code, and a test compares the two.
"""

from __future__ import annotations

import functools

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["distance", "candidate_pairs", "pairs_within"]

# k-d tree candidates are searched this much (relative) beyond the radius, so
# that no pair the rule accepts is lost to the tree's own arithmetic
_SEARCH_SLACK = 1e-6

# below this many points every pair is a candidate: cheaper than building a tree
_ALL_PAIRS_UP_TO = 48


def distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``||a - b||`` along the last axis (m): the distance of the rule."""
    return np.linalg.norm(np.asarray(a, dtype=float) - np.asarray(b, dtype=float), axis=-1)


def candidate_pairs(points: np.ndarray, radius: float) -> np.ndarray:
    """Pairs (i < j) that may be within ``radius``: a superset of the rule's pairs
    (a k-d tree's, or every pair of a few points).

    Parameters
    ----------
    points : ndarray, shape (N, 2) or (N, 3)
    radius : float
        m.

    Returns
    -------
    ndarray of int, shape (E, 2), sorted
    """
    p = np.asarray(points, dtype=float)[:, :2]
    if len(p) < 2:
        return np.empty((0, 2), dtype=int)
    if len(p) <= _ALL_PAIRS_UP_TO:
        return _all_pairs(len(p))
    pairs = cKDTree(p).query_pairs(radius * (1 + _SEARCH_SLACK) + 1e-12, output_type="ndarray")
    pairs = np.sort(np.asarray(pairs, dtype=int).reshape(-1, 2), axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


@functools.lru_cache(maxsize=None)
def _all_pairs(n: int) -> np.ndarray:
    """Every pair (i < j) of n points, sorted (read-only)."""
    pairs = np.column_stack(np.triu_indices(n, 1)).astype(int).reshape(-1, 2)
    pairs.setflags(write=False)
    return pairs


def pairs_within(points: np.ndarray, radius: float, *, slack: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Pairs (i < j) with ``||p_i - p_j|| <= radius + slack`` and their distances.

    ``slack`` widens the search (for callers that decide near-ties themselves,
    ``reference.decisions``); the returned distances let them apply the rule.

    Returns
    -------
    pairs : ndarray of int, shape (E, 2), sorted
    dist : ndarray, shape (E,)
    """
    p = np.asarray(points, dtype=float)[:, :2]
    pairs = candidate_pairs(p, radius + slack)
    dist = distance(p[pairs[:, 0]], p[pairs[:, 1]]) if len(pairs) else np.empty(0)
    keep = dist <= radius + slack
    return pairs[keep], dist[keep]
