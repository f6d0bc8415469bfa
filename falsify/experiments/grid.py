"""Generated scenarios of N agents at a fixed density, for the timing runs of
``falsify bench`` (its scaling run and its campaign throughput)."""

from __future__ import annotations

import math

import numpy as np

import reference

__all__ = ["grid_scenario"]


def grid_scenario(n_agents: int, *, spacing: float = 0.6, group_size: int = 4, obstacle_every: int = 6,
                  seed: int = 0) -> reference.Scenario:
    """N agents at a fixed density: a jittered square grid of pitch ``spacing``.

    Groups of up to ``group_size`` consecutive agents on a row (connected at
    t = 0, pitch < R_s); every goal is its start moved by (2 spacing, spacing)
    (so goals keep the starts' separations); a disc of radius 0.12 m sits in
    the middle of every ``obstacle_every``-th grid cell that is clear of all
    starts and goals.  Density: 1 / spacing^2 agents per m^2 whatever N.
    """
    rng = np.random.default_rng(seed)
    side = int(math.ceil(math.sqrt(n_agents)))
    ij = np.array([(i, j) for j in range(side) for i in range(side)][:n_agents], float)
    starts = ij * spacing + rng.uniform(-0.05, 0.05, ij.shape)
    shift = np.array([2 * spacing, spacing])
    goals = starts + shift
    heading = math.atan2(shift[1], shift[0])
    per_row = -(-side // group_size)
    group = ij[:, 1].astype(int) * per_row + ij[:, 0].astype(int) // group_size   # groups never wrap a row
    agents = tuple(reference.Agent((float(x), float(y), heading), (float(gx), float(gy)), int(g))
                   for (x, y), (gx, gy), g in zip(starts, goals, group))
    cells = np.array([(i + 0.5, j + 0.5) for j in range(-1, side + 2) for i in range(-1, side + 3)]) * spacing
    pts = np.vstack((starts, goals))
    obstacles = []
    for k, c in enumerate(cells):
        if k % obstacle_every == 0 and np.min(np.linalg.norm(pts - c, axis=1)) >= 0.12 + 0.15:
            obstacles.append(reference.Circle((float(c[0]), float(c[1])), 0.12))
    return reference.Scenario(f"grid-{n_agents}", reference.Params(max_steps=1000), agents, tuple(obstacles))
