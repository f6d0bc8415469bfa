"""Readings of ||p_dot_i|_p||, "the derivative of the position of the i-th
agent under the temporary goal p" (Sec. III-A, A21): the speed probes of
Algorithm 1's leader choice (1) and of the leader's temporary goal.

``ProbeRule.QP`` (with ``probe_heading`` "actual" or "aligned") is one QP (3)
solve at the current state, done by the controller.  This module holds the
two other readings:

* :func:`rollout_speed` -- a short rollout: ``steps`` periods of QP (3)
  toward ``p`` from the current state, the exact arc of each held input (A1),
  the agent's neighbours held where they are; the speed is the net
  displacement over the rollout, ``||p_i(K) - p_i(0)|| / (K dt)``, so an
  agent that must first turn is not read as stuck.  The rollout keeps the
  step's sets M_i, N_i, N~_i and heading scope (no new discrete decision);
  only the obstacle geometry follows the agent.
* :func:`free_space_speed` -- a free-space measure (the appendix's "free
  space around it to move"): ``v_max`` times the share of the segment from
  ``p_i`` to ``p`` the agent can travel before a sample comes within d_m of
  an obstacle or 2 d_m of a neighbour.  Each sample's test is a discrete
  decision (kind ``planner.temp_goal``, test ``free_space``, subject
  ``(agent, probe, sample)``, ``probe`` counting the agent's probes in the
  step, state epsilon of d_m).
"""

from __future__ import annotations

import enum
import math
from typing import Callable, Sequence

import numpy as np

from .decisions import DecisionKind, DecisionLog
from .dynamics import integrate
from .obstacles import Obstacle
from .params import Params
from .qp.problem import LocalProblem
from .sight import clearance, segment_samples

__all__ = ["ProbeRule", "rollout_speed", "free_space_speed"]


class ProbeRule(enum.Enum):
    """How ||p_dot_i|_p|| is measured (module docstring)."""

    QP = "qp"
    ROLLOUT = "rollout"
    FREE_SPACE = "free_space"


def rollout_speed(problem: LocalProblem, solve: Callable[[LocalProblem], np.ndarray],
                  obstacles: Sequence[Obstacle], steps: int, dt: float) -> float:
    """Net speed (m/s) of ``steps`` periods of QP (3) toward ``problem.goal``.

    Parameters
    ----------
    problem : LocalProblem
        The probe's instance at the current state.
    solve : callable(LocalProblem) -> ndarray, shape (2,)
        The input the agent would apply (a failed solve's fallback included).
    obstacles : sequence of Obstacle
        The scenario's obstacles, indexed by ``problem.obstacle_ids``.
    steps : int
        K >= 1.
    dt : float
        Sampling period (s).
    """
    if steps < 1:
        raise ValueError(f"probe_steps: expected >= 1, got {steps!r}")
    start = np.asarray(problem.pose, dtype=float)
    pose, current = start.copy(), problem
    for k in range(steps):
        u = np.asarray(solve(current), dtype=float)
        pose = integrate(pose[None], u[None], dt)[0]
        if k + 1 == steps:
            break
        points, rho = _features(obstacles, problem.obstacle_ids, pose)
        current = _moved(current, pose, u, points, rho)
    return float(np.linalg.norm(pose[:2] - start[:2])) / (steps * dt)


def _features(obstacles: Sequence[Obstacle], ids: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    points, rho = np.empty((len(ids), 2)), np.empty(len(ids))
    for k, l in enumerate(ids):
        closest, curvature = obstacles[int(l)].closest_feature(pose[None, :2])
        points[k], rho[k] = closest[0], curvature[0]
    return points, rho


def _moved(problem: LocalProblem, pose: np.ndarray, u: np.ndarray, points: np.ndarray,
           rho: np.ndarray) -> LocalProblem:
    import dataclasses

    return dataclasses.replace(problem, pose=pose.copy(), u_prev=u.copy(), obstacle_points=points,
                               obstacle_curvature=rho)


def free_space_speed(agent: int, probe: int, origin: np.ndarray, goal: np.ndarray, obstacles: Sequence[Obstacle],
                     neighbours: np.ndarray, params: Params, decisions: DecisionLog | None = None) -> float:
    """``v_max`` times the free share of the segment ``origin -> goal`` (m/s).

    Samples every <= d_m / 2 (excluding the origin) are *clear* when they
    keep ``min(d_m, origin's clearance)`` from every obstacle and
    ``min(2 d_m, origin's distance)`` from every neighbour (d_m and 2 d_m:
    ``Params.obstacle_clearance`` and ``agent_clearance``; so that an agent
    already at a barrier can still move away); the free length is the
    distance to the last clear sample before the first blocked one, the
    crossing interpolated linearly between the two.

    Parameters
    ----------
    agent, probe : int
        Subject of the decisions: the agent and its probe's number in the step.
    origin, goal : ndarray, shape (2,)
    obstacles : sequence of Obstacle
    neighbours : ndarray, shape (n, 2)
        Positions of the agent's neighbours.
    params : Params
        Its safety distance d_m, clearances and v_max (m/s).
    decisions : DecisionLog, optional

    Returns
    -------
    float
        0 when ``goal == origin``.
    """
    log = decisions or DecisionLog()
    origin, goal = np.asarray(origin, dtype=float)[:2], np.asarray(goal, dtype=float)[:2]
    length = float(np.linalg.norm(goal - origin))
    if length == 0.0:
        return 0.0
    d_m = params.safety_distance
    samples = segment_samples(origin, goal[None], 0.5 * d_m)[:, 0]                  # (S, 2)
    path = np.vstack((origin, samples))                                             # the origin first
    slack = clearance(obstacles, path) - min(params.obstacle_clearance, float(clearance(obstacles, origin[None])[0]))
    neighbours = np.asarray(neighbours, dtype=float).reshape(-1, 2)
    if len(neighbours):
        own = float(np.linalg.norm(neighbours - origin, axis=1).min())
        gap = np.linalg.norm(path[:, None] - neighbours[None], axis=-1).min(axis=1)
        slack = np.minimum(slack, gap - min(params.agent_clearance, own))
    subjects = np.column_stack((np.full(len(samples), agent), np.full(len(samples), probe), np.arange(len(samples))))
    clear = log.test_many(DecisionKind.TEMP_GOAL, subjects, "free_space", slack[1:], ">=", 0.0,
                          epsilon=log.tolerances.state(d_m))
    blocked = np.flatnonzero(~clear)
    if not blocked.size:
        return float(params.v_max)
    k = int(blocked[0]) + 1                                    # index in ``path``
    t = np.linspace(0.0, 1.0, len(path))                      # fraction of the segment at each point of ``path``
    s0, s1 = float(slack[k - 1]), float(slack[k])
    share = t[k - 1] + (t[k] - t[k - 1]) * s0 / (s0 - s1) if math.isfinite(s0) and s0 > 0 > s1 else t[k - 1]
    return float(params.v_max) * float(min(max(share, 0.0), 1.0))
