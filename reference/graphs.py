"""Small undirected-graph helpers for the maintained graph and the auction.

Graphs are given as adjacency sets (``list[frozenset[int]]`` indexed by
agent) built from an edge array of shape (E, 2).  Everything here is plain
breadth-first search and a dense Laplacian on small local graphs, so the
reference controller does not depend on a graph library (the ``properties``
package checks the same facts with its own code, docs/architecture.md).
"""

from __future__ import annotations

import functools
from collections import deque
from typing import Iterable, Sequence

import numpy as np

__all__ = [
    "normalize_edges",
    "adjacency",
    "edges_of",
    "reachable",
    "is_connected",
    "hop_neighbourhood",
    "lambda2",
    "eccentricity",
    "diameter",
]

Adjacency = Sequence[frozenset[int]]


def normalize_edges(edges: Iterable[Sequence[int]] | np.ndarray) -> np.ndarray:
    """Edges as a sorted, duplicate-free int array of rows (i, j), i < j.

    Parameters
    ----------
    edges : array-like, shape (E, 2)

    Returns
    -------
    ndarray of int, shape (E', 2)

    Raises
    ------
    ValueError
        For a self-loop.
    """
    arr = np.asarray(list(edges) if not isinstance(edges, np.ndarray) else edges, dtype=int).reshape(-1, 2)
    if (arr[:, 0] == arr[:, 1]).any():
        k = int(np.flatnonzero(arr[:, 0] == arr[:, 1])[0])
        raise ValueError(f"edge {arr[k].tolist()} is a self-loop")
    pairs = np.column_stack((arr.min(axis=1), arr.max(axis=1)))
    if not len(pairs):
        return np.empty((0, 2), dtype=int)
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    first = np.ones(len(pairs), dtype=bool)  # the rows np.unique(pairs, axis=0) keeps
    first[1:] = (pairs[1:] != pairs[:-1]).any(axis=1)
    return pairs[first]


def adjacency(n: int, edges: Iterable[Sequence[int]] | np.ndarray) -> list[frozenset[int]]:
    """Adjacency sets of the undirected graph on nodes 0..n-1."""
    nbrs: list[set[int]] = [set() for _ in range(n)]
    for i, j in normalize_edges(edges):
        nbrs[i].add(int(j))
        nbrs[j].add(int(i))
    return [frozenset(s) for s in nbrs]


def edges_of(adj: Adjacency) -> np.ndarray:
    """The edge array (i < j) of adjacency sets ``adj``."""
    rows = [(i, j) for i, nb in enumerate(adj) for j in nb if i < j]
    return normalize_edges(rows)


def reachable(
    adj: Adjacency,
    source: int,
    *,
    within: Iterable[int] | None = None,
    without_edge: tuple[int, int] | None = None,
) -> set[int]:
    """Nodes reachable from ``source`` by breadth-first search.

    Parameters
    ----------
    adj : adjacency sets
    source : int
    within : iterable of int, optional
        Only nodes of this set may be visited (the induced subgraph).
    without_edge : (int, int), optional
        An edge treated as absent.
    """
    allowed = None if within is None else set(within)
    banned = None if without_edge is None else frozenset(without_edge)
    seen = {source}
    queue = deque([source])
    while queue:
        a = queue.popleft()
        for b in adj[a]:
            if b in seen or (allowed is not None and b not in allowed):
                continue
            if banned is not None and frozenset((a, b)) == banned:
                continue
            seen.add(b)
            queue.append(b)
    return seen


def is_connected(adj: Adjacency, nodes: Iterable[int], *, without_edge: tuple[int, int] | None = None) -> bool:
    """Whether the subgraph induced by ``nodes`` is connected (True when empty)."""
    nodes = list(nodes)
    if len(nodes) <= 1:
        return True
    return len(reachable(adj, nodes[0], within=nodes, without_edge=without_edge)) == len(set(nodes))


def hop_neighbourhood(adj: Adjacency, i: int, hops: int) -> frozenset[int]:
    """Closed ``hops``-hop neighbourhood of ``i``: nodes within ``hops`` edges, ``i`` included."""
    seen = {i}
    frontier = {i}
    for _ in range(hops):
        frontier = {b for a in frontier for b in adj[a]} - seen
        seen |= frontier
    return frozenset(seen)


def lambda2(adj: Adjacency, nodes: Iterable[int], *, without_edge: tuple[int, int] | None = None) -> float:
    """Algebraic connectivity of the subgraph induced by ``nodes``.

    The second smallest eigenvalue of the Laplacian L = D - A [29, Thm 2.8]:
    positive iff the subgraph is connected.  A single node gives +inf (a
    one-node graph is connected and has no second eigenvalue).
    """
    nodes = sorted(set(nodes))
    if len(nodes) <= 1:
        return float("inf")
    index = {v: k for k, v in enumerate(nodes)}
    banned = None if without_edge is None else frozenset(without_edge)
    arcs = sorted((index[v], index[w]) for v in nodes for w in adj[v]
                  if w in index and (banned is None or frozenset((v, w)) != banned))
    return _laplacian_lambda2(len(nodes), tuple(arcs))


@functools.lru_cache(maxsize=4096)
def _laplacian_lambda2(m: int, arcs: tuple[tuple[int, int], ...]) -> float:
    """lambda2 of D - A for A[p, q] = 1 on ``arcs`` of nodes 0..m-1.  The local
    graphs of the auction are few shapes that recur from step to step, so each
    spectrum is computed once."""
    a = np.zeros((m, m))
    if arcs:
        p, q = np.asarray(arcs).T
        a[p, q] = 1.0
    lap = np.diag(a.sum(axis=1)) - a
    value = float(np.linalg.eigvalsh(lap)[1])
    return max(value, 0.0) if abs(value) < 1e-12 else value


def eccentricity(adj: Adjacency, source: int, nodes: Iterable[int] | None = None) -> int:
    """Largest hop distance from ``source`` to a node it reaches (within ``nodes``)."""
    allowed = None if nodes is None else set(nodes)
    dist = {source: 0}
    queue = deque([source])
    while queue:
        a = queue.popleft()
        for b in adj[a]:
            if b not in dist and (allowed is None or b in allowed):
                dist[b] = dist[a] + 1
                queue.append(b)
    return max(dist.values())


def diameter(adj: Adjacency, nodes: Iterable[int]) -> int:
    """Hop diameter of the (connected) subgraph induced by ``nodes``."""
    nodes = list(nodes)
    return max((eccentricity(adj, v, nodes) for v in nodes), default=0)
