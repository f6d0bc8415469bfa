"""The local QP's solution along a line through the state: the picture of a ``continuity`` jump.

Theorem 1 claims that the solution ``z*`` of QP (3) is continuous in the
agent's state; a ``continuity`` violation says where it is not.
:func:`solution_map_png` draws ``v*`` and ``omega*`` of one agent's QP,
rebuilt from a trace exactly as the property's probes rebuild it
(:meth:`properties.Continuity.problem_factory`), as the agent's pose moves
along a direction in (x, y, theta) through the recorded state.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
from matplotlib.figure import Figure

import properties
import reference
from properties.continuity import solver_function

from .canvas import DEFAULT_DPI, _png

__all__ = ["solution_map", "solution_map_png"]


def solution_map(trace: reference.Trace, step: int, agent: int, direction: Sequence[float], solve: Any, *,
                 half_width: float, samples: int = 201, options: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """Offsets ``s`` (samples,) and the solutions ``u*(x_k + s d)`` (samples, 2); NaN where a solve fails.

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
    options : properties.Options or mapping, optional
        As for the ``continuity`` property (A11 reading of the rebuilt QPs).
    """
    d = np.asarray(direction, float)
    if d.shape != (3,) or not np.isfinite(d).all() or not np.linalg.norm(d) > 0:
        raise ValueError(f"direction must be 3 finite numbers, not all zero; got {direction!r}")
    d = d / np.linalg.norm(d)
    solve = solver_function(solve)
    make = properties.Continuity.problem_factory(trace, properties.Options.from_mapping(options), step)
    offsets = np.linspace(-half_width, half_width, samples)
    u = np.full((samples, 2), np.nan)
    for n, s in enumerate(offsets):
        sol = solve(make(s * d, agent))
        if getattr(getattr(sol, "status", None), "ok", True):
            u[n] = np.asarray(sol.u, float)
    return offsets, u


def solution_map_png(trace: reference.Trace, step: int, agent: int, direction: Sequence[float], solve: Any, *,
                     half_width: float, samples: int = 201, options: Any = None, title: str = "",
                     dpi: int = DEFAULT_DPI) -> bytes:
    """PNG of :func:`solution_map`: v* and omega* against the offset, the input bounds dashed."""
    offsets, u = solution_map(trace, step, agent, direction, solve, half_width=half_width, samples=samples,
                              options=options)
    p = trace.scenario.params
    d = np.asarray(direction, float) / np.linalg.norm(np.asarray(direction, float))
    fig = Figure(figsize=(7.0, 4.6))
    axes = fig.subplots(2, 1, sharex=True)
    for ax, column, label, bound in ((axes[0], 0, "v* (m/s)", p.v_max), (axes[1], 1, "omega* (rad/s)", p.omega_max)):
        ax.plot(offsets, u[:, column], ".-", markersize=2.5, linewidth=0.8, color="tab:blue")
        for b in (-bound, bound):
            ax.axhline(b, color="0.5", linestyle="--", linewidth=0.8)
        ax.axvline(0.0, color="tab:red", linewidth=0.8, alpha=0.6)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[1].set_xlabel(f"offset s along d = ({d[0]:.3g}, {d[1]:.3g}, {d[2]:.3g}) from the state at step {step} "
                       "(m or rad)")
    fig.suptitle(title or f"QP (3) of agent {agent}: solution along a line through its state at step {step}")
    fig.tight_layout()
    return _png(fig, dpi)
