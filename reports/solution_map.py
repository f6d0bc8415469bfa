"""The picture of a ``continuity`` jump: the local QP's solution along a line through the state.

Theorem 1 claims that the solution ``z*`` of QP (3) is continuous in the
agent's state; a ``continuity`` violation says where it is not.
:func:`solution_map_png` draws ``v*`` and ``omega*`` of one agent's QP
against the offset along a direction in (x, y, theta) through the recorded
state.  Rendering only: the solutions are computed by
``falsify.experiments.solution_map.solution_map``, which rebuilds the QPs from the trace
as the property's probes do.
"""

from __future__ import annotations

from typing import Any

from matplotlib.figure import Figure

from .canvas import DEFAULT_DPI, _png

__all__ = ["solution_map_png"]


def solution_map_png(solutions: Any, *, title: str = "", dpi: int = DEFAULT_DPI) -> bytes:
    """PNG of a solution map: v* and omega* against the offset, the input bounds dashed, the state at 0.

    Parameters
    ----------
    solutions : falsify.experiments.solution_map.SolutionMap
        ``offsets``, ``u`` (v*, omega* per offset, NaN where a solve failed),
        ``direction``, ``step``, ``agent``, ``v_max`` and ``omega_max``.
    title : str, optional
        Default: the agent and the step.
    dpi : int, optional

    Returns
    -------
    bytes
        The PNG image.
    """
    offsets, u, d, step = solutions.offsets, solutions.u, solutions.direction, solutions.step
    fig = Figure(figsize=(7.0, 4.6))
    axes = fig.subplots(2, 1, sharex=True)
    for ax, column, label, bound in ((axes[0], 0, "v* (m/s)", solutions.v_max),
                                     (axes[1], 1, "omega* (rad/s)", solutions.omega_max)):
        ax.plot(offsets, u[:, column], ".-", markersize=2.5, linewidth=0.8, color="tab:blue")
        for b in (-bound, bound):
            ax.axhline(b, color="0.5", linestyle="--", linewidth=0.8)
        ax.axvline(0.0, color="tab:red", linewidth=0.8, alpha=0.6)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[1].set_xlabel(f"offset s along d = ({d[0]:.3g}, {d[1]:.3g}, {d[2]:.3g}) from the state at step {step} "
                       "(m or rad)")
    fig.suptitle(title or f"QP (3) of agent {solutions.agent}: solution along a line through its state at step {step}")
    fig.tight_layout()
    return _png(fig, dpi)
