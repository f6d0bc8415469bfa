"""Outcome of one closed-loop run, as in the paper's Sec. IV, defined from the trace.

All checks are at the samples t_k (the trace's poses).  The margins are
read from the verdicts of the ``properties`` package (the independent
oracle, not the controllers' helpers) checked at the samples only
(``Options(between_samples=False)``): ``safety.agents``, ``safety.obstacles``
and ``connectivity.proximity``; the stall count from the team's mean speed
of :mod:`reference.metrics` (no property asks for a *trailing* stall).

Outcomes, the first that applies (a precedence, so every run has one):

``collided``
    Some sample has two agents closer than ``2 d_m`` or an agent closer than
    ``d_m`` to an obstacle (Problem 1.1), by more than :data:`SAFETY_SLACK`
    (the properties' ``safety_slack``: QP controllers slide along the
    barriers, 1e-10 m inside them, and that is not a collision).
``disconnected``
    Some sample has a group whose proximity graph (edges ``<= R_s``) is
    disconnected (Problem 1.2), i.e. the longest edge of the group's minimum
    spanning tree exceeds ``R_s`` (``connectivity.proximity``'s
    ``distance_margin``; groups of more than 300 agents are not measured).
``completed``
    Every agent is within ``goal_tolerance`` of its goal in force at the
    last sample (Problem 1.3; the simulator stops there).
``deadlocked``
    Not completed, and the mean speed ``sum_i |v_i| / N`` (the quantity of
    Algorithm 1) stayed below ``u_min`` over the last ``window`` steps.
``capped``
    Stopped by the run's step or wall-time cap (set by ``falsify paper`` to
    bound its run time) before any of the above.
``timed out``
    Ran ``params.max_steps`` without any of the above.

``unavailable`` (the controller or solver is not registered) and ``error``
(the controller raised or returned an invalid decision) have no trace.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

import properties
import reference
from reference.metrics import at_goal, mean_speed, trailing_count

__all__ = ["Outcome", "Margins", "SAFETY_SLACK", "margins", "classify", "stalled_steps"]

SAFETY_SLACK = properties.Options().safety_slack
"""m; how far inside a safety distance a sample may be before the run counts as collided."""

_AT_SAMPLES = properties.Options(between_samples=False)


class Outcome(str, enum.Enum):
    """How a run ended (see the module docstring for the definitions)."""

    COMPLETED = "completed"
    DEADLOCKED = "deadlocked"
    COLLIDED = "collided"
    DISCONNECTED = "disconnected"
    TIMED_OUT = "timed out"
    CAPPED = "capped"
    UNAVAILABLE = "unavailable"
    ERROR = "error"


@dataclass(frozen=True)
class Margins:
    """Smallest signed margins over the samples (negative = violated).

    Attributes
    ----------
    agents : float or None
        ``min_k min_{i<j} ||p_i(t_k) - p_j(t_k)|| - 2 d_m`` (m, Problem 1.1);
        None with one agent.
    obstacles : float or None
        ``min_k min_{i,l} dist(p_i(t_k), O_l) - d_m`` (m, Problem 1.1); None
        without obstacles.
    connectivity : float or None
        ``R_s - max`` over samples and groups of the longest edge of the
        group's Euclidean minimum spanning tree (m, Problem 1.2); None when
        every group has one agent.
    """

    agents: float | None
    obstacles: float | None
    connectivity: float | None


def _closest(verdict: properties.Verdict) -> float | None:
    """The smallest distance at the samples (m) of a safety verdict checked there: its worst witness's value."""
    if not verdict.applicable or verdict.worst is None:
        return None
    return float(verdict.worst.value)


def margins(trace: reference.Trace) -> Margins:
    """Safety and connectivity margins of ``trace`` at its samples (m).

    From the verdicts of ``safety.agents``, ``safety.obstacles`` and
    ``connectivity.proximity`` checked at the samples only; the clearances
    are ``Params.agent_clearance`` (2 d_m) and ``Params.obstacle_clearance``
    (d_m), Problem 1.1.

    Parameters
    ----------
    trace : reference.Trace
        K + 1 samples of N agents.

    Returns
    -------
    Margins
    """
    p = trace.scenario.params
    closest = _closest(properties.check_agent_safety(trace, _AT_SAMPLES))
    agents = None if closest is None else closest - p.agent_clearance
    closest = _closest(properties.check_obstacle_safety(trace, _AT_SAMPLES))
    obstacles = None if closest is None else closest - p.obstacle_clearance
    connectivity = properties.check_proximity_connectivity(trace, _AT_SAMPLES).details.get("distance_margin")
    return Margins(agents, obstacles, None if connectivity is None else float(connectivity))


def stalled_steps(trace: reference.Trace) -> int:
    """Number of trailing steps whose mean speed ``sum_i |v_i| / N`` (Algorithm 1) is below ``u_min``."""
    return trailing_count(mean_speed(trace.controls) < trace.scenario.params.u_min)


def classify(trace: reference.Trace, found: Margins, *, window: int, capped: bool) -> Outcome:
    """The outcome of ``trace`` (module docstring), given its ``margins``.

    Parameters
    ----------
    trace : Trace
    found : Margins
        ``margins(trace)``.
    window : int
        Deadlock window in steps.
    capped : bool
        Whether the run was cut by a step or wall-time cap.
    """
    p = trace.scenario.params
    if any(m is not None and m < -SAFETY_SLACK for m in (found.agents, found.obstacles)):
        return Outcome.COLLIDED
    if found.connectivity is not None and found.connectivity < 0:
        return Outcome.DISCONNECTED
    if np.all(at_goal(trace.poses[-1], trace.goals[-1], p.goal_tolerance)):
        return Outcome.COMPLETED
    if trace.n_steps >= window and stalled_steps(trace) >= window:
        return Outcome.DEADLOCKED
    if capped:
        return Outcome.CAPPED
    return Outcome.TIMED_OUT
