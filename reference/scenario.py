"""Scenarios: agents, goals, groups, obstacles and parameters (``scenario/1``).

A scenario is the input of Problem 1: initial poses, goal locations, the
groups whose graphs must stay connected, the stationary obstacles and the
parameters.  Loading validates Problem 1's preconditions (safe and connected
at t = 0) so that nothing downstream ever sees an invalid start.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import schemas
from .errors import ScenarioError
from .fields import vector
from .obstacles import Obstacle, distances, obstacle_from_json
from .params import Params

__all__ = ["SCHEMA", "SCHEMA_FILE", "Agent", "Scenario", "load_scenario", "premise_slack", "save_scenario",
           "scenario_from_json"]

SCHEMA = schemas.SCENARIO
SCHEMA_FILE = Path(__file__).with_name("scenario-1.schema.json")
"""The JSON Schema of ``scenario/1``; the loader checks more (its ``description`` says what)."""


@dataclass(frozen=True)
class Agent:
    """One unicycle: initial pose ``start`` = (x, y, theta) in (m, m, rad),
    ``goal`` = (x, y) in m, and the ``group`` whose connectivity it shares."""

    start: tuple[float, float, float]
    goal: tuple[float, float]
    group: int = 0

    def to_json(self) -> dict[str, Any]:
        return {"start": list(self.start), "goal": list(self.goal), "group": self.group}


@dataclass(frozen=True)
class Scenario:
    """An instance of Problem 1.

    Attributes
    ----------
    name : str
    params : Params
    agents : tuple[Agent, ...]
    obstacles : tuple[Obstacle, ...]
    """

    name: str
    params: Params
    agents: tuple[Agent, ...]
    obstacles: tuple[Obstacle, ...] = field(default_factory=tuple)

    def __post_init__(self) -> None:
        object.__setattr__(self, "agents", tuple(self.agents))
        object.__setattr__(self, "obstacles", tuple(self.obstacles))
        _validate(self)

    @property
    def n_agents(self) -> int:
        return len(self.agents)

    @cached_property
    def starts(self) -> np.ndarray:
        """Initial poses, shape (N, 3): x, y (m), theta (rad)."""
        return np.array([a.start for a in self.agents], dtype=float).reshape(-1, 3)

    @cached_property
    def goals(self) -> np.ndarray:
        """Goal positions p_gi, shape (N, 2), m."""
        return np.array([a.goal for a in self.agents], dtype=float).reshape(-1, 2)

    @cached_property
    def groups(self) -> np.ndarray:
        """Group index of each agent, shape (N,)."""
        return np.array([a.group for a in self.agents], dtype=int)

    @cached_property
    def group_ids(self) -> tuple[int, ...]:
        """The distinct groups, sorted."""
        return tuple(sorted(set(self.groups.tolist())))

    def group_members(self, group: int) -> np.ndarray:
        """Indices of the agents of ``group``, shape (n_g,)."""
        return np.flatnonzero(self.groups == group)

    def replace(self, **changes: Any) -> "Scenario":
        """A validated copy with ``changes`` applied."""
        import dataclasses

        return dataclasses.replace(self, **changes)

    def to_json(self) -> dict[str, Any]:
        """The ``scenario/1`` JSON object."""
        return {
            "schema": SCHEMA,
            "name": self.name,
            "params": self.params.to_json(),
            "agents": [a.to_json() for a in self.agents],
            "obstacles": [o.to_json() for o in self.obstacles],
        }

    def dumps(self) -> str:
        """JSON text; floats are written with ``repr`` so that loading is exact."""
        return json.dumps(self.to_json(), indent=2, allow_nan=False)


def _validate(s: Scenario) -> None:
    """Problem 1's preconditions and basic sanity; raises ScenarioError."""
    if not isinstance(s.name, str) or not s.name:
        raise ScenarioError(f"name: expected a non-empty string, got {s.name!r}")
    if not s.agents:
        raise ScenarioError("agents: expected at least one agent")
    p = s.params
    starts, goals = s.starts[:, :2], s.goals
    d_agents = np.linalg.norm(starts[:, None] - starts[None], axis=-1)
    np.fill_diagonal(d_agents, np.inf)
    i, j = np.unravel_index(np.argmin(d_agents), d_agents.shape)
    if d_agents[i, j] < p.agent_clearance:
        i, j = sorted((int(i), int(j)))
        raise ScenarioError(
            f"agents[{j}].start: {d_agents[i, j]:.4g} m from agents[{i}], closer than 2 d_m = "
            f"{p.agent_clearance:.4g} m"
        )
    d_goals = np.linalg.norm(goals[:, None] - goals[None], axis=-1)
    np.fill_diagonal(d_goals, np.inf)
    i, j = np.unravel_index(np.argmin(d_goals), d_goals.shape)
    if d_goals[i, j] < p.agent_clearance:
        i, j = sorted((int(i), int(j)))
        raise ScenarioError(
            f"agents[{j}].goal: {d_goals[i, j]:.4g} m from the goal of agents[{i}]; both cannot be "
            f"reached keeping 2 d_m = {p.agent_clearance:.4g} m"
        )
    for k, obstacle in enumerate(s.obstacles):
        d_start = distances(obstacle, starts)
        a = int(np.argmin(d_start))
        if d_start[a] < p.obstacle_clearance:
            raise ScenarioError(
                f"agents[{a}].start: {d_start[a]:.4g} m from obstacles[{k}], closer than d_m = "
                f"{p.obstacle_clearance:.4g} m"
            )
        d_goal = distances(obstacle, goals)
        a = int(np.argmin(d_goal))
        if d_goal[a] < p.obstacle_clearance:
            where = "inside" if d_goal[a] == 0 else f"{d_goal[a]:.4g} m from"
            raise ScenarioError(
                f"agents[{a}].goal: {where} obstacles[{k}]; goals must be at least d_m = "
                f"{p.obstacle_clearance:.4g} m from every obstacle"
            )
    for g in s.group_ids:
        members = s.group_members(g)
        unreached = _unreached(starts[members], p.sensing_radius)
        if unreached:
            raise ScenarioError(
                f"agents[{members[unreached[0]]}].group: group {g} is not connected at t = 0 "
                f"(no chain of agents within R_s = {p.sensing_radius:.4g} m reaches agents[{members[0]}])"
            )


