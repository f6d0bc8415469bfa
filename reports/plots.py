"""The plots of a report, drawn with matplotlib's Agg canvas into PNG bytes.

Figures are built as ``matplotlib.figure.Figure`` objects on an Agg canvas,
never through pyplot, so no global backend or figure registry is touched and
nothing has to be closed; each function returns the PNG image.

* :func:`trajectory_png` -- the paths in the plane with the obstacles (and
  their d_m margin), the goals in force, the communication graph and the
  agents' footprints (discs of radius d_m) at the violation instant, the
  violating agents marked.
* :func:`timeseries_png` -- against time: the smallest inter-agent distance
  with 2 d_m, the smallest obstacle distance with d_m (Problem 1.1), lambda2
  of each group's graph with the bound 0 (Problem 1.2) and each group's mean
  speed with u_min (Algorithm 1), the violation instants marked.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Patch, PathPatch
from matplotlib.path import Path as MplPath
from matplotlib.patheffects import withStroke
from matplotlib.ticker import MaxNLocator

import reference

from .series import TraceSeries, pose_at, proximity_edges
from .text import fmt_number, semantics_text

__all__ = ["Mark", "DEFAULT_DPI", "trajectory_png", "timeseries_png"]

DEFAULT_DPI = 90
_BAD = "#d62728"
_BOUND = "#d62728"
_GRAPH = "#4c72b0"
_MARK_COLORS = ("#d62728", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
_FONT = {"font.size": 10, "axes.titlesize": 10.5, "axes.labelsize": 10, "legend.fontsize": 9, "xtick.labelsize": 9,
         "ytick.labelsize": 9}
# Distance panels show at most this many bounds above the bound, so that the
# approach to it stays readable (the axis says when it is clipped).
_CLIP_FACTOR = 12.0
_STEPS = (1, 2, 2.5, 5, 10)
_OUTLINE = [withStroke(linewidth=2.5, foreground="white")]


@dataclass(frozen=True)
class Mark:
    """A violation to mark on the plots.

    Attributes
    ----------
    property : str
    step : int or None
        Witness sample (or period) index k.
    t : float or None
        Witness time (s); strictly inside (t_k, t_{k+1}) for ``between_samples``.
    agents : tuple of int
    obstacle : int or None
    value : float or None
        The property's quantity at the witness (distance in m for safety).
    semantics : str or None
    """

    property: str
    step: int | None
    t: float | None
    agents: tuple[int, ...] = ()
    obstacle: int | None = None
    value: float | None = None
    semantics: str | None = None

    def time(self, trace: reference.Trace) -> float | None:
        """The witness time, from ``t`` or the sample of ``step``."""
        if self.t is not None:
            return float(self.t)
        if self.step is not None and 0 <= self.step < len(trace.t):
            return float(trace.t[self.step])
        return None


def _png(fig: Figure, dpi: int) -> bytes:
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    # zlib level 3: a third faster than the default 6 for ~10 % larger files
    fig.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None}, pil_kwargs={"compress_level": 3})
    return buffer.getvalue()


def _new_figure(width: float, height: float, dpi: int) -> Figure:
    # Fixed layout (axes placed in inches by the callers): constrained or
    # tight layout would draw every figure twice, the dominant cost of a
    # report with many counterexamples.
    return Figure(figsize=(width, height), dpi=dpi)


def _axes(fig: Figure, left: float, bottom: float, width: float, height: float, **kwargs):
    """Axes at a rectangle given in inches from the lower left corner."""
    w, h = fig.get_size_inches()
    return fig.add_axes((left / w, bottom / h, width / w, height / h), **kwargs)


# Figures with their axes, reused from one counterexample to the next (by
# layout): creating axes and their ticks is a third of the drawing time of a
# report with many counterexamples. Not thread-safe (neither is a report).
_TEMPLATES: dict[tuple, tuple[Figure, list]] = {}


def _template(key: tuple, make) -> tuple[Figure, list]:
    """The figure and axes of layout ``key``, emptied of data artists; ``make()`` builds it the first time."""
    entry = _TEMPLATES.get(key)
    if entry is None:
        entry = _TEMPLATES[key] = make()
        return entry
    fig, axes = entry
    for legend in list(fig.legends):
        legend.remove()
    for ax in axes:
        for artist in (*ax.lines, *ax.collections, *ax.patches, *ax.texts, *ax.images):
            artist.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        for loc in ("center", "left", "right"):
            ax.set_title("", loc=loc)
    return entry


def _agent_colors(scenario: reference.Scenario) -> np.ndarray:
    """One colour per agent: distinct agents up to 10, otherwise one hue per group."""
    import matplotlib

    n = scenario.n_agents
    if n <= 10:
        return np.asarray(matplotlib.colormaps["tab10"](np.arange(n) % 10))
    groups = scenario.groups
    ids = {g: i for i, g in enumerate(scenario.group_ids)}
    return np.asarray(matplotlib.colormaps["tab10"](np.array([ids[g] % 10 for g in groups])))


def _obstacle_path(obstacle: reference.Obstacle, inflate: float = 0.0) -> MplPath:
    import shapely

    if obstacle.kind == "circle":
        shape = shapely.Point(obstacle.center).buffer(obstacle.radius + inflate, quad_segs=32)
    elif obstacle.kind == "box":
        shape = shapely.box(*obstacle.min, *obstacle.max)
        shape = shape.buffer(inflate, quad_segs=16) if inflate > 0 else shape
    else:
        shape = shapely.Polygon(obstacle.vertices)
        shape = shape.buffer(inflate, quad_segs=16) if inflate > 0 else shape
    return MplPath(np.asarray(shape.exterior.coords), closed=True)


@dataclass(frozen=True)
class _Plane:
    """What both panels of the trajectory figure draw (shared, computed once)."""

    trace: reference.Trace
    step: int
    poses: np.ndarray
    goals: np.ndarray
    edges: np.ndarray
    graph_label: str
    graph_style: str
    bad: frozenset[int]
    colors: np.ndarray
    mark: Mark | None
    when: str
    obstacle_paths: tuple[MplPath, ...]
    grown_paths: tuple[MplPath, ...]


def _plane(trace: reference.Trace, mark: Mark | None, extra_agents: Sequence[int]) -> _Plane:
    scenario = trace.scenario
    k_last = trace.poses.shape[0] - 1
    step = k_last if mark is None or mark.step is None else int(min(max(mark.step, 0), k_last))
    t_mark = None if mark is None else mark.time(trace)
    poses = pose_at(trace, step, t_mark if mark is not None and mark.semantics == "between_samples" else None)
    if trace.edges is not None and trace.n_steps:
        k = min(step, trace.n_steps - 1)
        edges = np.asarray(trace.edges[k]).reshape(-1, 2)
        label, style = f"maintained graph (edges.csv, step {k})", "-"
    else:
        edges = proximity_edges(scenario, poses[:, :2])
        label, style = f"proximity graph (same group, <= R_s = {fmt_number(scenario.params.sensing_radius)} m)", "--"
    when = "the last sample" if mark is None else (
        f"t = {fmt_number(t_mark, 5)} s" if t_mark is not None else f"step {step}")
    d_m = scenario.params.safety_distance
    return _Plane(trace, step, poses, trace.goals[step], edges, label, style,
                  frozenset(() if mark is None else mark.agents) | frozenset(extra_agents), _agent_colors(scenario),
                  mark, when, tuple(_obstacle_path(o) for o in scenario.obstacles),
                  tuple(_obstacle_path(o, d_m) for o in scenario.obstacles))


def _draw_plane(ax, plane: _Plane, *, label_at: str) -> list:
    """Draw the plane on ``ax``; ``label_at`` is ``start`` or ``now`` (where agent indices go)."""
    trace, scenario = plane.trace, plane.trace.scenario
    d_m = scenario.params.safety_distance
    colors, bad, mark = plane.colors, plane.bad, plane.mark
    handles: list = []
    if scenario.obstacles:
        hit = [mark is not None and mark.obstacle == index for index in range(len(scenario.obstacles))]
        ax.add_collection(PatchCollection([PathPatch(p) for p in plane.obstacle_paths], facecolors="#b0b0b0",
                                          edgecolors=[_BAD if h else "#505050" for h in hit],
                                          linewidths=[2.0 if h else 0.8 for h in hit], zorder=1), autolim=False)
        ax.add_collection(PatchCollection([PathPatch(p) for p in plane.grown_paths], facecolors="none",
                                          edgecolors="#505050", linestyles=[(0, (3, 2))], linewidths=0.7, zorder=1),
                          autolim=False)
        handles.append(Patch(facecolor="#b0b0b0", edgecolor="#505050", label="obstacle"))
        handles.append(Line2D([], [], color="#505050", linestyle=(0, (3, 2)), linewidth=0.7,
                              label=f"obstacle grown by d_m = {fmt_number(d_m)} m"))
        if mark is not None and mark.obstacle is not None:
            handles.append(Patch(facecolor="#b0b0b0", edgecolor=_BAD, linewidth=2.0, label="obstacle in the violation"))
    xy = trace.poses[..., :2]
    ax.add_collection(LineCollection([xy[:, i] for i in range(trace.n_agents)], colors=colors, linewidths=1.1,
                                     alpha=0.75, zorder=2))
    handles.append(Line2D([], [], color="#555555", linewidth=1.1,
                          label="path (colour per agent)" if trace.n_agents <= 10 else "path (colour per group)"))
    ax.scatter(xy[0, :, 0], xy[0, :, 1], s=22, facecolors="white", edgecolors=colors, linewidths=1.2, zorder=3)
    handles.append(Line2D([], [], marker="o", markerfacecolor="white", markeredgecolor="#555555", linestyle="none",
                          label="start"))
    goals = plane.goals
    ax.scatter(goals[:, 0], goals[:, 1], s=70, marker="*", color=colors, edgecolors="black", linewidths=0.4, zorder=4)
    handles.append(Line2D([], [], marker="*", markersize=9, color="#555555", linestyle="none",
                          label="goal in force at that instant"))
    original = scenario.goals
    if not np.allclose(original, goals):
        ax.scatter(original[:, 0], original[:, 1], s=30, marker="x", color=colors, linewidths=1.0, zorder=4)
        handles.append(Line2D([], [], marker="x", color="#555555", linestyle="none", label="original goal (swapped)"))
    tx, ty = trace.columns.get("temp_goal_x"), trace.columns.get("temp_goal_y")
    if tx is not None and ty is not None:
        tx, ty = tx[plane.step], ty[plane.step]
        ok = np.isfinite(tx) & np.isfinite(ty)
        if ok.any():
            ax.scatter(tx[ok], ty[ok], s=30, marker="D", facecolors="none", edgecolors=colors[ok], zorder=4)
            handles.append(Line2D([], [], marker="D", markerfacecolor="none", markeredgecolor="#555555",
                                  linestyle="none", label="temporary goal (planner)"))
    here = plane.poses[:, :2]
    if len(plane.edges):
        ax.add_collection(LineCollection(here[plane.edges], colors=_GRAPH, linewidths=1.0,
                                         linestyles=plane.graph_style, alpha=0.8, zorder=3))
    handles.append(Line2D([], [], color=_GRAPH, linestyle=plane.graph_style, linewidth=1.0,
                          label=plane.graph_label + ("" if len(plane.edges) else ": no edge")))
    is_bad = np.array([i in bad for i in range(trace.n_agents)])
    faces = colors.copy()
    faces[:, 3] = np.where(is_bad, 0.55, 0.35)
    ax.add_collection(PatchCollection([CirclePatch(p, d_m) for p in here], facecolors=faces,
                                      edgecolors=[_BAD if b else "black" for b in is_bad],
                                      linewidths=np.where(is_bad, 2.2, 0.5), zorder=5), autolim=False)
    heading = np.column_stack((np.cos(plane.poses[:, 2]), np.sin(plane.poses[:, 2]))) * max(d_m * 1.8, 1e-3)
    ax.quiver(here[:, 0], here[:, 1], heading[:, 0], heading[:, 1], angles="xy", scale_units="xy", scale=1.0,
              width=0.004, color="black", zorder=6)
    handles.append(Line2D([], [], marker="o", markersize=8, markerfacecolor="#cccccc", markeredgecolor="black",
                          linestyle="none", label=f"agent at {plane.when} (disc of radius d_m; arrow: heading)"))
    if bad:
        handles.append(Line2D([], [], marker="o", markersize=9, markerfacecolor="none", markeredgecolor=_BAD,
                              markeredgewidth=2.0, linestyle="none",
                              label="violating agent(s): " + ", ".join(str(a) for a in sorted(bad))))
    where = xy[0] if label_at == "start" else here
    if label_at == "now" or trace.n_agents <= 16:
        for i in range(trace.n_agents):
            if label_at == "start" and trace.n_agents > 16 and i not in bad:
                continue
            ax.annotate(str(i), where[i], xytext=(5, 5), textcoords="offset points", fontsize=8, clip_on=True,
                        color=_BAD if i in bad else "black", fontweight="bold" if i in bad else "normal", zorder=7,
                        path_effects=_OUTLINE)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    _few_ticks(ax)
    ax.grid(True, linewidth=0.4, alpha=0.5)
    return handles


def _few_ticks(ax, x: bool = True) -> None:
    """At most about six ticks per axis (tick labels dominate the drawing time)."""
    if x:
        ax.xaxis.set_major_locator(MaxNLocator(6, steps=_STEPS))
    ax.yaxis.set_major_locator(MaxNLocator(5, steps=_STEPS))


def _square(lo: np.ndarray, hi: np.ndarray, min_ratio: float = 0.55) -> tuple[np.ndarray, np.ndarray]:
    """Grow the shorter side of the box [lo, hi] to at least ``min_ratio`` of the longer one."""
    size = hi - lo
    want = np.maximum(size, min_ratio * size.max())
    centre = (lo + hi) / 2
    return centre - want / 2, centre + want / 2


def _zoom_window(plane: _Plane) -> tuple[np.ndarray, float]:
    """Centre and half-width of the zoom panel around the violation."""
    scenario = plane.trace.scenario
    d_m = scenario.params.safety_distance
    here = plane.poses[:, :2]
    points = [here[sorted(plane.bad)]] if plane.bad else [here]
    if plane.mark is not None and plane.mark.obstacle is not None and plane.bad \
            and 0 <= plane.mark.obstacle < len(scenario.obstacles):
        obstacle = scenario.obstacles[plane.mark.obstacle]
        points.append(np.asarray(obstacle.closest_point(here[sorted(plane.bad)])).reshape(-1, 2))
    pts = np.vstack(points)
    centre = (pts.min(axis=0) + pts.max(axis=0)) / 2
    half = max(8.0 * d_m, 0.6 * float((pts.max(axis=0) - pts.min(axis=0)).max()) + 3.0 * d_m)
    return centre, half


def trajectory_png(trace: reference.Trace, mark: Mark | None, *, title: str, dpi: int = DEFAULT_DPI,
                   extra_agents: Sequence[int] = ()) -> bytes:
    """The run in the plane at the violation instant of ``mark`` (or at the last sample).

    Two panels when there is a violation: the whole run, and a zoom around
    the violating agents (and obstacle) at the violation instant -- on the
    held-input arc when the witness is between samples.

    Parameters
    ----------
    trace : reference.Trace
    mark : Mark or None
        The violation whose instant is shown; None shows the last sample.
    title : str
    dpi : int
    extra_agents : sequence of int
        Further agents to mark as violating.

    Returns
    -------
    bytes
        A PNG image.
    """
    import matplotlib

    plane = _plane(trace, mark, extra_agents)
    scenario = trace.scenario
    d_m = scenario.params.safety_distance
    points = [trace.poses[..., :2].reshape(-1, 2), plane.goals, scenario.goals]
    for obstacle in scenario.obstacles:
        x0, y0, x1, y1 = obstacle.bounds()
        points.append(np.array([[x0 - d_m, y0 - d_m], [x1 + d_m, y1 + d_m]]))
    allp = np.vstack(points)
    lo, hi = _square(allp.min(axis=0), allp.max(axis=0))
    pad = max(0.06 * float((hi - lo).max()), 2 * d_m, 0.1)
    lo, hi = lo - pad, hi + pad
    # the whole-run panel has the data's aspect ratio, quantised so that figures
    # of the same shape are reused (the limits grow to the quantised ratio)
    aspect = round(float((hi - lo)[1] / (hi - lo)[0]) * 20) / 20
    size = hi - lo
    want = np.array([max(size[0], size[1] / aspect), max(size[1], size[0] * aspect)])
    lo, hi = (lo + hi) / 2 - want / 2, (lo + hi) / 2 + want / 2
    centre, half = _zoom_window(plane)
    # a zoom panel only when it shows more than the whole run does
    zoom = mark is not None and 2 * half < 0.6 * float(want.min())
    side, legend_h, top = 4.3, (1.05 if zoom else 1.45), 1.0  # the legend has 3 columns with a zoom, else 2
    w, h = (side, side * aspect) if aspect <= 1 else (side / aspect, side)
    zside = max(h, 3.4) if zoom else 0.0
    with matplotlib.rc_context(_FONT):

        def make() -> tuple[Figure, list]:
            width = max(0.8 + w + (0.9 + zside if zoom else 0.0) + 0.3, 9.0 if zoom else 7.0)
            fig = _new_figure(width, max(h, zside) + legend_h + 0.45 + top, dpi)
            left = (width - (w + (0.9 + zside if zoom else 0.0))) / 2 + 0.2
            axes = [_axes(fig, left, legend_h + 0.45, w, h)]
            if zoom:
                axes.append(_axes(fig, left + w + 0.9, legend_h + 0.45, zside, zside))
            return fig, axes

        fig, axes = _template(("plane", zoom, aspect, dpi), make)
        handles = _draw_plane(axes[0], plane, label_at="start" if zoom else "now")
        axes[0].set_xlim(lo[0], hi[0])
        axes[0].set_ylim(lo[1], hi[1])
        axes[0].set_aspect("equal", adjustable="box")
        if zoom:
            axes[0].set_title("whole run" + (" (indices at the starts)" if trace.n_agents <= 16 else ""), y=1.01)
            _draw_plane(axes[1], plane, label_at="now")
            axes[1].set_xlim(centre[0] - half, centre[0] + half)
            axes[1].set_ylim(centre[1] - half, centre[1] + half)
            axes[1].set_aspect("equal", adjustable="box")
            axes[1].set_title(f"zoom at the violation, {plane.when}", y=1.01)
        else:
            axes[0].set_title(f"whole run, agents at {plane.when}", y=1.01)
        fig.suptitle(title, y=1 - 0.12 / fig.get_size_inches()[1], va="top", fontsize=12)
        fig.legend(handles=handles, loc="lower center", bbox_to_anchor=(0.5, 0.0), ncol=3 if zoom else 2,
                   frameon=False)
        return _png(fig, dpi)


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
            handles = []
            if panel in ("agents", "obstacles"):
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
            elif panel == "lambda2":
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
            else:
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
