"""The body of Algorithm 1 for one group, run when the group's trigger fires.

:func:`assign` measures the speeds of (1) through the speed probe, chooses
the leader and the follower tree (``reference.planner_choices``), gives the
agents at least d_min from their goals their leader's position as temporary
goal, and searches the circle around a slow leader for its temporary goal;
the result is an :class:`Assignment` (and its ``planner.assign`` event).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Mapping, Sequence

import numpy as np

from .decisions import DecisionKind, DecisionLog
from .events import AssignEvent
from .planner_choices import best_probe, choose_leader, follower_tree
from .planner_params import LeaderPool, LeaderSpeed, PlannerParams, TieRule
from .planner_rules import goal_candidates

__all__ = ["SpeedProbe", "FreeSpace", "Assignment", "assign"]

SpeedProbe = Callable[[int, np.ndarray], float]
FreeSpace = Callable[[np.ndarray, np.ndarray, int], np.ndarray]


@dataclass(frozen=True)
class Assignment:
    """One run of Algorithm 1's body for one group.

    Attributes
    ----------
    group, leader, step : int
    order : tuple of int
        follow_1, follow_2, ... by (2).
    parents : mapping follower -> its leader
    temp_goals : mapping agent -> (x, y)
        Temporary goals set at the assignment: followers at least d_min from
        their goals (their leader's position) and the leader when searched.
    leader_goal : (x, y) or None
        The leader's temporary goal (circle search), None when it drives to
        its terminal goal.
    leader_far : bool
        Whether the leader was at least d_min from its goal at the assignment.
    speeds : mapping agent -> float
        The speeds used in (1).
    """

    group: int
    leader: int
    step: int
    order: tuple[int, ...]
    parents: Mapping[int, int]
    temp_goals: Mapping[int, tuple[float, float]]
    leader_goal: tuple[float, float] | None
    leader_far: bool
    speeds: Mapping[int, float] = field(default_factory=dict)

    def event(self) -> AssignEvent:
        """The ``planner.assign`` event (data contract)."""
        return AssignEvent(
            group=int(self.group), leader=int(self.leader),
            parents=tuple((int(k), int(v)) for k, v in self.parents.items()),
            temp_goals=tuple((int(k), (float(v[0]), float(v[1]))) for k, v in self.temp_goals.items()),
        )


def assign(
    group: int,
    members: Sequence[int],
    positions: np.ndarray,
    terminal_goals: np.ndarray,
    goals_in_force: np.ndarray,
    measured_speeds: np.ndarray,
    probe: SpeedProbe,
    params: PlannerParams,
    step: int = 0,
    free: FreeSpace | None = None,
    rng: np.random.Generator | None = None,
    decisions: DecisionLog | None = None,
) -> Assignment:
    """The body of Algorithm 1 for one group (after the trigger).

    Parameters
    ----------
    group : int
    members : sequence of int
    positions : ndarray, shape (N, 2) or (N, 3)
    terminal_goals : ndarray, shape (N, 2)
        p_gi.
    goals_in_force : ndarray, shape (N, 2)
        The goals the QPs drive to now (p_gi,temp where one is set).
    measured_speeds : ndarray, shape (N,)
        ||p_dot_i|| (m/s), Algorithm 1's data: |v| of the last period, or
        the net speed over the trigger window when the trigger reads net
        speeds (A19).
    probe : callable(agent, goal) -> float
        QP speed |v*| of the agent under that goal.
    params : PlannerParams
    step : int
    free : callable(origin (2,), points (K, 2), agent) -> bool mask (K,), optional
        Which circle points around ``origin`` may be temporary goals (A21:
        clear of the obstacles and in line of sight); inadmissible points
        are not probed.  When no point is admissible, all are.
    decisions : DecisionLog, optional
        Takes every test and choice of Algorithm 1's body.

    Returns
    -------
    Assignment
    """
    log = decisions or DecisionLog()
    temp_goal = DecisionKind.TEMP_GOAL
    p = np.asarray(positions, dtype=float)[:, :2]
    members = sorted(int(v) for v in members)
    dist = np.linalg.norm(p - terminal_goals, axis=1)
    circle = _probe_circles(p, params, probe, free)
    speed = np.zeros(len(p))
    for i in members:
        if params.leader_speed is LeaderSpeed.CIRCLE:
            speed[i] = float(circle(i)[2].max())
        else:
            speed[i] = abs(float(probe(i, goals_in_force[i])))
    pool = members
    if params.leader_pool is LeaderPool.AWAY:
        pool = [i for i in members if log.test(DecisionKind.LEADER, (i,), "pool_far", dist[i], ">=", params.d_min)]
        pool = pool or members
    lead = choose_leader(members, dist, speed, params.speed_floor, pool, log, group)
    order, parents = follower_tree(p, members, lead, log, group)
    temp: dict[int, tuple[float, float]] = {}
    for k in order:
        if log.test(temp_goal, (k,), "follower_far", dist[k], ">=", params.d_min):
            q = p[parents[k]]
            temp[k] = (float(q[0]), float(q[1]))
    leader_goal = None
    leader_far = log.test(temp_goal, (lead,), "leader_far", dist[lead], ">=", params.d_min)
    if log.test(temp_goal, (lead,), "leader_slow", abs(float(measured_speeds[lead])), "<", params.u_min,
                units="m/s") and leader_far:
        pts, index, sp = circle(lead)
        if params.tie_rule is TieRule.RANDOM and rng is None:
            raise ValueError("tie_rule RANDOM needs a numpy.random.Generator")
        k = best_probe(pts, sp, terminal_goals[lead], params.speed_tie,
                       rng if params.tie_rule is TieRule.RANDOM else None, log, lead, index,
                       by_index=params.tie_rule is TieRule.FIRST)
        q = pts[k]
        leader_goal = (float(q[0]), float(q[1]))
        temp[lead] = leader_goal
    return Assignment(
        group=group, leader=lead, step=step, order=order, parents=parents, temp_goals=temp,
        leader_goal=leader_goal, leader_far=leader_far,
        speeds={i: float(speed[i]) for i in members},
    )


def _probe_circles(p: np.ndarray, params: PlannerParams, probe: SpeedProbe,
                   free: FreeSpace | None) -> Callable[[int], tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``circle(i)``: the candidate goals around agent i, probed once per assignment (see :func:`assign`)."""
    circles: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def circle(i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Admissible probe points around agent i, their circle indices and QP speeds."""
        if i not in circles:
            pts = goal_candidates(p[i], params.circle_radius, params.directions, params.goal_set, params.rings)
            index = np.arange(len(pts))
            if free is not None:
                ok = np.asarray(free(p[i], pts, i), dtype=bool)
                if ok.any():
                    pts, index = pts[ok], index[ok]
            circles[i] = (pts, index, np.array([abs(float(probe(i, q))) for q in pts]))
        return circles[i]

    return circle
