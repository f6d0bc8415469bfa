"""An example controller plug-in: message-passing robots behind the
``factory(scenario) -> controller`` interface that ``falsify gate`` calls."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import reference

__all__ = ["Pose2D", "Twist", "AdapterController", "make_controller"]


@dataclass(frozen=True)
class Pose2D:
    """A robot's pose as a message: x, y (m), theta (rad)."""

    x: float
    y: float
    theta: float


@dataclass(frozen=True)
class Twist:
    """A velocity command: linear (m/s) and angular (rad/s)."""

    linear: float
    angular: float


class AdapterController:
    """Converts the suite's state into per-robot messages and back.

    Parameters
    ----------
    scenario : reference.Scenario
    kind : str
        The compute stack behind the adapter (a built-in controller name).
    solver : str
        Its QP solver.
    """

    def __init__(self, scenario: reference.Scenario, kind: str = "cbfqp", solver: str = "osqp") -> None:
        self.scenario = scenario
        self._compute = reference.make_controller(kind, scenario, solver=solver)

    def step(self, state: reference.State) -> reference.Decision:
        poses = [Pose2D(*map(float, p)) for p in state.poses]
        commands = [Twist(*map(float, u)) for u in state.controls]
        twists = self._publish(state.step, state.t, poses, commands)
        return reference.Decision(controls=np.array([[t.linear, t.angular] for t in twists]))

    def _publish(self, step: int, t: float, poses: list[Pose2D], last: list[Twist]) -> list[Twist]:
        observed = reference.State(step, t, np.array([[p.x, p.y, p.theta] for p in poses]),
                                   np.array([[c.linear, c.angular] for c in last]))
        controls = self._compute.step(observed).controls
        return [Twist(float(v), float(w)) for v, w in controls]


def make_controller(scenario: reference.Scenario) -> AdapterController:
    """The plug-in factory: ``falsify gate --controller adapter_controller:make_controller``."""
    return AdapterController(scenario)