def premise_slack(s: Scenario) -> dict[str, float]:
    """How far the scenario is from each of Problem 1's preconditions (m).

    Every value is >= 0 for a valid scenario (0: on the boundary the
    validator still admits); +inf where the precondition is void (one
    agent, no obstacle).

    Returns
    -------
    dict with keys
        ``agent_spacing`` (smallest start distance minus 2 d_m),
        ``goal_spacing`` (smallest goal distance minus 2 d_m),
        ``start_clearance``, ``goal_clearance`` (smallest distance of a start,
        a goal to an obstacle, minus d_m), ``group_connectivity`` (R_s minus
        the longest hop a group needs to be connected at t = 0: the longest
        edge of its minimum spanning tree).
    """
    p = s.params
    starts, goals = s.starts[:, :2], s.goals

    def spacing(points: np.ndarray) -> float:
        d = np.linalg.norm(points[:, None] - points[None], axis=-1)
        np.fill_diagonal(d, np.inf)
        return float(d.min()) - p.agent_clearance if len(points) > 1 else math.inf

    def clearance(points: np.ndarray) -> float:
        return min((float(distances(o, points).min()) for o in s.obstacles), default=math.inf) - p.obstacle_clearance

    hop = max((_bottleneck(starts[s.group_members(g)]) for g in s.group_ids), default=0.0)
    return {"agent_spacing": spacing(starts), "goal_spacing": spacing(goals), "start_clearance": clearance(starts),
            "goal_clearance": clearance(goals), "group_connectivity": p.sensing_radius - hop}


def _bottleneck(points: np.ndarray) -> float:
    """Longest edge of the Euclidean minimum spanning tree of ``points`` (Prim), 0 for one point."""
    n = len(points)
    if n < 2:
        return 0.0
    d = np.linalg.norm(points[:, None] - points[None], axis=-1)
    inside = np.zeros(n, dtype=bool)
    inside[0] = True
    best = d[0].copy()
    longest = 0.0
    for _ in range(n - 1):
        k = int(np.argmin(np.where(inside, np.inf, best)))
        longest = max(longest, float(best[k]))
        inside[k] = True
        best = np.minimum(best, d[k])
    return longest


