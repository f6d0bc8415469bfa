"""Simulation and controller parameters of a scenario (the ``params`` object).

Values the paper states (Sec. IV): sensing radius ``R = 1.7``, safety
distance ``r = d_m = 0.1`` and ``dt = 0.1``.  Every other value is an
assumption documented in ``docs/formalization.md``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Mapping

from .errors import ScenarioError
from .fields import number

__all__ = ["Params"]


@dataclass(frozen=True)
class Params:
    """Parameters shared by the simulator, the controllers and the properties.

    Attributes
    ----------
    dt : float
        Sampling period in s; the input is held constant over each period.
    sensing_radius : float
        R_s in m: agents and obstacles within it are sensed, agents within it
        are neighbours (Sec. II).
    safety_distance : float
        d_m in m: agents keep ``2 d_m`` from each other and ``d_m`` from
        obstacles (Problem 1.1): :attr:`agent_clearance` and
        :attr:`obstacle_clearance`.
    v_max, omega_max : float
        Input bounds ``|v| <= v_max`` (m/s) and ``|omega| <= omega_max``
        (rad/s), the set ``A_u u <= b_u`` of (3j).
    u_min : float
        Average-speed threshold in m/s that triggers Algorithm 1.
    d_min : float
        Agents at least this far (m) from their goals get temporary goals.
    goal_tolerance : float
        An agent within this distance (m) of its goal has reached it.
    max_steps : int
        Default simulation length in steps.
    gains : Mapping[str, float]
        Controller gains by name (see ``docs/formalization.md``); unknown
        names are kept so that other implementations can carry their own.
    """

    dt: float = 0.1
    sensing_radius: float = 1.7
    safety_distance: float = 0.1
    v_max: float = 0.3
    omega_max: float = 2.0
    u_min: float = 0.02
    d_min: float = 0.3
    goal_tolerance: float = 0.05
    max_steps: int = 1500
    gains: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name == "gains":
                continue
            value = getattr(self, f.name)
            if f.name == "max_steps":
                if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                    raise ScenarioError(f"params.max_steps: expected a positive integer, got {value!r}")
                continue
            _check_positive(f"params.{f.name}", value)
        if not isinstance(self.gains, Mapping):
            raise ScenarioError(f"params.gains: expected an object, got {type(self.gains).__name__}")
        clean = {}
        for name, value in self.gains.items():
            if not isinstance(name, str):
                raise ScenarioError(f"params.gains: key {name!r} is not a string")
            clean[name] = number(f"params.gains.{name}", value)
        object.__setattr__(self, "gains", dict(sorted(clean.items())))

    @property
    def agent_clearance(self) -> float:
        """``2 d_m`` (m): the distance two agents keep, ``||p_i - p_j|| >= 2 d_m`` (Problem 1.1, A3).

        With :meth:`agent_clearance_for`, the one place outside the
        ``properties`` package (the independent oracle, which derives it
        itself) and the QP assemblies of ``reference.qp`` (which derive it
        themselves on purpose) where the agents' safety distance is formed
        from ``safety_distance``.
        """
        return self.agent_clearance_for(self.safety_distance)

    @property
    def obstacle_clearance(self) -> float:
        """``d_m`` (m): the distance an agent keeps from every obstacle,
        ``dist(p_i, O_l) >= d_m`` (Problem 1.1; the barrier's ``r_obs = d_m``, A2)."""
        return self.obstacle_clearance_for(self.safety_distance)

    @staticmethod
    def agent_clearance_for(safety_distance: float) -> float:
        """:attr:`agent_clearance` (m) for the safety distance d_m = ``safety_distance`` (m),
        where only d_m is at hand (the barriers of QP (3))."""
        return 2 * safety_distance

    @staticmethod
    def obstacle_clearance_for(safety_distance: float) -> float:
        """:attr:`obstacle_clearance` (m) for the safety distance d_m = ``safety_distance`` (m)."""
        return safety_distance

    def gain(self, name: str, default: float) -> float:
        """The gain ``name``, or ``default`` when the scenario does not set it."""
        return float(self.gains.get(name, default))

    def replace(self, **changes: Any) -> "Params":
        """A copy with ``changes`` applied (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_json(self) -> dict[str, Any]:
        """The ``params`` object of the ``scenario/1`` format."""
        out: dict[str, Any] = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["gains"] = dict(self.gains)
        return out

    @classmethod
    def from_json(cls, data: Any, where: str = "params") -> "Params":
        """Parse and validate a ``params`` object; missing fields take defaults."""
        if not isinstance(data, Mapping):
            raise ScenarioError(f"{where}: expected an object, got {type(data).__name__}")
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ScenarioError(f"{where}.{unknown[0]}: unknown parameter (known: {', '.join(sorted(known))})")
        kwargs: dict[str, Any] = {}
        for name, value in data.items():
            if name == "max_steps":
                if isinstance(value, float) and value.is_integer():
                    value = int(value)
                kwargs[name] = value
            elif name == "gains":
                kwargs[name] = value
            else:
                kwargs[name] = number(f"{where}.{name}", value)
        return cls(**kwargs)


def _check_positive(where: str, value: Any) -> float:
    value = number(where, value)
    if value <= 0:
        raise ScenarioError(f"{where}: expected a positive number, got {value!r}")
    return value
