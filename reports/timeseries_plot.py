"""The run against time (:func:`timeseries_png`).

The smallest inter-agent distance with 2 d_m, the smallest obstacle
distance with d_m (Problem 1.1), lambda2 of each group's graph with the
bound 0 (Problem 1.2) and each group's mean speed with u_min (Algorithm 1),
one panel each, the violation instants marked.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

import reference

from .canvas import _BAD, _FONT, DEFAULT_DPI, _axes, _few_ticks, _new_figure, _png, _template
from .marks import Mark
from .series import TraceSeries
from .text import fmt_number, semantics_text

__all__ = ["timeseries_png"]

_BOUND = "#d62728"
_MARK_COLORS = ("#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
# Distance panels show at most this many bounds above the bound, so that the
# approach to it stays readable (the axis says when it is clipped).
_CLIP_FACTOR = 12.0


def _clip_top(values: np.ndarray, bound: float) -> tuple[float, bool]:
    """Top of a distance axis: the data's maximum, unless it dwarfs the bound;
    then about a dozen bounds (but always above the curve's minimum)."""
    finite = values[np.isfinite(values)]
    if not finite.size:
        return bound * 2, False
    top, low = float(finite.max()), float(finite.min())
    limit = max(_CLIP_FACTOR * bound, 1.5 * low + bound, 1e-6)
    if top > 1.25 * limit:
        return limit, True
    return max(top * 1.08, bound * 1.5), False


def _mark_lines(ax, trace: reference.Trace, marks: Sequence[Mark], with_labels: bool) -> list:
    handles = []
    for n, mark in enumerate(marks):
        t = mark.time(trace)
        if t is None:
            continue
        color = _MARK_COLORS[n % len(_MARK_COLORS)]
        ax.axvline(t, color=color, linewidth=1.0, linestyle=":", zorder=1)
        if with_labels:
            handles.append(Line2D([], [], color=color, linestyle=":", label=f"{mark.property} at t = {fmt_number(t, 5)} s"
                                  f" ({semantics_text(mark.semantics).split(' (')[0]})"))
    return handles


def _distance_panel(ax, panel: str, trace: reference.Trace, series: TraceSeries, marks: Sequence[Mark]) -> list:
    """The smallest inter-agent (``panel="agents"``) or agent-obstacle
    (``"obstacles"``) distance with its bound and the safety witnesses; the legend handles."""
    t = series.t
    handles = []
    values = series.min_agent_distance if panel == "agents" else series.min_obstacle_distance
    bound = series.agent_bound if panel == "agents" else series.obstacle_bound
    name = "2 d_m" if panel == "agents" else "d_m"
    ax.plot(t, values, color="black", linewidth=1.1)
    handles.append(Line2D([], [], color="black", linewidth=1.1, label="over all pairs i < j"
                          if panel == "agents" else "over all agents and obstacles"))
    ax.axhline(bound, color=_BOUND, linestyle="--", linewidth=1.0)
    handles.append(Line2D([], [], color=_BOUND, linestyle="--", label=f"bound {name} = {fmt_number(bound)} m"))
    ax.fill_between(t, 0, bound, color=_BOUND, alpha=0.08, linewidth=0)
    top, clipped = _clip_top(values, bound)
    ax.set_ylim(0, top)
    prop = "safety.agents" if panel == "agents" else "safety.obstacles"
    for n, mark in enumerate(marks):
        if mark.property == prop and mark.value is not None and mark.time(trace) is not None:
            ax.plot([mark.time(trace)], [min(mark.value, top)], marker="o", markersize=6, color=_BAD,
                    markeredgecolor="black", zorder=5, linestyle="none")
            handles.append(Line2D([], [], marker="o", color=_BAD, markeredgecolor="black", linestyle="none",
                                  label=f"witness: {fmt_number(mark.value)} m "
                                        f"({semantics_text(mark.semantics).split(' (')[0]})"))
    ax.set_ylabel("distance [m]")
    ax.set_title(("Smallest inter-agent distance, at the samples" if panel == "agents"
                  else "Smallest agent-obstacle distance, at the samples")
                 + (f" (axis clipped at {fmt_number(top)} m)" if clipped else ""), loc="left", y=1.01)
    return handles


def _lambda2_panel(ax, series: TraceSeries, color_of: dict) -> list:
    """lambda2 of each group's proximity (and maintained) graph with the bound 0; the legend handles."""
    t = series.t
    handles = []
    steps_t = t[series.lambda2_steps]
    for col, g in enumerate(series.groups):
        ax.plot(steps_t, series.lambda2_proximity[:, col], color=color_of[g], linewidth=1.1)
        handles.append(Line2D([], [], color=color_of[g], label=f"group {g}, proximity graph"))
        if series.lambda2_maintained is not None:
            ax.plot(steps_t, series.lambda2_maintained[:, col], color=color_of[g], linewidth=1.1,
                    linestyle="--")
            handles.append(Line2D([], [], color=color_of[g], linestyle="--",
                                  label=f"group {g}, maintained graph"))
    ax.axhline(0.0, color=_BOUND, linestyle="--", linewidth=1.0)
    handles.append(Line2D([], [], color=_BOUND, linestyle="--", label="bound 0 (lambda2 > 0: connected)"))
    finite = series.lambda2_proximity[np.isfinite(series.lambda2_proximity)]
    top = float(finite.max()) if finite.size else 1.0
    ax.set_ylim(-0.05 * max(top, 1.0), max(top, 1.0) * 1.1)
    ax.set_ylabel("lambda2 [1]")
    ax.set_title("Algebraic connectivity of each group's graph", loc="left", y=1.01)
    return handles


def _speed_panel(ax, series: TraceSeries, color_of: dict) -> list:
    """Each group's mean speed with u_min, the trigger of Algorithm 1; the legend handles."""
    t = series.t
    handles = []
    periods = t[:-1]
    for col, g in enumerate(series.speed_groups):
        if len(periods):
            ax.step(periods, series.mean_speed[:, col], where="post", color=color_of[g], linewidth=1.1)
        handles.append(Line2D([], [], color=color_of[g], label=f"group {g}"))
    ax.axhline(series.u_min, color=_BOUND, linestyle="--", linewidth=1.0)
    handles.append(Line2D([], [], color=_BOUND, linestyle="--",
                          label=f"u_min = {fmt_number(series.u_min)} m/s (Alg. 1 trigger)"))
    finite = series.mean_speed[np.isfinite(series.mean_speed)]
    top = max(float(finite.max()) if finite.size else 0.0, series.u_min)
    ax.set_ylim(0, top * 1.15 if top > 0 else 1.0)
    ax.set_ylabel("mean speed [m/s]")
    ax.set_title("Mean speed of each group (held controls)", loc="left", y=1.01)
    return handles


def timeseries_png(trace: reference.Trace, series: TraceSeries, marks: Sequence[Mark], *, title: str,
                   dpi: int = DEFAULT_DPI) -> bytes:
    """Distances to the safety bounds, lambda2 and mean speed against time.

    Parameters
    ----------
    trace : reference.Trace
    series : TraceSeries
        From :func:`reports.series.trace_series`.
    marks : sequence of Mark
        Violations to mark (vertical lines; safety witnesses as points).
    title : str
    dpi : int

    Returns
    -------
    bytes
        A PNG image.
    """
    import matplotlib

    panels = ["agents"] if series.min_agent_distance is not None else []
    if series.min_obstacle_distance is not None:
        panels.append("obstacles")
    if series.groups:
        panels.append("lambda2")
    panels.append("speed")
    group_colors = matplotlib.colormaps["tab10"](np.arange(max(len(series.speed_groups), 1)) % 10)
    color_of = {g: group_colors[i] for i, g in enumerate(series.speed_groups)}
    t = series.t
    with matplotlib.rc_context(_FONT):
        panel_h, gap, bottom, top = 1.45, 0.5, 0.55, 0.75

        def make() -> tuple[Figure, list]:
            fig = _new_figure(9.6, bottom + len(panels) * panel_h + (len(panels) - 1) * gap + top, dpi)
            axes: list = []
            for n in range(len(panels)):
                y = bottom + (len(panels) - 1 - n) * (panel_h + gap)
                axes.append(_axes(fig, 0.85, y, 5.3, panel_h, **({"sharex": axes[0]} if axes else {})))
            for ax in axes[:-1]:
                ax.tick_params(labelbottom=False)
            return fig, axes

        fig, axes = _template(("series", tuple(panels), dpi), make)
        fig.suptitle(title if series.groups else f"{title} (lambda2 undefined: no group of two or more agents)",
                     y=1 - 0.12 / fig.get_size_inches()[1], va="top", fontsize=12)
        for ax, panel in zip(axes, panels):
            if panel in ("agents", "obstacles"):
                handles = _distance_panel(ax, panel, trace, series, marks)
            elif panel == "lambda2":
                handles = _lambda2_panel(ax, series, color_of)
            else:
                handles = _speed_panel(ax, series, color_of)
            handles += _mark_lines(ax, trace, marks, with_labels=(panel == panels[0]))
            _few_ticks(ax, x=ax is axes[0])
            ax.grid(True, linewidth=0.4, alpha=0.5)
            ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, borderaxespad=0.0)
        axes[-1].set_xlabel("time t [s]")
        if len(t) > 1:
            axes[-1].set_xlim(float(t[0]), float(t[-1]))
        elif len(t):  # one sample: a window around it (a reused figure keeps no stale limits)
            axes[-1].set_xlim(float(t[0]) - 0.5, float(t[0]) + 0.5)
        return _png(fig, dpi)
