"""The run in the plane (:func:`trajectory_png`).

The paths with the obstacles (and their d_m margin), the goals in force,
the communication graph and the agents' footprints (discs of radius d_m) at
the violation instant, the violating agents marked; with a second, zoomed
panel around the violation when the whole run is too large to show it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle as CirclePatch
from matplotlib.patches import Patch, PathPatch
from matplotlib.path import Path as MplPath
from matplotlib.patheffects import withStroke

import reference

from .canvas import _BAD, _FONT, DEFAULT_DPI, _axes, _few_ticks, _new_figure, _png, _template
from .marks import Mark
from .series import pose_at, proximity_edges
from .text import fmt_number

__all__ = ["trajectory_png"]

_GRAPH = "#4c72b0"
_OUTLINE = [withStroke(linewidth=2.5, foreground="white")]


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
    return _Plane(trace, step, poses, trace.goals[step], edges, label, style,
                  frozenset(() if mark is None else mark.agents) | frozenset(extra_agents), _agent_colors(scenario),
                  mark, when, tuple(_obstacle_path(o) for o in scenario.obstacles),
                  tuple(_obstacle_path(o, scenario.params.obstacle_clearance) for o in scenario.obstacles))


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
    grown = scenario.params.obstacle_clearance
    points = [trace.poses[..., :2].reshape(-1, 2), plane.goals, scenario.goals]
    for obstacle in scenario.obstacles:
        x0, y0, x1, y1 = obstacle.bounds()
        points.append(np.array([[x0 - grown, y0 - grown], [x1 + grown, y1 + grown]]))
    allp = np.vstack(points)
    lo, hi = _square(allp.min(axis=0), allp.max(axis=0))
    pad = max(0.06 * float((hi - lo).max()), scenario.params.agent_clearance, 0.1)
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
