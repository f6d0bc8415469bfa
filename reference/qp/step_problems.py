"""The QP (3) instances of one step as whole-step arrays.

The sensing (:func:`reference.qp.build.local_problems`) finds every agent's
neighbours and obstacles at once, as rows of step-wide arrays, agent by
agent.  :class:`StepProblems` keeps those arrays: item i is agent i's
:class:`~reference.qp.problem.LocalProblem`, made from its slices of the rows
the first time it is asked for, and a solver that reads whole steps (the
compiled kernel) takes the arrays as they are, without making one
``LocalProblem`` per agent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Sequence

import numpy as np

from .made_on_use import MadeOnUse
from .problem import LocalProblem, QPParams

__all__ = ["StepProblems", "alpha_bounded", "problem_agents", "problem_counts"]


@dataclass(frozen=True, eq=False)
class StepProblems(MadeOnUse[LocalProblem]):
    """Every agent's QP (3) instance at one step, agent i being item i.

    Attributes
    ----------
    poses : ndarray, shape (N, 3)
        x_i of every agent (m, m, rad).
    goals : ndarray, shape (N, 2)
        The goal each agent's CLFs drive to (m).
    u_prev : ndarray, shape (N, 2)
        Each agent's last computed input (v, omega).
    neighbour_ids : ndarray of int, shape (J,)
        Every agent's N_i as rows, agent by agent; agent i's rows are
        ``neighbour_bounds[i]:neighbour_bounds[i + 1]``, connected ones first.
    neighbour_poses : ndarray, shape (J, 3)
    neighbour_controls : ndarray, shape (J, 2)
        (v_j, omega_j) of each row's neighbour (A11).
    agent_heading_active : ndarray of bool, shape (J,)
        Which heading rows (3e) are imposed (A38).
    obstacle_ids : ndarray of int, shape (R,)
        Every agent's M_i as rows, agent by agent (``obstacle_bounds``).
    obstacle_points : ndarray, shape (R, 2)
    obstacle_curvature : ndarray, shape (R,)
    obstacle_heading_active : ndarray of bool, shape (R,)
        Which heading rows (3c) are imposed (A38).
    counts : ndarray of int64, shape (N, 3)
        (m, n, c) of every agent: |M_i|, |N_i|, |N~_i|.  The rows of agent i
        follow from them (``obstacle_bounds``, ``neighbour_bounds``).
    params : QPParams
        Shared by every agent.

    Notes
    -----
    The arrays are this step's own: every ``LocalProblem`` made from them
    holds views of its disjoint rows, as ``local_problems`` always handed out.
    """

    poses: np.ndarray
    goals: np.ndarray
    u_prev: np.ndarray
    neighbour_ids: np.ndarray
    neighbour_poses: np.ndarray
    neighbour_controls: np.ndarray
    agent_heading_active: np.ndarray
    obstacle_ids: np.ndarray
    obstacle_points: np.ndarray
    obstacle_curvature: np.ndarray
    obstacle_heading_active: np.ndarray
    counts: np.ndarray
    params: QPParams
    _made: dict[int, LocalProblem] = field(default_factory=dict, repr=False)

    def __len__(self) -> int:
        return len(self.poses)

    def _make(self, i: int) -> LocalProblem:
        nb = slice(self.neighbour_bounds[i], self.neighbour_bounds[i + 1])
        ob = slice(self.obstacle_bounds[i], self.obstacle_bounds[i + 1])
        return LocalProblem(
            agent=i,
            pose=self.poses[i],
            goal=self.goals[i],
            u_prev=self.u_prev[i],
            neighbour_ids=self.neighbour_ids[nb],
            neighbour_poses=self.neighbour_poses[nb],
            neighbour_controls=self.neighbour_controls[nb],
            n_connected=int(self.counts[i, 2]),
            obstacle_ids=self.obstacle_ids[ob],
            obstacle_points=self.obstacle_points[ob],
            obstacle_curvature=self.obstacle_curvature[ob],
            params=self.params,
            obstacle_heading_active=self.obstacle_heading_active[ob],
            agent_heading_active=self.agent_heading_active[nb],
        )

    @cached_property
    def obstacle_bounds(self) -> tuple[int, ...]:
        """Agent i's obstacle rows are ``obstacle_bounds[i]:obstacle_bounds[i + 1]``, length N + 1."""
        return (0, *np.cumsum(self.counts[:, 0]).tolist())

    @cached_property
    def neighbour_bounds(self) -> tuple[int, ...]:
        """Agent i's neighbour rows are ``neighbour_bounds[i]:neighbour_bounds[i + 1]``, length N + 1."""
        return (0, *np.cumsum(self.counts[:, 1]).tolist())

    def with_goals(self, goals: np.ndarray) -> "StepProblems":
        """The same instances driving toward ``goals`` (N, 2) (:meth:`LocalProblem.with_goal` of each)."""
        goals = np.array(goals, dtype=float)
        if goals.shape != self.goals.shape:
            raise ValueError(f"goals: expected shape {self.goals.shape}, got {goals.shape}")
        return replace(self, goals=goals, _made={})


def problem_counts(problems: Sequence[LocalProblem]) -> np.ndarray:
    """(m, n, c) of each problem, shape (K, 3), int (:attr:`StepProblems.counts` for a whole step)."""
    if isinstance(problems, StepProblems):
        return problems.counts
    return np.array([(len(p.obstacle_ids), len(p.neighbour_ids), p.n_connected) for p in problems],
                    dtype=int).reshape(len(problems), 3)


def problem_agents(problems: Sequence[LocalProblem]) -> list[int]:
    """The agent of each problem."""
    if isinstance(problems, StepProblems):
        return list(range(len(problems)))
    return [p.agent for p in problems]


def alpha_bounded(problems: Sequence[LocalProblem]) -> bool:
    """Whether some problem bounds its alphas (A7): a finite ``alpha_min`` or ``alpha_max``."""
    params = [problems.params] if isinstance(problems, StepProblems) else [p.params for p in problems]
    return any(math.isfinite(q.alpha_min) or math.isfinite(q.alpha_max) for q in params)
