"""Safe neighbours of the auction (Sec. III-C step 1, after ref. [8]),
written here from ``docs/formalization.md`` §"Auction: safe neighbours".

Let G = (V, E) be the maintained graph of a group when its auction runs and
N_i the neighbours of agent i in G.  The 2-hop neighbourhood of i is
``H_i = {i} u N_i u (neighbours of N_i)`` and ``G_i = G[H_i]`` the subgraph
of G induced by H_i.  A neighbour j in N_i is *safe* for i when j is
reachable from i in ``G_i - (i, j)``.  ``S_i`` is the set of safe neighbours.

Equivalently, j is in S_i exactly when (i, j) lies on a cycle of G of length
at most 5, so S is symmetric (``docs/formalization.md``).

Removing one edge (i, j) with j in S_i keeps G connected (the path found in
G_i is a path of G that avoids the edge); two such removals at once, by
different agents, can disconnect it -- hence one removal per auction
(:mod:`properties.exhaustive` verifies both on every small graph).
"""

from __future__ import annotations

from typing import Iterable

__all__ = ["adjacency", "two_hop_neighbourhood", "safe_neighbours", "safe_neighbour_sets"]


def adjacency(nodes: Iterable[int], edges: Iterable[tuple[int, int]]) -> dict[int, set[int]]:
    """Undirected adjacency sets of the simple graph (self-loops ignored)."""
    adj: dict[int, set[int]] = {int(v): set() for v in nodes}
    for a, b in edges:
        a, b = int(a), int(b)
        if a == b:
            continue
        adj.setdefault(a, set()).add(b)
        adj.setdefault(b, set()).add(a)
    return adj


def two_hop_neighbourhood(adj: dict[int, set[int]], i: int) -> frozenset[int]:
    """H_i: i, its neighbours and their neighbours."""
    out = {i} | adj.get(i, set())
    for j in adj.get(i, ()):
        out |= adj.get(j, set())
    return frozenset(out)


def safe_neighbours(adj: dict[int, set[int]], i: int) -> frozenset[int]:
    """S_i: the neighbours j of i still reachable from i in G[H_i] minus the edge (i, j)."""
    from .graphs import reachable   # graphs loads SciPy; ``import properties`` loads this module, not SciPy

    ball = two_hop_neighbourhood(adj, i)
    return frozenset(j for j in adj.get(i, ()) if reachable(adj, i, j, allowed=ball, removed=(i, j)))


def safe_neighbour_sets(nodes: Iterable[int], edges: Iterable[tuple[int, int]]) -> dict[int, frozenset[int]]:
    """S_i for every node of the graph (nodes, edges)."""
    adj = adjacency(nodes, edges)
    return {i: safe_neighbours(adj, i) for i in adj}
