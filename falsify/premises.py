"""Premises of the paper's goal guarantees that a scenario's goals can break.

Problem 1 asks every agent to reach its goal (1.3) while agents keep
``2 d_m`` apart and ``d_m`` from obstacles (1.1) and each team stays
connected within ``R_s`` (1.2).  The three can hold together at the end only
when the goal configuration itself is safe and connected; a scenario whose
goals are not is one where a goal-reaching or no-deadlock counterexample is
expected of any controller, and the campaign flags it rather than hiding it:

``goals-too-close``
    two goals closer than ``2 d_m + margin`` (the margin, by default
    ``goal_tolerance``, leaves room to stop at a goal beside a neighbour);
``goal-near-obstacle``
    a goal closer than ``d_m + margin`` to an obstacle;
``group-goals-disconnected``
    a group whose goals, as a proximity graph with edges ``<= R_s``, are not
    connected (some goal is farther than ``R_s`` from the rest).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

import reference
from reference.obstacles import distances
from reference.scenario import premise_slack

__all__ = ["PREMISE_MARGIN", "least_slack", "Premise", "BrokenPremise", "broken_premises"]

PREMISE_MARGIN = 0.02
"""Least slack (m) a generated, perturbed or shrunk scenario keeps from each precondition of Problem 1
(``reference.scenario.premise_slack``), so that a search does not end on the boundary of the premises,
where a violation is about the boundary rather than the controller."""


def least_slack(scenario: reference.Scenario) -> float:
    """The smallest of the scenario's slacks from Problem 1's preconditions (m; ``premise_slack``)."""
    return min(premise_slack(scenario).values())


class Premise(str, enum.Enum):
    GOALS_TOO_CLOSE = "goals-too-close"
    GOAL_NEAR_OBSTACLE = "goal-near-obstacle"
    GROUP_GOALS_DISCONNECTED = "group-goals-disconnected"


@dataclass(frozen=True)
class BrokenPremise:
    """One premise a scenario breaks, with the figures that show it."""

    premise: Premise
    detail: str

    def to_json(self) -> dict[str, str]:
        return {"premise": self.premise.value, "detail": self.detail}


def _connected(points: np.ndarray, radius: float) -> bool:
    """Whether the graph on ``points`` (n, 2) with edges ``<= radius`` is connected."""
    near = np.linalg.norm(points[:, None] - points[None], axis=-1) <= radius
    reached = np.zeros(len(points), bool)
    reached[0] = True
    while True:
        grown = reached | near[reached].any(axis=0)
        if (grown == reached).all():
            return bool(reached.all())
        reached = grown


def broken_premises(scenario: reference.Scenario, *, margin: float | None = None) -> tuple[BrokenPremise, ...]:
    """The goal premises (module docstring) that ``scenario`` breaks.

    Parameters
    ----------
    scenario : Scenario
    margin : float, optional
        Room beyond the safety distances, m (default ``params.goal_tolerance``).
    """
    p = scenario.params
    room = p.goal_tolerance if margin is None else margin
    goals = scenario.goals
    found = []
    if len(goals) > 1:
        gaps = np.linalg.norm(goals[:, None] - goals[None], axis=-1) + np.diag(np.full(len(goals), np.inf))
        i, j = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
        if gaps[i, j] < p.agent_clearance + room:
            found.append(BrokenPremise(Premise.GOALS_TOO_CLOSE,
                                       f"goals of agents {min(i, j)} and {max(i, j)} are {gaps[i, j]:.4g} m apart "
                                       f"(< 2 d_m + {room:g} = {p.agent_clearance + room:.4g} m)"))
    for k, obstacle in enumerate(scenario.obstacles):
        d = distances(obstacle, goals)
        a = int(np.argmin(d))
        if d[a] < p.obstacle_clearance + room:
            found.append(BrokenPremise(Premise.GOAL_NEAR_OBSTACLE,
                                       f"goal of agent {a} is {d[a]:.4g} m from obstacle {k} "
                                       f"(< d_m + {room:g} = {p.obstacle_clearance + room:.4g} m)"))
    for g in scenario.group_ids:
        members = scenario.group_members(g)
        if len(members) > 1 and not _connected(goals[members], p.sensing_radius):
            found.append(BrokenPremise(Premise.GROUP_GOALS_DISCONNECTED,
                                       f"goals of group {g} are not connected within R_s = {p.sensing_radius:g} m"))
    return tuple(found)
