"""Terminal goal re-assignment of Sec. III-A ("goal swaps").

"If any of the agents reach their goals and obstruct the rest of the agents,
the agent that is stuck due to another agent that has already reached its
goal location swaps its goal location with the latter."  A22 makes "stuck
due to" precise: agent i is *stuck due to* agent j when

- i has been slow (|v_i| < ``slow_speed``) for ``window`` consecutive steps
  and is at least ``stuck_radius`` from its goal;
- j has reached its goal (within ``at_goal_radius``);
- j lies ahead of i toward i's goal: ``||p_j - p_i|| <= block_distance``,
  the angle between p_j - p_i and p_gi - p_i is at most ``block_angle``, and
  ``||p_j - p_i|| <= ||p_gi - p_i|| + 2 d_m`` (j is not behind i's goal);
- (by default) i and j are in the same group, and neither swapped within
  the last ``cooldown`` steps.

Then i and j exchange terminal goals.  Swaps only permute goals, so the
multiset of goals is always the scenario's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .decisions import DecisionKind, DecisionLog
from .events import SwapEvent

__all__ = ["SwapParams", "find_swaps", "apply_swaps", "swap_event"]


@dataclass(frozen=True)
class SwapParams:
    """Constants of the goal-swap rule (A22); distances in m, angles in rad."""

    window: int = 20
    slow_speed: float = 0.02
    stuck_radius: float = 0.3
    at_goal_radius: float = 0.3
    block_distance: float = 0.6
    block_angle: float = math.pi / 4
    safety_margin: float = 0.2
    cooldown: int = 50
    same_group: bool = True
    enabled: bool = True

    def __post_init__(self) -> None:
        if self.window < 1:
            raise ValueError(f"window: expected >= 1, got {self.window!r}")
        for name in ("slow_speed", "stuck_radius", "at_goal_radius", "block_distance", "block_angle"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: expected > 0, got {getattr(self, name)!r}")


def find_swaps(
    positions: np.ndarray,
    goals: np.ndarray,
    groups: np.ndarray,
    slow_steps: np.ndarray,
    last_swap: np.ndarray,
    step: int,
    params: SwapParams,
    decisions: DecisionLog | None = None,
) -> list[tuple[int, int]]:
    """The pairs (i, j), i stuck due to j, that swap goals this step (A22).

    Parameters
    ----------
    positions : ndarray, shape (N, 2) or (N, 3)
    goals : ndarray, shape (N, 2)
        Current terminal goals.
    groups : ndarray of int, shape (N,)
    slow_steps : ndarray of int, shape (N,)
        Consecutive steps each agent has been slower than ``slow_speed``.
    last_swap : ndarray of int, shape (N,)
        Step of each agent's last swap (a large negative number for never).
    step : int
    params : SwapParams
    decisions : DecisionLog, optional
        Takes every distance and angle test and the choice of the partner
        (kind ``goal.swap``).

    Returns
    -------
    list of (i, j)
        Agents are scanned in index order; each takes part in at most one
        swap per step; i's partner is the closest qualifying j (then lowest index).
    """
    if not params.enabled:
        return []
    log = decisions or DecisionLog()
    swap = DecisionKind.SWAP
    p = np.asarray(positions, dtype=float)[:, :2]
    goals = np.asarray(goals, dtype=float)
    n = len(p)
    to_goal = goals - p
    dist_goal = np.linalg.norm(to_goal, axis=1)
    ready = (step - np.asarray(last_swap)) >= params.cooldown
    candidates = np.flatnonzero(ready & (np.asarray(slow_steps) >= params.window)).tolist()
    if not candidates:
        return []
    at_goal = log.test_many(swap, np.arange(n)[:, None], "at_goal", dist_goal, "<=", params.at_goal_radius)
    blockers = np.flatnonzero(ready & at_goal).tolist()    # the agents that may block a stuck one
    used: set[int] = set()
    swaps: list[tuple[int, int]] = []
    cos_max = math.cos(params.block_angle)
    for i in candidates:
        if i in used or not log.test(swap, (i,), "stuck_far", dist_goal[i], ">=", params.stuck_radius):
            continue
        partners, reach = [], []
        for j in blockers:
            if j == i or j in used:
                continue
            if params.same_group and groups[j] != groups[i]:
                continue
            d = p[j] - p[i]
            dn = float(np.linalg.norm(d))
            if dn == 0.0 or not (log.test(swap, (i, j), "block_distance", dn, "<=", params.block_distance)
                                 and log.test(swap, (i, j), "not_behind_goal", dn, "<=",
                                              dist_goal[i] + params.safety_margin)):
                continue
            if not log.test(swap, (i, j), "block_angle", float(d @ to_goal[i]), ">=", cos_max * dn * dist_goal[i],
                            units="m^2"):
                continue
            partners.append(j)
            reach.append(dn)
        if partners:
            j = log.choose(swap, (i,), "partner", partners, reach, units="m")
            swaps.append((i, int(j)))
            used.update((i, int(j)))
    return swaps


def apply_swaps(goals: np.ndarray, swaps: Sequence[tuple[int, int]]) -> np.ndarray:
    """A copy of ``goals`` (N, 2) with each pair's goals exchanged."""
    out = np.array(goals, dtype=float, copy=True)
    for i, j in swaps:
        out[[i, j]] = out[[j, i]]
    return out


def swap_event(i: int, j: int, goals_after: np.ndarray) -> SwapEvent:
    """The ``goal.swap`` event: the two agents and their goals *after* the swap (``goals_after``, (N, 2), m)."""
    goals = tuple((float(goals_after[a][0]), float(goals_after[a][1])) for a in (i, j))
    return SwapEvent((int(i), int(j)), (goals[0], goals[1]))