def _unreached(points: np.ndarray, radius: float) -> list[int]:
    """Indices not reached from point 0 by hops of length <= radius (BFS)."""
    n = len(points)
    adjacent = np.linalg.norm(points[:, None] - points[None], axis=-1) <= radius
    seen = np.zeros(n, dtype=bool)
    seen[0] = True
    frontier = [0]
    while frontier:
        nxt = np.flatnonzero(adjacent[frontier].any(axis=0) & ~seen)
        seen[nxt] = True
        frontier = nxt.tolist()
    return np.flatnonzero(~seen).tolist()


def _agent_from_json(data: Any, where: str) -> Agent:
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{where}: expected an object, got {type(data).__name__}")
    for name in ("start", "goal"):
        if name not in data:
            raise ScenarioError(f"{where}.{name}: missing")
    extra = sorted(set(data) - {"start", "goal", "group"})
    if extra:
        raise ScenarioError(f"{where}.{extra[0]}: unknown field (known: start, goal, group)")
    group = data.get("group", 0)
    if isinstance(group, float) and group.is_integer():
        group = int(group)  # JSON has one number type: 2.0 is the integer 2 (as for max_steps)
    if isinstance(group, bool) or not isinstance(group, int) or group < 0:
        raise ScenarioError(f"{where}.group: expected a non-negative integer, got {group!r}")
    start = vector(f"{where}.start", data["start"], 3, "x, y, theta")
    goal = vector(f"{where}.goal", data["goal"], 2, "x, y")
    return Agent(start, goal, group)  # type: ignore[arg-type]


def scenario_from_json(data: Any, source: str | None = None) -> Scenario:
    """Build and validate a scenario from a parsed ``scenario/1`` object.

    Raises
    ------
    ScenarioError
        Naming ``source``, the field and the problem.
    """
    try:
        if not isinstance(data, Mapping):
            raise ScenarioError(f"top level: expected an object, got {type(data).__name__}")
        if data.get("schema") != SCHEMA:
            raise ScenarioError(f"schema: expected {SCHEMA!r}, got {data.get('schema')!r}")
        extra = sorted(set(data) - {"schema", "name", "params", "agents", "obstacles"})
        if extra:
            raise ScenarioError(f"{extra[0]}: unknown field")
        for name in ("name", "agents"):
            if name not in data:
                raise ScenarioError(f"{name}: missing")
        agents_raw = data["agents"]
        if not isinstance(agents_raw, list):
            raise ScenarioError(f"agents: expected a list, got {type(agents_raw).__name__}")
        obstacles_raw = data.get("obstacles", [])
        if not isinstance(obstacles_raw, list):
            raise ScenarioError(f"obstacles: expected a list, got {type(obstacles_raw).__name__}")
        return Scenario(
            name=data["name"],
            params=Params.from_json(data.get("params", {})),
            agents=tuple(_agent_from_json(a, f"agents[{k}]") for k, a in enumerate(agents_raw)),
            obstacles=tuple(obstacle_from_json(o, f"obstacles[{k}]") for k, o in enumerate(obstacles_raw)),
        )
    except ScenarioError as exc:
        if source is None or exc.source is not None:
            raise
        raise ScenarioError(exc.detail, source) from None


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises
    ------
    ScenarioError
        When the file is missing, unreadable, not JSON, or invalid.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ScenarioError(f"cannot read: {exc.strerror}", str(path)) from None
    except UnicodeDecodeError:
        raise ScenarioError("not a UTF-8 text file", str(path)) from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"not JSON: {exc.msg} at line {exc.lineno} column {exc.colno}", str(path)) from None
    return scenario_from_json(data, str(path))


def save_scenario(scenario: Scenario, path: str | Path) -> None:
    """Write ``scenario`` as a ``scenario/1`` file."""
    Path(path).write_text(scenario.dumps() + "\n", encoding="utf-8")
