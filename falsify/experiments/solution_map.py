"""The local QP's solution along a line through the state: the data behind the picture of a ``continuity`` jump.

Theorem 1 claims that the solution ``z*`` of QP (3) is continuous in the
agent's state; a ``continuity`` violation says where it is not.
:func:`solution_map` solves one agent's QP, rebuilt from a trace exactly as
the property's probes rebuild it (:meth:`properties.Continuity.problem_factory`, with the
reference's QP (3), :mod:`falsify.continuity_qp`),
as the agent's pose moves along a direction in (x, y, theta) through the
recorded state, and returns a :class:`SolutionMap`;
:func:`reports.solution_map.solution_map_png` draws it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

import properties
import reference
from properties.continuity import solver_function

from ..continuity_qp import continuity

__all__ = ["SolutionMap", "solution_map"]


@dataclass(frozen=True)
class SolutionMap:
    """``u*(x_k + s d)`` of one agent's QP (3) at the offsets ``s``.

    Attributes
    ----------
    step, agent : int
        The recorded state ``x_k`` of agent ``agent``.
    direction : ndarray, shape (3,)
        ``d`` in (x, y, theta), of unit norm.
    offsets : ndarray, shape (samples,)
        ``s`` (m or rad).
    u : ndarray, shape (samples, 2)
        ``(v*, omega*)`` at each offset; NaN where a solve failed.
    v_max, omega_max : float
        The input bounds of the scenario (m/s, rad/s).
    """

    step: int
    agent: int
    direction: np.ndarray
    offsets: np.ndarray
    u: np.ndarray
    v_max: float
    omega_max: float


def solution_map(trace: reference.Trace, step: int, agent: int, direction: Sequence[float], solve: Any, *,
                 half_width: float, samples: int = 201, options: Any = None) -> SolutionMap:
    """The solutions ``u*(x_k + s d)`` at ``samples`` offsets ``s``; NaN where a solve fails.

    Parameters
    ----------
    trace : Trace
    step, agent : int
        The recorded state ``x_k`` of agent ``agent``.
    direction : sequence of 3 floats
        ``d`` in (x, y, theta), normalized here (m, m, rad).
    solve : callable or LocalQPSolver
        ``solve(problem) -> LocalSolution``.
    half_width : float
        Offsets run over ``[-half_width, half_width]``.
    samples : int, optional
    options : properties.Options or mapping, optional
        As for the ``continuity`` property (A11 reading of the rebuilt QPs).

    Returns
    -------
    SolutionMap

    Raises
    ------
    ValueError
        When ``direction`` is not 3 finite numbers, not all zero.
    """
    d = np.asarray(direction, float)
    if d.shape != (3,) or not np.isfinite(d).all() or not np.linalg.norm(d) > 0:
        raise ValueError(f"direction must be 3 finite numbers, not all zero; got {direction!r}")
    d = d / np.linalg.norm(d)
    solve = solver_function(solve)
    make = continuity().problem_factory(trace, properties.Options.from_mapping(options), step)
    offsets = np.linspace(-half_width, half_width, samples)
    u = np.full((samples, 2), np.nan)
    for n, s in enumerate(offsets):
        sol = solve(make(s * d, agent))
        if getattr(getattr(sol, "status", None), "ok", True):
            u[n] = np.asarray(sol.u, float)
    p = trace.scenario.params
    return SolutionMap(step, agent, d, offsets, u, float(p.v_max), float(p.omega_max))
