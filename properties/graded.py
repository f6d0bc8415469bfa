"""Graded quantities for the search robustness of the connectivity properties.

The verdict margins of connectivity are lambda2 (or minus the missing
edges): piecewise constant in the positions, they give a search nothing to
climb.  The quantities here are distances (m), continuous in the poses:

* :func:`arc_bottleneck`: the longest edge of a point set's Euclidean
  minimum spanning tree (its *bottleneck*: the group is connected within
  R_s exactly when it is <= R_s), maximised over the samples and
  ``substeps`` instants inside every period, on the held-input arcs;
* :func:`maintained_bottleneck`: the same over the edges of a recorded
  graph only (the maintained graph), where a group those edges do not
  connect at all has no finite bottleneck.
"""

from __future__ import annotations

import numpy as np

from .arcs import arc_positions
from .graphs import bottlenecks
from .tracedata import periods

__all__ = ["ROBUSTNESS_SUBSTEPS", "arc_positions_between", "arc_bottleneck", "maintained_bottleneck"]

ROBUSTNESS_SUBSTEPS = 3
"""Instants per period, equally spaced strictly inside it, where the graded
quantities are also evaluated (between samples)."""


def arc_positions_between(trace, substeps: int = ROBUSTNESS_SUBSTEPS) -> np.ndarray:
    """Positions on the held-input arcs at ``substeps`` interior instants of every period.

    Returns
    -------
    ndarray, shape (K * substeps, N, 2)
        Period k's instants ``t_k + w_k j / (substeps + 1)``, j = 1..substeps, in time order.
    """
    if trace.n_steps == 0 or substeps < 1:
        return np.empty((0, trace.n_agents, 2))
    w = periods(trace)
    frac = np.arange(1, substeps + 1) / (substeps + 1)
    poses, controls = trace.poses[:-1], trace.controls
    out = [arc_positions(poses, controls, (w * f)[:, None]) for f in frac]  # each (K, N, 2)
    return np.stack(out, axis=1).reshape(-1, trace.n_agents, 2)


def arc_bottleneck(trace, members: np.ndarray, substeps: int = ROBUSTNESS_SUBSTEPS) -> float:
    """Largest bottleneck (m) of the agents ``members`` over the samples and the arcs between them."""
    pos = trace.poses[:, members, :2]
    between = arc_positions_between(trace, substeps)[:, members]
    return float(bottlenecks(np.concatenate((pos, between))).max(initial=0.0))


def maintained_bottleneck(points: np.ndarray, edges: np.ndarray, parts: int = 1) -> float:
    """Bottleneck (m) of ``points`` (n, 2) over the graph ``edges`` (E, 2, indices into ``points``).

    The longest edge of the minimum spanning tree of the graph weighted by
    edge length; ``inf`` when the edges do not connect the points.  Found
    as Kruskal's algorithm finds the tree: the edges in order of length,
    each joining two components until one is left; the edge that joins the
    last two is the longest of the tree (every minimum spanning tree has
    that longest edge length, the minimax length of the graph).

    With ``parts`` > 1, the points fall into that many disjoint sets that no
    edge joins (the groups of a maintained graph): Kruskal's algorithm then
    stops at ``parts`` components, and the edge that leaves that many is the
    longest of every set's tree, i.e. the largest of their bottlenecks
    (``inf`` when some set is not connected).
    """
    n = len(points)
    if n <= parts:
        return 0.0
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    length = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    parent = list(range(n))

    def root(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    components = n
    ends = edges.tolist()
    for e in np.argsort(length, kind="stable").tolist():
        a, b = root(ends[e][0]), root(ends[e][1])
        if a != b:
            parent[a] = b
            components -= 1
            if components == parts:
                return float(length[e])
    return float("inf")
