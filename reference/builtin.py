"""The built-in scenarios after Sec. IV of the paper (``docs/scenarios.md``).

Geometry is in metres; every scenario uses the paper's R_s = 1.7, d_m = 0.1
and dt = 0.1.  Initial headings point from each agent toward its goal.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .errors import ScenarioError
from .obstacles import Box, Circle, Obstacle
from .params import Params
from .scenario import Agent, Scenario

__all__ = ["BUILTIN_SCENARIOS", "builtin_scenario", "builtin_names"]


def _agents(starts: np.ndarray, goals: np.ndarray, groups: np.ndarray) -> tuple[Agent, ...]:
    out = []
    for (x, y), (gx, gy), g in zip(starts, goals, groups):
        heading = math.atan2(gy - y, gx - x)
        out.append(Agent((float(x), float(y), heading), (float(gx), float(gy)), int(g)))
    return tuple(out)


def _walls(lo: float, hi: float, thickness: float) -> tuple[Box, ...]:
    """Four boxes enclosing the square [lo, hi]^2 from outside."""
    return (
        Box((lo - thickness, lo - thickness), (lo, hi + thickness)),
        Box((hi, lo - thickness), (hi + thickness, hi + thickness)),
        Box((lo, lo - thickness), (hi, lo)),
        Box((lo, hi), (hi, hi + thickness)),
    )


def apartment() -> Scenario:
    """5 agents, one group, a walled room with a central block and internal walls.

    After the authors' 5-agent room, scaled by 0.7: the room is
    [-2.1, 2.1]^2, the block [-0.35, 0.35]^2.  A wall running from the
    block to the right wall seals the straight route under the block, so
    the team has to go around its left side (Figs. 2, 3).  The fifth
    agent starts at y = -1.8 instead of -1.9 (before scaling): at -1.9 it
    would be 0.198 m from agents 2 and 3, inside 2 d_m = 0.2.
    """
    scale = 0.7
    starts = scale * np.array([[-2.5, -2.5], [-2.1, -2.5], [-2.5, -2.1], [-2.1, -2.1], [-2.3, -1.8]])
    goals = starts + scale * np.array([4.2, 3.0])
    goals[[0, 2]] = goals[[2, 0]]
    obstacles: tuple[Obstacle, ...] = (
        *_walls(-2.1, 2.1, 0.1),
        Box((-0.35, -0.35), (0.35, 0.35)),
        Box((0.35, -0.35), (2.1, -0.25)),
        Box((-1.05, 0.9), (-0.95, 2.1)),
    )
    return Scenario("apartment", Params(max_steps=1500), _agents(starts, goals, np.zeros(5, int)), obstacles)


def crossing() -> Scenario:
    """10 agents, two groups of 5 crossing diagonally between two discs (Fig. 4)."""
    formation = np.array([[0.0, 0.0], [0.3, 0.0], [-0.3, 0.0], [0.0, 0.3], [0.0, -0.3]])
    left, right = np.array([-2.2, -2.2]), np.array([2.2, -2.2])
    starts = np.vstack((left + formation, right + formation))
    goals = np.vstack((-left + formation, -right + formation))
    groups = np.repeat([0, 1], 5)
    obstacles = (Circle((-0.9, 0.0), 0.5), Circle((0.9, 0.0), 0.5))
    return Scenario("crossing", Params(max_steps=1500), _agents(starts, goals, groups), obstacles)


def narrow() -> Scenario:
    """24 agents, four groups of 6 swapping corners through a cross of passages (Fig. 5).

    After the authors' four 5 x 5 squares at (+-4.5, +-4.5), scaled by 0.25:
    squares of side 1.25 centred at (+-1.125, +-1.125), leaving passages 1 m
    wide; each group on a 3 x 2 grid (spacing 0.3) near its corner.
    """
    grid = np.array([[dx, dy] for dy in (-0.15, 0.15) for dx in (-0.3, 0.0, 0.3)])
    corners = np.array([[-2.3, -2.3], [2.3, -2.3], [2.3, 2.3], [-2.3, 2.3]])
    starts = np.vstack([c + grid for c in corners])
    goals = np.vstack([corners[(g + 2) % 4] + grid for g in range(4)])
    groups = np.repeat(np.arange(4), 6)
    obstacles = tuple(
        Box((cx - 0.625, cy - 0.625), (cx + 0.625, cy + 0.625)) for cx in (-1.125, 1.125) for cy in (-1.125, 1.125)
    )
    return Scenario("narrow", Params(max_steps=2000), _agents(starts, goals, groups), obstacles)


BUILTIN_SCENARIOS: dict[str, Callable[[], Scenario]] = {
    "apartment": apartment,
    "crossing": crossing,
    "narrow": narrow,
}


def builtin_names() -> tuple[str, ...]:
    """Names of the built-in scenarios."""
    return tuple(BUILTIN_SCENARIOS)


def builtin_scenario(name: str) -> Scenario:
    """The built-in scenario ``name``.

    Raises
    ------
    ScenarioError
        For an unknown name, listing the known ones.
    """
    try:
        return BUILTIN_SCENARIOS[name]()
    except KeyError:
        raise ScenarioError(f"unknown built-in scenario {name!r} (known: {', '.join(BUILTIN_SCENARIOS)})") from None
