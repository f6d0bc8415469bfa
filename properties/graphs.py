"""Graphs written here: proximity edges, components (graph search), lambda2.

"Connected" is always decided by a graph search (:func:`components`); the
algebraic connectivity lambda2 (second smallest Laplacian eigenvalue,
[29, Thm 2.8] in the paper) is computed alongside as the margin and
cross-checked, so a verdict never depends on an eigenvalue tolerance alone.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Iterable

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

__all__ = [
    "SEARCH_SLACK", "within", "GraphFacts", "proximity_edges", "components", "reachable", "lambda2", "graph_facts",
    "bottleneck", "bottlenecks", "subgraph_edges", "DENSE_LIMIT",
]

DENSE_LIMIT = 200  # above this many nodes lambda2 uses a sparse shift-invert solve
# k-d tree candidates are searched this much (relative) beyond a radius and then decided by ``within``
SEARCH_SLACK = 1e-6


def within(a: np.ndarray, b: np.ndarray, radius: float) -> np.ndarray:
    """The rule "within R_s" of Sec. II: ``||a - b|| <= radius``, the norm of the
    coordinate difference in float64 (``numpy.linalg.norm``) -- not squared
    distances against the squared radius, which differ at the boundary."""
    return np.linalg.norm(np.asarray(a, dtype=float) - np.asarray(b, dtype=float), axis=-1) <= radius


def proximity_edges(points: np.ndarray, radius: float) -> np.ndarray:
    """Pairs (i < j) with ``||p_i - p_j|| <= radius`` (:func:`within`), shape (E, 2)."""
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return np.empty((0, 2), dtype=int)
    pairs = cKDTree(points).query_pairs(radius * (1 + SEARCH_SLACK) + 1e-12, output_type="ndarray")
    if len(pairs) == 0:
        return np.empty((0, 2), dtype=int)
    pairs = np.sort(pairs.astype(int), axis=1)
    pairs = pairs[within(points[pairs[:, 0]], points[pairs[:, 1]], radius)]
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))].reshape(-1, 2)


def subgraph_edges(edges: np.ndarray, members: np.ndarray, n_total: int) -> np.ndarray:
    """The edges among ``members``, renumbered 0..len(members)-1 in the order of ``members``."""
    local = np.full(n_total, -1, dtype=int)
    local[members] = np.arange(len(members))
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    if len(edges) == 0:
        return np.empty((0, 2), dtype=int)
    li, lj = local[edges[:, 0]], local[edges[:, 1]]
    keep = (li >= 0) & (lj >= 0)
    return np.column_stack((li[keep], lj[keep]))


def components(n: int, edges: np.ndarray) -> np.ndarray:
    """Connected-component label of each of ``n`` nodes (a graph search); shape (n,)."""
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    if n == 0:
        return np.empty(0, dtype=int)
    m = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    return connected_components(m, directed=False)[1]


def reachable(adjacency: dict[int, set[int]], source: int, target: int, allowed: Iterable[int] | None = None,
              removed: tuple[int, int] | None = None) -> bool:
    """Breadth-first search: is ``target`` reachable from ``source``?

    Parameters
    ----------
    adjacency : dict of node -> set of neighbours (undirected)
    allowed : nodes the path may use (default all)
    removed : an edge (u, v) the path may not use
    """
    allowed_set = None if allowed is None else set(allowed)
    if source == target:
        return True
    cut = None if removed is None else frozenset(removed)
    seen = {source}
    queue = deque([source])
    while queue:
        u = queue.popleft()
        for w in adjacency.get(u, ()):
            if w in seen or (allowed_set is not None and w not in allowed_set):
                continue
            if cut is not None and frozenset((u, w)) == cut:
                continue
            if w == target:
                return True
            seen.add(w)
            queue.append(w)
    return False


def lambda2(n: int, edges: np.ndarray) -> float:
    """Second smallest eigenvalue of the Laplacian L = D - A of the unweighted graph.

    0 for a disconnected graph (up to rounding), NaN for fewer than 2 nodes.
    Dense ``eigvalsh`` up to ``DENSE_LIMIT`` nodes, sparse shift-invert above.
    """
    if n < 2:
        return float("nan")
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    if n <= DENSE_LIMIT:
        a = np.zeros((n, n))
        a[edges[:, 0], edges[:, 1]] = 1.0
        a[edges[:, 1], edges[:, 0]] = 1.0
        lap = np.diag(a.sum(axis=1)) - a
        return float(np.linalg.eigvalsh(lap)[1])
    from scipy.sparse import diags
    from scipy.sparse.linalg import eigsh

    a = coo_matrix((np.ones(2 * len(edges)), (np.r_[edges[:, 0], edges[:, 1]], np.r_[edges[:, 1], edges[:, 0]])),
                   shape=(n, n)).tocsr()
    a.data[:] = 1.0
    lap = (diags(np.asarray(a.sum(axis=1)).ravel()) - a).tocsc()
    vals = eigsh(lap, k=2, sigma=-1e-3, which="LM", return_eigenvectors=False)
    return float(np.sort(vals)[1])


@dataclass(frozen=True)
class GraphFacts:
    """Connectivity of one graph on ``n`` nodes.

    Attributes
    ----------
    n : int
    n_components : int
        From the graph search.
    lambda2 : float
        Algebraic connectivity (eigenvalue).
    smallest_component : tuple of int
        Local node indices of a smallest component (empty when connected).
    eigen_agrees : bool
        Whether ``lambda2 > 1e-9`` agrees with the search's verdict.
    """

    n: int
    n_components: int
    lambda2: float
    smallest_component: tuple[int, ...]
    eigen_agrees: bool

    @property
    def connected(self) -> bool:
        return self.n_components == 1

    @property
    def margin(self) -> float:
        """lambda2 when connected (at least the smallest positive float: the
        search is authoritative); ``-(n_components - 1)`` when not: the
        number of edges missing to reconnect the graph, negated."""
        if self.connected:
            return self.lambda2 if self.lambda2 > 0 else float(np.nextafter(0.0, 1.0))
        return -float(self.n_components - 1)


def _small_components(n: int, edges: np.ndarray) -> np.ndarray:
    """Component labels by a breadth-first search over neighbour bitmasks (fast for small n)."""
    masks = [0] * n
    for a, b in edges.tolist():
        masks[a] |= 1 << b
        masks[b] |= 1 << a
    labels = np.full(n, -1, dtype=int)
    label = 0
    for start in range(n):
        if labels[start] >= 0:
            continue
        seen = frontier = 1 << start
        while frontier:
            reach = 0
            f = frontier
            while f:
                low = f & -f
                reach |= masks[low.bit_length() - 1]
                f ^= low
            frontier = reach & ~seen
            seen |= frontier
        members = [q for q in range(n) if seen >> q & 1]
        labels[members] = label
        label += 1
    return labels


def graph_facts(n: int, edges: np.ndarray) -> GraphFacts:
    """Components (search) and lambda2 (eigenvalue) of one graph."""
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    labels = _small_components(n, edges) if n <= 64 else components(n, edges)
    k = int(labels.max()) + 1 if n else 0
    lam = lambda2(n, edges)
    smallest: tuple[int, ...] = ()
    if k > 1:
        sizes = np.bincount(labels)
        smallest = tuple(np.flatnonzero(labels == int(np.argmin(sizes))).tolist())
    agrees = (lam > 1e-9) == (k == 1)
    return GraphFacts(n, k, lam, smallest, bool(agrees))


def bottleneck(points: np.ndarray) -> float:
    """Longest edge of a Euclidean minimum spanning tree of ``points`` (m).

    The complete graph on the points restricted to edges <= r is connected
    exactly when r >= bottleneck, so ``R_s - bottleneck`` is a distance margin
    of proximity connectivity, continuous in the positions.
    """
    return float(bottlenecks(np.asarray(points, dtype=float)[None])[0])


def bottlenecks(points: np.ndarray, chunk_entries: int = 4_000_000) -> np.ndarray:
    """:func:`bottleneck` of each of K point sets at once (Prim's algorithm,
    vectorised over the sets); ``points`` has shape (K, n, 2), result (K,)."""
    points = np.asarray(points, dtype=float)
    k, n = points.shape[:2]
    out = np.zeros(k)
    if n < 2:
        return out
    step = max(1, chunk_entries // (n * n))
    for lo in range(0, k, step):
        p = points[lo:lo + step]
        d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)  # (c, n, n)
        c = len(p)
        rows = np.arange(c)
        in_tree = np.zeros((c, n), dtype=bool)
        in_tree[:, 0] = True
        reach = d[:, 0].copy()  # distance of each node to the tree
        reach[:, 0] = np.inf
        longest = np.zeros(c)
        for _ in range(n - 1):
            nxt = np.argmin(np.where(in_tree, np.inf, reach), axis=1)
            longest = np.maximum(longest, reach[rows, nxt])
            in_tree[rows, nxt] = True
            reach = np.minimum(reach, d[rows, nxt])
        out[lo:lo + step] = longest
    return out
