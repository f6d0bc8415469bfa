"""The built-in scenarios after Sec. IV of the paper (``docs/scenarios.md``).

Geometry is in metres; every scenario uses the paper's R_s = 1.7, d_m = 0.1
and dt = 0.1.  Initial headings point from each agent toward its goal.

``apartment`` and ``narrow`` take their coordinates from the authors' public
code (repository MIT-REALM/LLM_gcbfplus, file
``gcbfplus/env/single_integrator.py``): ``SingleIntegrator.reset_box_original``
and ``SingleIntegrator.reset_corners``.  That code places rectangles by centre,
width and height, scales everything about the origin and then shifts it into
its [0, area]^2 state box; the shift is dropped here, so every scenario is
centred at the origin.  ``crossing`` follows the paper's sentence (no public
coordinates exist).  The earlier, invented versions stay available as
variants: ``apartment-sealed``, ``crossing-discs`` and ``narrow-wide``.
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

import numpy as np

from .errors import ScenarioError
from .obstacles import Box, Circle, Obstacle
from .params import Params
from .scenario import Agent, Scenario

__all__ = ["BUILTIN_SCENARIOS", "PAPER_SCENARIOS", "builtin_scenario", "builtin_names"]

# --- the authors' data, before their scaling (MIT-REALM/LLM_gcbfplus,
# gcbfplus/env/single_integrator.py); rectangles are (centre x, centre y, width, height).

# SingleIntegrator.reset_box_original: starts, goals = starts + offset with the
# goals of agents 0 and 2 swapped, 14 rectangles, scale 0.7, then goals +0.3 m in x.
APARTMENT_STARTS = ((-2.5, -2.5), (-2.1, -2.5), (-2.5, -2.1), (-2.1, -2.1), (-2.3, -1.9))
APARTMENT_GOAL_OFFSET = (4.2, 3.0)
APARTMENT_SCALE = 0.7
APARTMENT_GOAL_SHIFT_X = 0.3
APARTMENT_RECTANGLES = (
    (-3.0, 0.0, 0.2, 6.0), (0.0, 3.0, 6.0, 0.2), (3.0, 0.0, 0.2, 6.0), (0.0, -3.0, 6.0, 0.2),  # 6 x 6 room
    (-1.2, -2.25, 0.2, 1.5),                                                                    # start-room wall
    (1.6, 0.6, 0.2, 1.2), (2.3, 0.0, 1.4, 0.2),                                                 # goal pocket
    (-2.0, 2.25, 0.2, 1.5), (-0.5, 2.25, 0.2, 1.5), (-1.25, 1.5, 1.5, 0.2),                     # closed room
    (-0.5, 0.0, 0.2, 1.0), (0.0, 0.5, 1.0, 0.2), (0.5, 0.0, 0.2, 1.0), (0.0, -0.5, 1.0, 0.2),  # 1 x 1 block
)

# SingleIntegrator.reset_corners: four blocks of 6 agents (3 x 2 grids, spacing
# 0.9) beyond the corners of four hollow 5 x 5 squares with walls 0.7 thick;
# goals = -starts (each block swaps with the diagonally opposite one); the code scales by 0.2.
NARROW_GRID_X = (8.0, 8.9, 9.8)
NARROW_GRID_Y = (8.0, 8.9)
NARROW_CORNERS = ((1, 1), (-1, -1), (-1, 1), (1, -1))  # agent blocks 0-5, 6-11, 12-17, 18-23
NARROW_SQUARE_CENTRES = ((-4.5, -4.5), (4.5, 4.5), (-4.5, 4.5), (4.5, -4.5))
NARROW_SQUARE_SIDE = 5.0
NARROW_WALL = 0.7

# --- adaptations to Problem 1's preconditions with d_m = 0.1 (docs/scenarios.md)

# At scale 0.7 agent 4 is 0.198 m from agents 2 and 3 at the start and from
# their goals at the end (< 2 d_m = 0.2): both move 1 cm up (0.205 m apart).
APARTMENT_AGENT4_LIFT = 0.01
# At the authors' 0.2 the grid spacing is 0.18 m < 2 d_m; 0.25 is the smallest
# multiple of 0.05 above 2 d_m / 0.9 = 0.222 (spacing 0.225 m, passages 0.825 m).
NARROW_SCALE = 0.25


def _agents(starts: np.ndarray, goals: np.ndarray, groups: np.ndarray) -> tuple[Agent, ...]:
    out = []
    for (x, y), (gx, gy), g in zip(starts, goals, groups):
        heading = math.atan2(gy - y, gx - x)
        out.append(Agent((float(x), float(y), heading), (float(gx), float(gy)), int(g)))
    return tuple(out)


def _rectangles(rows: Sequence[tuple[float, float, float, float]], scale: float) -> tuple[Box, ...]:
    """Boxes from (centre x, centre y, width, height) rows, scaled about the origin."""
    return tuple(Box((scale * (cx - w / 2), scale * (cy - h / 2)), (scale * (cx + w / 2), scale * (cy + h / 2)))
                 for cx, cy, w, h in rows)


def _hollow_square(cx: float, cy: float, side: float, wall: float) -> tuple[tuple[float, float, float, float], ...]:
    """Four wall rectangles centred on the sides of a ``side`` x ``side`` square."""
    half = side / 2
    return ((cx - half, cy, wall, side), (cx, cy - half, side, wall),
            (cx + half, cy, wall, side), (cx, cy + half, side, wall))


def apartment() -> Scenario:
    """5 agents, one group, the authors' walled apartment: a start room, a central block, a goal pocket.

    MIT-REALM/LLM_gcbfplus ``reset_box_original`` without its +2.2 shift:
    the room is [-2.03, 2.03]^2 inside 0.14 m walls; agent 4 starts (and
    ends) 1 cm higher than there to keep 2 d_m from agents 2 and 3.
    """
    s = APARTMENT_SCALE
    raw = np.array(APARTMENT_STARTS)
    raw_goals = raw + APARTMENT_GOAL_OFFSET
    raw_goals[[0, 2]] = raw_goals[[2, 0]]
    starts = s * raw
    goals = s * raw_goals + (APARTMENT_GOAL_SHIFT_X, 0.0)
    starts[4, 1] += APARTMENT_AGENT4_LIFT
    goals[4, 1] += APARTMENT_AGENT4_LIFT
    obstacles = _rectangles(APARTMENT_RECTANGLES, s)
    return Scenario("apartment", Params(max_steps=1500), _agents(starts, goals, np.zeros(5, int)), obstacles)


def _crossing_agents() -> tuple[Agent, ...]:
    """Two plus-shaped groups of 5 (spacing 0.3) at (-2.2, -2.2) and (2.2, -2.2), goals at the opposite corners."""
    formation = np.array([[0.0, 0.0], [0.3, 0.0], [-0.3, 0.0], [0.0, 0.3], [0.0, -0.3]])
    left, right = np.array([-2.2, -2.2]), np.array([2.2, -2.2])
    starts = np.vstack((left + formation, right + formation))
    goals = np.vstack((-left + formation, -right + formation))
    return _agents(starts, goals, np.repeat([0, 1], 5))


def crossing() -> Scenario:
    """10 agents, two groups of 5 crossing diagonally in open space, as the paper describes it (Fig. 4)."""
    return Scenario("crossing", Params(max_steps=1500), _crossing_agents(), ())


def narrow() -> Scenario:
    """24 agents, four groups of 6 swapping corners through the authors' cross of passages (Fig. 5).

    MIT-REALM/LLM_gcbfplus ``reset_corners`` without its +3 shift and scaled
    by 0.25 instead of 0.2: four hollow squares (walls 0.175 m) spanning
    0.4125..1.8375 m from the axes, leaving passages 0.825 m wide.
    """
    s = NARROW_SCALE
    grid = np.array([[x, y] for y in NARROW_GRID_Y for x in NARROW_GRID_X])
    starts = s * np.vstack([grid * corner for corner in NARROW_CORNERS])
    groups = np.repeat(np.arange(4), 6)
    rows = [r for cx, cy in NARROW_SQUARE_CENTRES for r in _hollow_square(cx, cy, NARROW_SQUARE_SIDE, NARROW_WALL)]
    return Scenario("narrow", Params(max_steps=2000), _agents(starts, -starts, groups), _rectangles(rows, s))


# --- the earlier versions, kept as variants -------------------------------------------------


def _walls(lo: float, hi: float, thickness: float) -> tuple[Box, ...]:
    """Four boxes enclosing the square [lo, hi]^2 from outside."""
    return (
        Box((lo - thickness, lo - thickness), (lo, hi + thickness)),
        Box((hi, lo - thickness), (hi + thickness, hi + thickness)),
        Box((lo, lo - thickness), (hi, lo)),
        Box((lo, hi), (hi, hi + thickness)),
    )


def apartment_sealed() -> Scenario:
    """5 agents, one group, a room whose route under the central block is sealed (harder variant).

    The authors' starts and goals at scale 0.7 without the goals' +0.3 m,
    the fifth agent at y = -1.26, in a room [-2.1, 2.1]^2 with a solid block
    [-0.35, 0.35]^2 and two invented walls: one from the block to the right
    wall seals the straight route under the block (a dead end for a team
    heading straight for its goals), one hangs from the top wall.
    """
    scale = APARTMENT_SCALE
    starts = scale * np.array([[-2.5, -2.5], [-2.1, -2.5], [-2.5, -2.1], [-2.1, -2.1], [-2.3, -1.8]])
    goals = starts + scale * np.array(APARTMENT_GOAL_OFFSET)
    goals[[0, 2]] = goals[[2, 0]]
    obstacles: tuple[Obstacle, ...] = (
        *_walls(-2.1, 2.1, 0.1),
        Box((-0.35, -0.35), (0.35, 0.35)),
        Box((0.35, -0.35), (2.1, -0.25)),
        Box((-1.05, 0.9), (-0.95, 2.1)),
    )
    return Scenario("apartment-sealed", Params(max_steps=1500), _agents(starts, goals, np.zeros(5, int)), obstacles)


def crossing_discs() -> Scenario:
    """10 agents, two groups of 5 crossing diagonally through a 0.8 m gap between two discs."""
    obstacles = (Circle((-0.9, 0.0), 0.5), Circle((0.9, 0.0), 0.5))
    return Scenario("crossing-discs", Params(max_steps=1500), _crossing_agents(), obstacles)


def narrow_wide() -> Scenario:
    """24 agents, four groups of 6 swapping corners between four solid squares, passages 1 m wide.

    Squares of side 1.25 centred at (+-1.125, +-1.125); each group on a
    3 x 2 grid (spacing 0.3) around its corner (+-2.3, +-2.3).
    """
    grid = np.array([[dx, dy] for dy in (-0.15, 0.15) for dx in (-0.3, 0.0, 0.3)])
    corners = np.array([[-2.3, -2.3], [2.3, -2.3], [2.3, 2.3], [-2.3, 2.3]])
    starts = np.vstack([c + grid for c in corners])
    goals = np.vstack([corners[(g + 2) % 4] + grid for g in range(4)])
    groups = np.repeat(np.arange(4), 6)
    obstacles = tuple(
        Box((cx - 0.625, cy - 0.625), (cx + 0.625, cy + 0.625)) for cx in (-1.125, 1.125) for cy in (-1.125, 1.125)
    )
    return Scenario("narrow-wide", Params(max_steps=2000), _agents(starts, goals, groups), obstacles)


BUILTIN_SCENARIOS: dict[str, Callable[[], Scenario]] = {
    "apartment": apartment,
    "crossing": crossing,
    "narrow": narrow,
    "apartment-sealed": apartment_sealed,
    "crossing-discs": crossing_discs,
    "narrow-wide": narrow_wide,
}

PAPER_SCENARIOS = ("apartment", "crossing", "narrow")
"""The three scenarios of the paper's Sec. IV (Figs. 3-5, Table I); the others are variants."""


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
