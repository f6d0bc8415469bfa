"""The argmin and argmax choices of Algorithm 1's body (Sec. III-A).

The leader by (1) (:func:`choose_leader`), the follower tree by (2)
(:func:`follower_tree`) and the leader's temporary goal, the fastest of the
probes around it (:func:`circle_probes`, :func:`best_probe`).  Each choice
goes through a :class:`~reference.decisions.DecisionLog`, which records its
margin, so that a near-tie is data.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .decisions import DecisionKind, DecisionLog

__all__ = ["choose_leader", "follower_tree", "circle_probes", "best_probe"]


def choose_leader(
    members: Sequence[int], dist: np.ndarray, speed: np.ndarray, floor: float, pool: Sequence[int] | None = None,
    decisions: DecisionLog | None = None, group: int = 0,
) -> int:
    """The leader by (1): argmin_i ||p_i - p_gi|| / ||p_dot_i|_{p_gi,temp}||.

    Parameters
    ----------
    members : sequence of int
    dist : ndarray, shape (N,)
        ||p_i - p_gi|| (m).
    speed : ndarray, shape (N,)
        QP speed under the goal in force (m/s); values below ``floor`` count as ``floor``.
    floor : float
    pool : sequence of int, optional
        Candidates (default ``members``).
    decisions : DecisionLog, optional
        Takes the argmin (kind ``planner.leader``); each ratio carries the
        uncertainty of its QP speed (``TieTolerances.qp_speed``).
    group : int
        Subject of the decision.

    Returns
    -------
    int
        Ties go to the smallest index.
    """
    log = decisions or DecisionLog()
    pool = sorted(int(i) for i in (members if pool is None or not len(pool) else pool))
    e = log.tolerances.qp_speed
    d = np.array([float(dist[i]) for i in pool])
    s = np.array([float(speed[i]) for i in pool])
    ratio = d / np.maximum(s, floor)
    spread = 0.5 * (d / np.maximum(s - e, floor) - d / np.maximum(s + e, floor))
    width = spread + 0.5 * log.tolerances.state(float(ratio.min()))
    return int(log.choose(DecisionKind.LEADER, (group,), "argmin", pool, ratio, uncertainty=width, units="s"))


def follower_tree(positions: np.ndarray, members: Sequence[int], leader: int,
                  decisions: DecisionLog | None = None, group: int = 0) -> tuple[tuple[int, ...], dict[int, int]]:
    """Followers by (2) and each follower's leader.

    follow_k = argmin_{j not assigned} min_{i assigned} ||p_i - p_j||, its
    leader lead_k = the assigned agent closest to it; A_lead grows by one
    agent per k (Prim's construction from ``leader``).

    Parameters
    ----------
    positions : ndarray, shape (N, 2) or (N, 3)
    members : sequence of int
    leader : int
    decisions : DecisionLog, optional
        Takes each (follow_k, lead_k) as one choice (kind
        ``planner.follower``, subject (group, k)).
    group : int

    Returns
    -------
    order : tuple of int
        follow_1, ..., follow_{n_g - 1}.
    parents : dict follower -> its leader
        A tree rooted at ``leader`` spanning ``members``.  Ties go to the
        smallest (distance, follower, leader).
    """
    log = decisions or DecisionLog()
    p = np.asarray(positions, dtype=float)[:, :2]
    members = sorted(int(v) for v in members)
    if leader not in members:
        raise ValueError(f"leader {leader} is not a member of the group {members}")
    assigned = [leader]
    rest = [v for v in members if v != leader]
    order: list[int] = []
    parents: dict[int, int] = {}
    k = 0
    while rest:
        k += 1
        options = [(j, a) for j in rest for a in sorted(assigned)]  # the tie-break order (follower, leader)
        lengths = [float(np.linalg.norm(p[j] - p[a])) for j, a in options]
        j, a = log.choose(DecisionKind.FOLLOWER, (group, k), "argmin", options, lengths, units="m")
        order.append(j)
        parents[j] = a
        rest.remove(j)
        assigned.append(j)
    return tuple(order), parents


def circle_probes(center: np.ndarray, radius: float, n: int) -> np.ndarray:
    """``n`` equally spaced points on the circle B (+) p (angles 2 pi k / n), shape (n, 2)."""
    phi = 2 * np.pi * np.arange(n) / n
    return np.asarray(center, dtype=float)[:2] + radius * np.column_stack((np.cos(phi), np.sin(phi)))


def best_probe(
    points: np.ndarray, speeds: np.ndarray, goal: np.ndarray, tie: float, rng: np.random.Generator | None = None,
    decisions: DecisionLog | None = None, agent: int = 0, indices: Sequence[int] | None = None,
    by_index: bool = False,
) -> int:
    """argmax over probes of the QP speed (Sec. III-A.2).

    Ties within ``tie`` m/s go to the probe closest to ``goal`` (the leader's
    terminal goal), then the lowest index -- or, when ``rng`` is given, to a
    uniformly drawn tied probe, or with ``by_index`` to the lowest index.

    Parameters
    ----------
    decisions : DecisionLog, optional
        Takes "probe k is tied with the fastest" (kind ``planner.temp_goal``,
        subject (agent, k), epsilon twice the QP speed accuracy) and the
        choice among the tied probes (subject (agent,)).
    agent : int
    indices : sequence of int, optional
        The circle index of each point (subjects and options); default 0..K-1.
    """
    log = decisions or DecisionLog()
    speeds = np.asarray(speeds, dtype=float)
    index = np.arange(len(speeds)) if indices is None else np.asarray(indices, dtype=int)
    subjects = np.column_stack((np.full(len(index), agent), index))
    tied = log.test_many(DecisionKind.TEMP_GOAL, subjects, "probe_tied", speeds, ">=", float(speeds.max()) - tie,
                         epsilon=2 * log.tolerances.qp_speed, units="m/s")
    top = np.flatnonzero(tied)
    if not len(top):  # every probe forced out of the tie: the fastest stays
        top = np.array([int(np.argmax(speeds))])
    if rng is not None:
        return int(top[rng.integers(len(top))])
    if by_index:
        chosen = log.choose(DecisionKind.TEMP_GOAL, (agent,), "probe", index[top].tolist(), index[top].astype(float))
        return int(np.flatnonzero(index == chosen)[0])
    d = np.linalg.norm(np.asarray(points)[top] - np.asarray(goal)[:2], axis=1)
    chosen = log.choose(DecisionKind.TEMP_GOAL, (agent,), "probe", index[top].tolist(), d, units="m")
    return int(np.flatnonzero(index == chosen)[0])
