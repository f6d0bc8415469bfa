"""Exhaustive bounded verification of the auction's graph lemma.

Claim (Sec. III-C step 1): for a connected graph G and an edge (i, j) with j
a safe neighbour of i (:mod:`properties.safe_neighbours`), G - (i, j) is
connected.  It is checked on every connected graph of the networkx graph
atlas (all graphs up to 7 nodes, up to isomorphism: 996 connected graphs),
for every agent i and every j in S_i, with two independent connectivity
tests (a bitmask search here and ``networkx.is_connected``).

The failure the auction prevents -- two agents each removing one of *its*
safe edges at the same time -- is searched on the same graphs; the
smallest instance is the triangle: agents 0 and 1 remove (0, 1) and (1, 2),
each safe on its own, and agent 1 is cut off.
"""

from __future__ import annotations

from dataclasses import dataclass

import networkx as nx

from .safe_neighbours import adjacency, safe_neighbours

__all__ = ["Removal", "SimultaneousFailure", "ExhaustiveReport", "verify_single_removal", "connected_mask"]


@dataclass(frozen=True)
class Removal:
    """Agent ``agent`` removes its edge to ``neighbour`` on graph ``graph`` (atlas index)."""

    graph: int
    edges: tuple[tuple[int, int], ...]
    agent: int
    neighbour: int


@dataclass(frozen=True)
class SimultaneousFailure:
    """Two safe removals by different agents that together disconnect the graph."""

    graph: int
    edges: tuple[tuple[int, int], ...]
    first: tuple[int, int]  # (agent, its safe neighbour)
    second: tuple[int, int]


@dataclass(frozen=True)
class ExhaustiveReport:
    """Outcome of :func:`verify_single_removal`.

    Attributes
    ----------
    max_nodes : int
    graphs : int
        Connected graphs checked (with at least one edge).
    removals : int
        (graph, agent, safe neighbour) triples checked.
    failures : tuple of Removal
        Single safe removals that disconnect the graph (the lemma says none).
    disagreements : int
        Graphs where the bitmask search and networkx disagree (must be 0).
    conservative : int
        (agent, neighbour) pairs whose edge is not a bridge but is not safe
        for the agent: removals the local criterion forbids although they
        would keep the graph connected.
    simultaneous_graphs : int
        Graphs on which some pair of simultaneous safe removals by different
        agents disconnects the graph.
    smallest_simultaneous : SimultaneousFailure or None
        The first such instance in atlas order (fewest nodes, then edges).
    """

    max_nodes: int
    graphs: int
    removals: int
    failures: tuple[Removal, ...]
    disagreements: int
    conservative: int
    simultaneous_graphs: int
    smallest_simultaneous: SimultaneousFailure | None

    @property
    def holds(self) -> bool:
        return not self.failures and self.disagreements == 0


def connected_mask(n: int, neighbours: list[int]) -> bool:
    """Whether the graph on nodes 0..n-1 with neighbour bitmasks is connected."""
    if n == 0:
        return True
    seen = frontier = 1
    while frontier:
        reach = 0
        f = frontier
        while f:
            low = f & -f
            reach |= neighbours[low.bit_length() - 1]
            f ^= low
        frontier = reach & ~seen
        seen |= frontier
    return seen == (1 << n) - 1


def _masks(n: int, edges: list[tuple[int, int]]) -> list[int]:
    m = [0] * n
    for a, b in edges:
        m[a] |= 1 << b
        m[b] |= 1 << a
    return m


def _without(masks: list[int], *cut: tuple[int, int]) -> list[int]:
    m = list(masks)
    for a, b in cut:
        m[a] &= ~(1 << b)
        m[b] &= ~(1 << a)
    return m


def verify_single_removal(max_nodes: int = 7, *, simultaneous: bool = True) -> ExhaustiveReport:
    """Check the single-removal lemma on every connected atlas graph of up to ``max_nodes`` nodes.

    Parameters
    ----------
    max_nodes : int
        At most 7 (the extent of the networkx graph atlas).
    simultaneous : bool
        Also search for simultaneous double removals that disconnect.
    """
    if not 1 <= max_nodes <= 7:
        raise ValueError(f"max_nodes must be in 1..7 (the graph atlas), got {max_nodes}")
    graphs = removals = disagreements = conservative = sim_graphs = 0
    failures: list[Removal] = []
    smallest: SimultaneousFailure | None = None
    for index, g in enumerate(nx.graph_atlas_g()):
        n = g.number_of_nodes()
        if n > max_nodes:
            break
        if n < 2 or not nx.is_connected(g):
            continue
        graphs += 1
        edges = sorted(tuple(sorted(e)) for e in g.edges())
        masks = _masks(n, edges)
        adj = adjacency(range(n), edges)
        safe = {i: safe_neighbours(adj, i) for i in range(n)}
        for a, b in edges:
            ours = connected_mask(n, _without(masks, (a, b)))
            h = g.copy()
            h.remove_edge(a, b)
            if ours != nx.is_connected(h):
                disagreements += 1
            for i, j in ((a, b), (b, a)):
                if j in safe[i]:
                    removals += 1
                    if not ours:
                        failures.append(Removal(index, tuple(edges), i, j))
                elif ours:
                    conservative += 1
        if simultaneous:
            choices = [(i, j) for i in range(n) for j in sorted(safe[i])]
            found = None
            for p, (i, j) in enumerate(choices):
                for k, l in choices[p + 1:]:
                    if k == i or {i, j} == {k, l}:
                        continue
                    if not connected_mask(n, _without(masks, (i, j), (k, l))):
                        found = SimultaneousFailure(index, tuple(edges), (i, j), (k, l))
                        break
                if found:
                    break
            if found:
                sim_graphs += 1
                if smallest is None:
                    smallest = found
    return ExhaustiveReport(max_nodes, graphs, removals, tuple(failures), disagreements, conservative, sim_graphs, smallest)
