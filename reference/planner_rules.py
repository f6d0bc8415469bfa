"""Readings of Algorithm 1 that the paper leaves open, as rules of their own.

Each rule here is one alternative of a reading (``reference.readings``) that
the planner (:mod:`reference.planner`) applies when selected:

* the **temporary-goal set** "B (+) p_lead" of Sec. III-A.2 -- a circle as
  printed ("a unit circle centered at p") or the disc it bounds
  (:class:`GoalSet`, :func:`goal_candidates`);
* the **follower target** -- the leader's position as printed
  ("p_{g_i,temp} = p_{i_lead}"), or, with line of sight, the last position
  of the leader the follower could see (:class:`FollowPoint`,
  :func:`sight_target`);
* **when leader-follower mode ends** -- the paper gives no end: the
  assignment holds until the next trigger replaces it (``NEVER``), or ends
  once the trigger no longer holds (``UNTRIGGERED``), or by the reach and
  timeout rules of A20 (``REACHED``) (:class:`ModeEnd`).

Every discrete choice goes through the step's
:class:`reference.decisions.DecisionLog`.
"""

from __future__ import annotations

import enum
from typing import Callable

import numpy as np

from .decisions import DecisionKind, DecisionLog

__all__ = ["GoalSet", "FollowPoint", "ModeEnd", "Sight", "goal_candidates", "sight_target"]

Sight = Callable[[np.ndarray, np.ndarray, int], np.ndarray]
"""``sight(origin (2,), points (K, 2), agent) -> slack (K,)`` (m): the least
clearance of the segments from ``origin`` to each point over the obstacles,
minus d_m (``reference.sight.segment_slack``); >= 0 is in line of sight."""


class GoalSet(enum.Enum):
    """The set B (+) p_lead searched for the leader's temporary goal (A21).

    ``CIRCLE``: ``directions`` points on the circle of radius r (as printed).
    ``DISC``: the same points on ``rings`` concentric circles of radii
    r k / rings, k = 1..rings (the disc B, the usual meaning of the symbol).
    """

    CIRCLE = "circle"
    DISC = "disc"


class FollowPoint(enum.Enum):
    """What a tracking follower drives to (A20).

    ``LEADER``: its leader's current position (as printed).
    ``SIGHT``: its leader's position while the segment to it is clear of the
    obstacles (line of sight, test ``follower_sight``); otherwise the last
    target it had -- the corner where the leader went out of sight (at the
    assignment, the leader's position, as Algorithm 1 sets it).
    """

    LEADER = "leader"
    SIGHT = "sight"


class ModeEnd(enum.Enum):
    """When leader-follower mode ends (A20); every rule also ends it when the
    whole group is within d_min of its goals.

    ``REACHED``: the leader reached its temporary goal (or its goal), or
    ``max_mode_steps`` passed.  ``NEVER``: Algorithm 1 read literally -- the
    temporary goals hold until the next trigger replaces them.
    ``UNTRIGGERED``: once the trigger no longer holds -- the group's speed,
    measured as the trigger measures it over the last ``trigger_window``
    steps, is back at or above u_min (test ``speed_recovered``), at the
    earliest ``trigger_window`` steps into the mode.
    """

    REACHED = "reached"
    NEVER = "never"
    UNTRIGGERED = "untriggered"


def goal_candidates(center: np.ndarray, radius: float, directions: int, goal_set: GoalSet,
                    rings: int) -> np.ndarray:
    """Candidate temporary goals around ``center``, shape (K, 2).

    Point ``k`` of ring ``r`` (r = 1..R, R = 1 for ``CIRCLE``) is
    ``center + radius r / R (cos 2 pi k / K, sin 2 pi k / K)``, at index
    ``(r - 1) K + k``: the outer ring comes last, so with ``CIRCLE`` the
    indices are those of the circle.
    """
    count = 1 if goal_set is GoalSet.CIRCLE else int(rings)
    if count < 1:
        raise ValueError(f"temp_goal_rings: expected >= 1, got {rings!r}")
    phi = 2 * np.pi * np.arange(directions) / directions
    unit = np.column_stack((np.cos(phi), np.sin(phi)))
    scales = radius * np.arange(1, count + 1) / count
    return np.asarray(center, dtype=float)[:2] + (scales[:, None, None] * unit[None]).reshape(-1, 2)


def sight_target(follower: int, position: np.ndarray, leader_position: np.ndarray, last_seen: np.ndarray | None,
                 sight: Sight | None, decisions: DecisionLog, epsilon: float) -> np.ndarray:
    """The ``SIGHT`` follower target of ``follower`` (:class:`FollowPoint`).

    Parameters
    ----------
    follower : int
    position, leader_position : ndarray, shape (2,)
    last_seen : ndarray, shape (2,), or None
        The previous target (None: none yet, the leader's position is taken).
    sight : Sight or None
        None: no obstacles, every leader is in sight.
    decisions : DecisionLog
        Takes the test ``follower_sight`` (kind ``planner.temp_goal``,
        subject ``(follower,)``).
    epsilon : float
        Near-tie epsilon of the slack (m).

    Returns
    -------
    ndarray, shape (2,)
    """
    leader_position = np.asarray(leader_position, dtype=float)
    if sight is None:
        return leader_position.copy()
    slack = float(np.asarray(sight(np.asarray(position, float), leader_position[None], follower))[0])
    if decisions.test(DecisionKind.TEMP_GOAL, (follower,), "follower_sight", slack, ">=", 0.0, epsilon=epsilon):
        return leader_position.copy()
    return leader_position.copy() if last_seen is None else np.asarray(last_seen, dtype=float).copy()
