"""The maintained graph: the edges whose connectivity constraints (3f)-(3g)
are imposed (``docs/formalization.md``, section "Maintained graph").

It starts as each group's proximity graph at t = 0 (every same-group pair
within R_s, Sec. II).  Edges join it by the join rule (A23) and leave it only
through the edge-deletion auction of Sec. III-C.  It never holds an edge
between two groups.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from .decisions import DecisionKind, DecisionLog
from .graphs import adjacency, normalize_edges
from .proximity import distance, pairs_within

__all__ = ["JoinRule", "MaintainedGraph", "proximity_edges"]


class JoinRule(enum.Enum):
    """How a same-group pair joins the maintained graph (A23).

    ``CROSSING``: when its distance crosses ``join_radius`` from above
    between two samples (so a pair the auction just removed rejoins only
    after it has moved apart and come back).  ``NEVER``: edges only leave.
    """

    CROSSING = "crossing"
    NEVER = "never"


def proximity_edges(positions: np.ndarray, groups: np.ndarray, radius: float,
                    decisions: DecisionLog | None = None, test: str = "initial") -> np.ndarray:
    """Same-group pairs (i < j) with ``||p_i - p_j|| <= radius`` (the rule of
    :mod:`reference.proximity`).

    Parameters
    ----------
    positions : ndarray, shape (N, 2) or (N, 3)
    groups : ndarray of int, shape (N,)
    radius : float
        m.
    decisions : DecisionLog, optional
        Takes each pair's test near ``radius`` (kind ``graph.join``, ``test``).

    Returns
    -------
    ndarray of int, shape (E, 2)
    """
    eps = 0.0 if decisions is None else decisions.tolerances.state(radius)
    pairs, dist = pairs_within(positions, radius, slack=eps)
    same = np.asarray(groups)[pairs[:, 0]] == np.asarray(groups)[pairs[:, 1]]
    pairs, dist = pairs[same], dist[same]
    if decisions is None:
        keep = dist <= radius
    else:
        keep = decisions.test_many(DecisionKind.JOIN, pairs, test, dist, "<=", radius)
    return normalize_edges(pairs[keep])


@dataclass(frozen=True)
class MaintainedGraph:
    """An undirected graph on agents 0..n-1 (immutable; methods return copies).

    Attributes
    ----------
    n : int
        Number of agents.
    edges : ndarray of int, shape (E, 2)
        Rows (i, j) with i < j, sorted, unique.
    """

    n: int
    edges: np.ndarray

    def __post_init__(self) -> None:
        e = normalize_edges(self.edges)
        if e.size and (e.min() < 0 or e.max() >= self.n):
            raise ValueError(f"edge {e[np.flatnonzero((e < 0).any(1) | (e >= self.n).any(1))[0]].tolist()} "
                             f"outside agents 0..{self.n - 1}")
        e.setflags(write=False)
        object.__setattr__(self, "edges", e)

    @classmethod
    def initial(cls, positions: np.ndarray, groups: np.ndarray, radius: float,
                decisions: DecisionLog | None = None) -> "MaintainedGraph":
        """Each group's proximity graph (pairs within ``radius`` = R_s) at t = 0."""
        return cls(len(positions), proximity_edges(positions, np.asarray(groups), radius, decisions, "initial"))

    @property
    def adjacency(self) -> list[frozenset[int]]:
        return adjacency(self.n, self.edges)

    def has_edge(self, i: int, j: int) -> bool:
        a, b = min(i, j), max(i, j)
        return bool(np.any((self.edges[:, 0] == a) & (self.edges[:, 1] == b)))

    def without(self, i: int, j: int) -> "MaintainedGraph":
        """The graph with edge (i, j) removed (the auction's winner, Sec. III-C).

        Raises
        ------
        KeyError
            When (i, j) is not an edge.
        """
        a, b = min(i, j), max(i, j)
        keep = ~((self.edges[:, 0] == a) & (self.edges[:, 1] == b))
        if keep.all():
            raise KeyError(f"({a}, {b}) is not an edge of the maintained graph")
        return MaintainedGraph(self.n, self.edges[keep])

    def joined(
        self,
        previous: np.ndarray,
        current: np.ndarray,
        groups: np.ndarray,
        join_radius: float,
        rule: JoinRule = JoinRule.CROSSING,
        decisions: DecisionLog | None = None,
    ) -> tuple["MaintainedGraph", np.ndarray]:
        """The graph after the join rule (A23) between two samples.

        Parameters
        ----------
        previous, current : ndarray, shape (N, 2) or (N, 3)
            Positions at t_{k-1} and t_k.
        groups : ndarray of int, shape (N,)
        join_radius : float
            A same-group pair joins when its distance was > ``join_radius``
            at t_{k-1} and is <= ``join_radius`` at t_k (rule CROSSING).
        rule : JoinRule
        decisions : DecisionLog, optional
            Takes both tests of a pair (``within`` at t_k, ``was_far`` at
            t_{k-1}) where they are near-ties.

        Returns
        -------
        graph : MaintainedGraph
        added : ndarray of int, shape (A, 2)
            The edges that joined.
        """
        if rule is JoinRule.NEVER:
            return self, np.empty((0, 2), dtype=int)
        near = proximity_edges(current, groups, join_radius, decisions, "within")
        if not len(near):
            return self, np.empty((0, 2), dtype=int)
        prev = np.asarray(previous, dtype=float)[:, :2]
        before = distance(prev[near[:, 0]], prev[near[:, 1]])
        if decisions is None:
            was_far = before > join_radius
        else:
            was_far = decisions.test_many(DecisionKind.JOIN, near, "was_far", before, ">", join_radius)
        candidates = near[was_far]
        if not len(candidates):
            return self, np.empty((0, 2), dtype=int)
        existing = {(int(i), int(j)) for i, j in self.edges}
        added = np.array([e for e in candidates.tolist() if tuple(e) not in existing], dtype=int).reshape(-1, 2)
        if not len(added):
            return self, added
        return MaintainedGraph(self.n, np.vstack((self.edges, added))), added
