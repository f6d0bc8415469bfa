"""The nominal go-to-goal controller: no safety, no connectivity.

It is the suite's known-unsafe baseline: a proportional law on distance and
heading error, v = k_v ||p_g - p|| cos(e), omega = k_omega e, where
e = wrap(atan2(y_g - y, x_g - x) - theta), clipped to the input bounds.
Agents drive straight through each other and through obstacles.
"""

from __future__ import annotations

import numpy as np

from .controller import Decision, State
from .dynamics import wrap_angle
from .scenario import Scenario

__all__ = ["NominalController"]


class NominalController:
    """Go-to-goal unicycle law ignoring every other agent and obstacle.

    Gains (``params.gains``): ``nominal_k_v`` (1/s, default 1.0) and
    ``nominal_k_omega`` (1/s, default 2.0).
    """

    name = "nominal"

    def __init__(self, scenario: Scenario) -> None:
        self.scenario = scenario
        p = scenario.params
        self.k_v = p.gain("nominal_k_v", 1.0)
        self.k_omega = p.gain("nominal_k_omega", 2.0)

    def step(self, state: State) -> Decision:
        goals = self.scenario.goals
        delta = goals - state.poses[:, :2]
        dist = np.linalg.norm(delta, axis=1)
        error = wrap_angle(np.arctan2(delta[:, 1], delta[:, 0]) - state.poses[:, 2])
        at_goal = dist <= self.scenario.params.goal_tolerance
        v = np.where(at_goal, 0.0, self.k_v * dist * np.cos(error))
        omega = np.where(at_goal, 0.0, self.k_omega * error)
        return Decision(controls=np.column_stack((v, omega)), goals=goals.copy())
