"""Trajectory figures like the paper's Figs. 3-5 (``falsify paper``), drawn on the Agg canvas of :mod:`reports.canvas`.

One figure per scenario, one panel per method: obstacles filled, each
agent's path coloured by its group, starts (circles), goals (crosses) and
final positions (filled dots) marked, axes in metres.  Rendering only: the
runs are ``falsify.experiments.paper.RunResult`` records (their traces included).
"""

from __future__ import annotations

from typing import Any, Sequence

from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.patches import Rectangle

import reference

from .canvas import _png

__all__ = ["PAPER_DPI", "draw_obstacles", "paper_figure_png"]

PAPER_DPI = 110
"""Resolution of the paper figures (dots per inch)."""

_NOT_RUN = ("unavailable", "error")
"""Outcomes (``falsify.experiments.outcomes.Outcome`` values) of a run that has no trace to draw; its note is shown instead."""


def draw_obstacles(ax: Any, scenario: reference.Scenario) -> None:
    """Fill every obstacle of ``scenario`` on ``ax`` (matplotlib axes)."""
    style = dict(facecolor="0.55", edgecolor="0.25", linewidth=0.6, zorder=1)
    for o in scenario.obstacles:
        if isinstance(o, reference.Circle):
            ax.add_patch(CirclePatch(o.center, o.radius, **style))
        elif isinstance(o, reference.Box):
            ax.add_patch(Rectangle(o.min, o.max[0] - o.min[0], o.max[1] - o.min[1], **style))
        else:
            ax.add_patch(PolygonPatch(o.vertices, closed=True, **style))


def _limits(scenario: reference.Scenario) -> tuple[float, float, float, float]:
    xs = [*scenario.starts[:, 0], *scenario.goals[:, 0]]
    ys = [*scenario.starts[:, 1], *scenario.goals[:, 1]]
    for o in scenario.obstacles:
        x0, y0, x1, y1 = o.bounds()
        xs += [x0, x1]
        ys += [y0, y1]
    pad = 0.2
    return min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad


def paper_figure_png(scenario: reference.Scenario, results: Sequence[Any], *, dpi: int = PAPER_DPI) -> bytes:
    """PNG of the trajectories of ``results`` (all on ``scenario``), one panel per run, two panels a row.

    Parameters
    ----------
    scenario : reference.Scenario
    results : sequence of falsify.experiments.paper.RunResult
        Each panel shows ``label`` and ``outcome``; the path of ``trace``
        when there is one, else the ``note`` of an unavailable or failed run.
    dpi : int, optional

    Returns
    -------
    bytes
        The PNG image.
    """
    n = max(len(results), 1)
    cols = min(n, 2)
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(5.2 * cols, 5.0 * rows))
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    colours = colormaps["tab10"]
    groups = scenario.group_ids
    x0, x1, y0, y1 = _limits(scenario)
    for ax, r in zip(axes.ravel(), results):
        draw_obstacles(ax, scenario)
        title = f"{r.label}: {r.outcome.value}"
        if r.trace is not None:
            title += f" ({r.steps * scenario.params.dt:g} s)"
            pos = r.trace.poses[..., :2]
            for i in range(scenario.n_agents):
                c = colours(groups.index(int(scenario.groups[i])) % 10)
                ax.plot(pos[:, i, 0], pos[:, i, 1], color=c, linewidth=1.0, zorder=2)
                ax.plot(*pos[-1, i], "o", color=c, markersize=4, zorder=4)
        elif r.outcome.value in _NOT_RUN:
            ax.text(0.5, 0.5, r.note, transform=ax.transAxes, ha="center", va="center", wrap=True, fontsize=8)
        for i in range(scenario.n_agents):
            c = colours(groups.index(int(scenario.groups[i])) % 10)
            ax.plot(*scenario.starts[i, :2], "o", markerfacecolor="white", markeredgecolor=c, markersize=5, zorder=3)
            ax.plot(*scenario.goals[i], "x", color=c, markersize=6, zorder=3)
        ax.set_title(title, fontsize=10)
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    for ax in axes.ravel()[len(results):]:
        ax.set_visible(False)
    handles = [Line2D([], [], color=colours(k % 10), label=f"group {g}") for k, g in enumerate(groups)]
    handles += [
        Line2D([], [], marker="o", linestyle="", markerfacecolor="white", markeredgecolor="k", label="start"),
        Line2D([], [], marker="x", linestyle="", color="k", label="goal"),
        Line2D([], [], marker="o", linestyle="", color="k", markersize=4, label="final position"),
        Rectangle((0, 0), 1, 1, facecolor="0.55", edgecolor="0.25", label="obstacle"),
    ]
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 8), fontsize=8, frameon=False)
    fig.suptitle(f"{scenario.name}: closed-loop trajectories", fontsize=12)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    return _png(fig, dpi)
