"""Scenario families for the falsifier (public: compose them in your own tests).

Every strategy yields *valid* scenarios -- Problem 1's preconditions hold:
agents at least 2 d_m apart and d_m from obstacles, goals outside obstacles,
each group connected within R_s at t = 0 -- because candidates that fail
``reference.Scenario`` validation are rejected.  They also keep
``PREMISE_MARGIN`` (2 cm) from each of these limits
(``reference.scenario.premise_slack``: goals not exactly 2 d_m apart, a
group not connected by a hop of exactly R_s), so that shrinking does not
end on the boundary of the premises, where a violation is about the
boundary rather than the controller; the built-in scenarios perturbed by
``perturbed-builtin`` keep it too.  Counts are drawn as small
integers and coordinates on grids (``primitives``), so that shrinking goes
toward fewer agents, fewer obstacles and rounder numbers.

Families:

``open-field``
    A cluster of agents on a jittered lattice with goals scattered across an
    open field; one or two groups.
``obstacle-field``
    The same with 1-4 random convex obstacles (circles, boxes, polygons)
    between the cluster and the goals.
``perturbed-builtin``
    A built-in scenario (``apartment`` or ``crossing`` by default) with its
    starts, headings and obstacles perturbed by up to about 0.1 m / 0.2 rad.
``head-on``
    Pairs of agents swapping places along parallel lines, with a tiny
    lateral offset: the symmetric configuration known to trap CBF-QPs.
``antipodal``
    Agents on a circle, each going to the antipodal point.
``doorway``
    A wall with one gap between a cluster and its goals.
``facing-obstacle``
    Agents in a row facing a disc's centre, goals mirrored behind the disc.
``turn-around``
    Agents facing away from their goals, exactly or to within a few
    milliradians: the heading error sits at its wrap-around, +-pi (A15).
``disc-ahead``
    The situation of the paper's Fig. 2: a group of 3-5 agents abreast,
    heading straight at a disc of radius 0.2-0.5 m in its way, goals in the
    same formation beyond the disc.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np
from hypothesis import reject
from hypothesis import strategies as st

import reference
from reference import Agent, Box, Circle, Params, Polygon, Scenario, ScenarioError
from ...premises import PREMISE_MARGIN, least_slack
from .primitives import headings, lengths, points

__all__ = [
    "PREMISE_MARGIN",
    "FAMILIES",
    "family_names",
    "scenarios",
    "open_fields",
    "obstacle_fields",
    "perturbed_builtins",
    "head_on_swaps",
    "antipodal_circles",
    "doorways",
    "obstacles_facing",
    "turn_arounds",
    "discs_ahead",
]

DEFAULT_STEPS = 300
def _build(name: str, agents: Sequence[Agent], obstacles: Sequence = (), *, max_steps: int, params: Params | None = None) -> Scenario:
    """A validated scenario with ``PREMISE_MARGIN`` of slack, or a hypothesis rejection of the candidate."""
    try:
        scenario = Scenario(name, (params or Params()).replace(max_steps=max_steps), tuple(agents), tuple(obstacles))
    except ScenarioError:
        reject()
        raise AssertionError("unreachable")  # reject() raises
    if least_slack(scenario) < PREMISE_MARGIN:
        reject()
    return scenario


def _heading_to(start: tuple[float, float], goal: tuple[float, float]) -> float:
    return math.atan2(goal[1] - start[1], goal[0] - start[0])


@st.composite
def _cluster(draw, n: int, *, spacing: st.SearchStrategy[float]) -> list[tuple[float, float]]:
    """n positions on a jittered square lattice around the origin (connected)."""
    s = draw(spacing)
    cols = max(1, math.ceil(math.sqrt(n)))
    jitter = lengths(min_value=-0.04, max_value=0.04)
    out = []
    for k in range(n):
        out.append((round((k % cols) * s + draw(jitter), 10), round((k // cols) * s + draw(jitter), 10)))
    return out


@st.composite
def open_fields(draw, *, min_agents: int = 2, max_agents: int = 6, max_groups: int = 2,
                max_steps: int = DEFAULT_STEPS) -> Scenario:
    """Agents in an open field: a start cluster, goals scattered up to 3 m away."""
    n = draw(st.integers(min_agents, max_agents))
    starts = draw(_cluster(n, spacing=lengths(min_value=0.3, max_value=0.6, resolution=0.05)))
    groups = sorted(draw(st.lists(st.integers(0, max_groups - 1), min_size=n, max_size=n)))
    # each goal an offset from its start: it shrinks toward the start, where the goals keep the
    # starts' spacing (independent goal points shrink onto one point, which the premises refuse)
    offset = st.integers(-30, 60).map(lambda k: round(k * 0.05, 10))
    goals = [(round(x + draw(offset), 10), round(y + draw(offset), 10)) for x, y in starts]
    head = headings()
    agents = [Agent((x, y, draw(st.one_of(st.just(_heading_to((x, y), g)), head))), g, grp)
              for (x, y), g, grp in zip(starts, goals, groups)]
    return _build("open-field", agents, max_steps=max_steps)


def _obstacles(max_obstacles: int) -> st.SearchStrategy[list]:
    center = points(min_coord=0.2, max_coord=2.2, resolution=0.05)
    size = lengths(min_value=0.1, max_value=0.6, resolution=0.05)
    circle = st.builds(lambda c, r: Circle(c, r), center, size)
    box = st.builds(lambda c, w, h: Box((c[0] - w / 2, c[1] - h / 2), (c[0] + w / 2, c[1] + h / 2)), center, size, size)
    polygon = st.builds(
        lambda c, r, k, phase: Polygon(tuple((round(c[0] + r * math.cos(2 * math.pi * (i + phase / 8) / k), 10),
                                              round(c[1] + r * math.sin(2 * math.pi * (i + phase / 8) / k), 10))
                                             for i in range(k))),
        center, size, st.integers(3, 6), st.integers(0, 7),
    )
    return st.lists(st.one_of(circle, box, polygon), min_size=1, max_size=max_obstacles)


@st.composite
def obstacle_fields(draw, *, min_agents: int = 2, max_agents: int = 6, max_obstacles: int = 4,
                    max_steps: int = DEFAULT_STEPS) -> Scenario:
    """An open field with 1-``max_obstacles`` convex obstacles between cluster and goals."""
    base = draw(open_fields(min_agents=min_agents, max_agents=max_agents, max_steps=max_steps))
    obstacles = draw(_obstacles(max_obstacles))
    return _build("obstacle-field", base.agents, obstacles, max_steps=max_steps)


def _shift(obstacle, dx: float, dy: float):
    if isinstance(obstacle, Circle):
        return Circle((obstacle.center[0] + dx, obstacle.center[1] + dy), obstacle.radius)
    if isinstance(obstacle, Box):
        return Box((obstacle.min[0] + dx, obstacle.min[1] + dy), (obstacle.max[0] + dx, obstacle.max[1] + dy))
    return Polygon(tuple((x + dx, y + dy) for x, y in obstacle.vertices))


@st.composite
def perturbed_builtins(draw, *, names: Sequence[str] = ("apartment", "crossing"), max_shift: float = 0.1,
                       max_steps: int | None = None) -> Scenario:
    """A built-in scenario with starts, headings and obstacle positions perturbed.

    Shrinks toward the unperturbed scenario.  Walls of the room (boxes
    touching the bounding box of all obstacles) are not moved.
    """
    base = reference.builtin_scenario(draw(st.sampled_from(list(names))))
    shift = lengths(min_value=-max_shift, max_value=max_shift)
    turn = st.integers(-200, 200).map(lambda k: k / 1000)
    agents = []
    for a in base.agents:
        x, y, th = a.start
        agents.append(Agent((round(x + draw(shift), 10), round(y + draw(shift), 10), th + draw(turn)), a.goal, a.group))
    obstacles = [_shift(o, draw(shift), draw(shift)) if draw(st.booleans()) else o for o in base.obstacles]
    return _build(f"perturbed-{base.name}", agents, obstacles, max_steps=max_steps or base.params.max_steps,
                  params=base.params)


@st.composite
def head_on_swaps(draw, *, min_pairs: int = 1, max_pairs: int = 2, max_steps: int = DEFAULT_STEPS) -> Scenario:
    """Pairs swapping places along parallel lines 1-1.6 m long (one group per side)."""
    pairs = draw(st.integers(min_pairs, max_pairs))
    half = draw(lengths(min_value=0.5, max_value=0.8, resolution=0.05))
    gap = draw(lengths(min_value=0.3, max_value=0.6, resolution=0.05))
    offset = draw(lengths(min_value=0.0, max_value=0.02, resolution=0.001))
    agents = []
    for k in range(pairs):
        y = k * gap
        agents.append(Agent((-half, y, 0.0), (half, y + offset), 0))
        agents.append(Agent((half, y + offset, math.pi), (-half, y), 1 if pairs > 1 else 0))
    return _build("head-on", agents, max_steps=max_steps)


@st.composite
def antipodal_circles(draw, *, min_agents: int = 3, max_agents: int = 6, max_steps: int = DEFAULT_STEPS) -> Scenario:
    """n agents on a circle of radius 0.4-0.8 m, each going to the antipodal point."""
    n = draw(st.integers(min_agents, max_agents))
    r = draw(lengths(min_value=0.4, max_value=0.8, resolution=0.05))
    phase = draw(st.integers(0, 7)) * math.pi / (4 * n)
    agents = []
    for k in range(n):
        a = phase + 2 * math.pi * k / n
        start = (round(r * math.cos(a), 10), round(r * math.sin(a), 10))
        goal = (-start[0], -start[1])
        agents.append(Agent((*start, _heading_to(start, goal)), goal, 0))
    return _build("antipodal", agents, max_steps=max_steps)


@st.composite
def doorways(draw, *, min_agents: int = 2, max_agents: int = 5, max_steps: int = DEFAULT_STEPS) -> Scenario:
    """A wall at x = 1 with one gap of width 0.3-1.0 m; cluster left, goals right."""
    n = draw(st.integers(min_agents, max_agents))
    starts = draw(_cluster(n, spacing=lengths(min_value=0.3, max_value=0.5, resolution=0.05)))
    width = draw(lengths(min_value=0.3, max_value=1.0, resolution=0.05))
    centre = draw(lengths(min_value=-0.3, max_value=0.6, resolution=0.05))
    wall = (Box((1.0, centre + width / 2), (1.1, 2.5)), Box((1.0, -1.5), (1.1, centre - width / 2)))
    agents = [Agent((x, y, 0.0), (x + 2.0, y), 0) for x, y in starts]
    return _build("doorway", agents, wall, max_steps=max_steps)


@st.composite
def obstacles_facing(draw, *, min_agents: int = 1, max_agents: int = 4, max_steps: int = DEFAULT_STEPS) -> Scenario:
    """Agents in a column at x = 0 facing a disc at x = 1.2; goals mirrored behind it."""
    n = draw(st.integers(min_agents, max_agents))
    spacing = draw(lengths(min_value=0.25, max_value=0.4, resolution=0.05))
    radius = draw(lengths(min_value=0.2, max_value=0.5, resolution=0.05))
    ys = [round((k - (n - 1) / 2) * spacing, 10) for k in range(n)]
    agents = [Agent((0.0, y, 0.0), (2.4, y), 0) for y in ys]
    return _build("facing-obstacle", agents, (Circle((1.2, 0.0), radius),), max_steps=max_steps)


@st.composite
def turn_arounds(draw, *, min_agents: int = 1, max_agents: int = 4, max_steps: int = DEFAULT_STEPS) -> Scenario:
    """A cluster whose agents each face away from their goal, 1-3 m behind them, up to +-5 mrad off."""
    n = draw(st.integers(min_agents, max_agents))
    starts = draw(_cluster(n, spacing=lengths(min_value=0.3, max_value=0.6, resolution=0.05)))
    agents = []
    for x, y in starts:
        bearing = draw(st.integers(0, 15)) * math.pi / 8
        distance = draw(lengths(min_value=1.0, max_value=3.0, resolution=0.25))
        goal = (round(x + distance * math.cos(bearing), 10), round(y + distance * math.sin(bearing), 10))
        off = draw(st.integers(-10, 10)) * 0.0005          # shrinks toward the exact reversal
        agents.append(Agent((x, y, float(reference.wrap_angle(_heading_to((x, y), goal) + math.pi + off))), goal, 0))
    return _build("turn-around", agents, max_steps=max_steps)


@st.composite
def discs_ahead(draw, *, min_agents: int = 3, max_agents: int = 5, max_steps: int = DEFAULT_STEPS) -> Scenario:
    """A group of 3-5 abreast heading straight at a disc of radius 0.2-0.5 m in its way (Fig. 2).

    The group is at x = 0 heading +x, the disc 0.8-2 m ahead and centred on
    the group to within 0.1 m; the goals keep the formation 1-2 m beyond it.
    """
    n = draw(st.integers(min_agents, max_agents))
    spacing = draw(lengths(min_value=0.3, max_value=0.5, resolution=0.05))
    radius = draw(lengths(min_value=0.2, max_value=0.5, resolution=0.05))
    ahead = draw(lengths(min_value=0.8, max_value=2.0, resolution=0.1))
    beyond = draw(lengths(min_value=1.0, max_value=2.0, resolution=0.1))
    lateral = draw(lengths(min_value=-0.1, max_value=0.1, resolution=0.02))
    ys = [round((k - (n - 1) / 2) * spacing, 10) for k in range(n)]
    goal_x = round(ahead + radius + beyond, 10)
    agents = [Agent((0.0, y, 0.0), (goal_x, y), 0) for y in ys]
    return _build("disc-ahead", agents, (Circle((ahead, lateral), radius),), max_steps=max_steps)


FAMILIES: dict[str, Callable[..., st.SearchStrategy[Scenario]]] = {
    "open-field": open_fields,
    "obstacle-field": obstacle_fields,
    "perturbed-builtin": perturbed_builtins,
    "head-on": head_on_swaps,
    "antipodal": antipodal_circles,
    "doorway": doorways,
    "facing-obstacle": obstacles_facing,
    "turn-around": turn_arounds,
    "disc-ahead": discs_ahead,
}


def family_names() -> tuple[str, ...]:
    """Names of the scenario families."""
    return tuple(FAMILIES)


def scenarios(*, families: Sequence[str] | None = None, max_steps: int | None = None) -> st.SearchStrategy[Scenario]:
    """Scenarios from the given families (all by default).

    Parameters
    ----------
    families : sequence of str, optional
        Names from :data:`FAMILIES`.
    max_steps : int, optional
        Override of each family's default simulation length.
    """
    names = list(families or FAMILIES)
    unknown = [n for n in names if n not in FAMILIES]
    if unknown:
        raise ValueError(f"unknown scenario family {unknown[0]!r} (known: {', '.join(FAMILIES)})")
    kwargs = {} if max_steps is None else {"max_steps": max_steps}
    return st.one_of(*(FAMILIES[n](**kwargs) for n in names))
