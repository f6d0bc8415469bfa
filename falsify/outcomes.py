"""Outcome of one closed-loop run, as in the paper's Sec. IV, defined from the trace.

All checks are at the samples t_k (the trace's poses); distances are
computed here with shapely and SciPy, not with the controllers' helpers.

Outcomes, the first that applies (a precedence, so every run has one):

``collided``
    Some sample has two agents closer than ``2 d_m`` or an agent closer than
    ``d_m`` to an obstacle (Problem 1.1), by more than :data:`SAFETY_SLACK`
    (the properties' ``safety_slack``: QP controllers slide along the
    barriers, 1e-10 m inside them, and that is not a collision).
``disconnected``
    Some sample has a group whose proximity graph (edges ``<= R_s``) is
    disconnected (Problem 1.2), i.e. the longest edge of the group's minimum
    spanning tree exceeds ``R_s``.
``completed``
    Every agent is within ``goal_tolerance`` of its goal in force at the
    last sample (Problem 1.3; the simulator stops there).
``deadlocked``
    Not completed, and the mean speed ``sum_i |v_i| / N`` (the quantity of
    Algorithm 1) stayed below ``u_min`` over the last ``window`` steps.
``capped``
    Stopped by the run's step or wall-time cap (set by ``falsify paper`` to
    bound its run time) before any of the above.
``timed out``
    Ran ``params.max_steps`` without any of the above.

``unavailable`` (the controller or solver is not registered) and ``error``
(the controller raised or returned an invalid decision) have no trace.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

import properties
import reference

__all__ = ["Outcome", "Margins", "SAFETY_SLACK", "margins", "classify", "stalled_steps"]

SAFETY_SLACK = properties.Options().safety_slack
"""m; how far inside a safety distance a sample may be before the run counts as collided."""


class Outcome(str, enum.Enum):
    """How a run ended (see the module docstring for the definitions)."""

    COMPLETED = "completed"
    DEADLOCKED = "deadlocked"
    COLLIDED = "collided"
    DISCONNECTED = "disconnected"
    TIMED_OUT = "timed out"
    CAPPED = "capped"
    UNAVAILABLE = "unavailable"
    ERROR = "error"


@dataclass(frozen=True)
class Margins:
    """Smallest signed margins over the samples (negative = violated).

    Attributes
    ----------
    agents : float or None
        ``min ||p_i - p_j|| - 2 d_m`` (m); None with one agent.
    obstacles : float or None
        ``min dist(p_i, O_l) - d_m`` (m); None without obstacles.
    connectivity : float or None
        ``R_s - max`` over groups of the longest minimum-spanning-tree edge
        (m); None when every group has one agent.
    """

    agents: float | None
    obstacles: float | None
    connectivity: float | None


def _obstacle_distances(obstacle: reference.Obstacle, points: np.ndarray) -> np.ndarray:
    import shapely  # here, not at import: `falsify paper --help` reads this package

    if isinstance(obstacle, reference.Circle):
        return np.maximum(np.linalg.norm(points - np.asarray(obstacle.center), axis=1) - obstacle.radius, 0.0)
    if isinstance(obstacle, reference.Box):
        geom = shapely.box(*obstacle.min, *obstacle.max)
    else:
        geom = shapely.Polygon(obstacle.vertices)
    return shapely.distance(geom, shapely.points(points))


def _bottleneck(points: np.ndarray) -> float:
    """Longest edge (m) of a minimum spanning tree of ``points`` (n, 2)."""
    from scipy.sparse.csgraph import minimum_spanning_tree
    from scipy.spatial.distance import pdist, squareform

    d = squareform(pdist(points))
    tree = minimum_spanning_tree(np.maximum(d, 1e-300) * (1 - np.eye(len(points))))
    return float(tree.data.max()) if tree.nnz else 0.0


def margins(trace: reference.Trace) -> Margins:
    """Safety and connectivity margins of ``trace`` at its samples."""
    from scipy.spatial.distance import pdist

    s = trace.scenario
    p = s.params
    pos = trace.poses[..., :2]
    agents = None
    if trace.n_agents > 1:
        agents = min(float(pdist(frame).min()) for frame in pos) - 2 * p.safety_distance
    obstacles = None
    if s.obstacles:
        flat = pos.reshape(-1, 2)
        obstacles = min(float(_obstacle_distances(o, flat).min()) for o in s.obstacles) - p.safety_distance
    connectivity = None
    worst = -np.inf
    for g in s.group_ids:
        members = s.group_members(g)
        if len(members) < 2:
            continue
        worst = max(worst, max(_bottleneck(frame[members]) for frame in pos))
    if np.isfinite(worst):
        connectivity = p.sensing_radius - worst
    return Margins(agents, obstacles, connectivity)


def stalled_steps(trace: reference.Trace) -> int:
    """Number of trailing steps whose mean speed ``sum_i |v_i| / N`` is below ``u_min``."""
    speed = np.abs(trace.controls[..., 0]).mean(axis=1)
    below = speed < trace.scenario.params.u_min
    if below.all():
        return int(below.size)
    return int(np.argmin(below[::-1]))


def classify(trace: reference.Trace, found: Margins, *, window: int, capped: bool) -> Outcome:
    """The outcome of ``trace`` (module docstring), given its ``margins``.

    Parameters
    ----------
    trace : Trace
    found : Margins
        ``margins(trace)``.
    window : int
        Deadlock window in steps.
    capped : bool
        Whether the run was cut by a step or wall-time cap.
    """
    p = trace.scenario.params
    if any(m is not None and m < -SAFETY_SLACK for m in (found.agents, found.obstacles)):
        return Outcome.COLLIDED
    if found.connectivity is not None and found.connectivity < 0:
        return Outcome.DISCONNECTED
    if np.all(np.linalg.norm(trace.poses[-1, :, :2] - trace.goals[-1], axis=1) <= p.goal_tolerance):
        return Outcome.COMPLETED
    if trace.n_steps >= window and stalled_steps(trace) >= window:
        return Outcome.DEADLOCKED
    if capped:
        return Outcome.CAPPED
    return Outcome.TIMED_OUT
