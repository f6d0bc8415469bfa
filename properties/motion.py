"""Appendix I, no deadlock, and its companion no livelock, made discrete.

Appendix I defines a deadlock as an interval [a, b) of positive length on
which the mean speed ``(1/N) sum_i |p_i'|(t)`` is zero.  On a sampled trace
"zero" needs a threshold and "positive length" a window:

* the team is *stopped* during period k when its mean speed
  ``s_k = (1/N) sum_i |p_i'|`` (|v| of the held control by default,
  ``options.speed_source``) is below ``options.deadlock_speed``;
* a *deadlock* is a window of W consecutive periods (W dt >=
  ``options.deadlock_window``) during all of which the team is stopped while
  at every sample of the window some agent is farther than the goal
  tolerance from its current goal (a finished team is not deadlocked).

``no-deadlock`` margin (m/s): ``min over qualifying windows of
(max_{k in window} s_k - deadlock_speed)`` -- negative exactly when some
window is a deadlock.

Its search robustness (m/s) looks at the team *en route*: the slowest mean
speed over a short window (``options.search_speed_window``, 0.5 s) while some
agent is farther than ``options.approach_radius`` (0.5 m) from its goal, minus
``deadlock_speed``.  A stop begins as a slowdown, and this falls with it; near
the goals an agent slows because it arrives (the CLF (3b) shrinks with the
distance) or circles its goal inside the tolerance band, which the 5 s windows
of the margin cannot tell from a stop.  A team never en route is graded by its
windows as before (``_graded_windows``).

A *livelock* is motion without progress: a window of ``livelock_window``
seconds during which the team moves (mean speed over the window at least
``livelock_speed``, default u_min) but the mean distance to the goals
``D_k = (1/N) sum_i ||p_i - p_gi||`` decreases by less than
``livelock_progress``.  ``no-livelock`` margin (m): ``min over moving
windows of (D_start - D_end - livelock_progress)``.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view

from .options import Options
from .tracedata import goal_tolerance, period_speeds, periods
from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["check_no_deadlock", "check_no_livelock", "mean_speeds"]


def mean_speeds(trace, source: str = "controls") -> np.ndarray:
    """Mean speed of the team over each period (m/s), shape (K,)."""
    return period_speeds(trace, source).mean(axis=1)


def _window(trace, seconds: float) -> int:
    w = periods(trace)
    if len(w) == 0:  # a single sample: no period, so no window fits
        return trace.n_steps + 1
    return max(1, int(np.ceil(seconds / float(np.median(w)) - 1e-9)))


def _goal_distances(trace) -> np.ndarray:
    """(K+1, N): each agent's distance to its current goal at each sample (m)."""
    return np.linalg.norm(trace.poses[..., :2] - trace.goals, axis=-1)


def _away(trace, options: Options) -> np.ndarray:
    """(K+1, N): agent farther than the goal tolerance from its current goal at each sample."""
    return _goal_distances(trace) > goal_tolerance(trace, options)


def _graded_windows(s: np.ndarray, win: int, peak: np.ndarray, threshold: float) -> np.ndarray:
    """Search robustness (m/s) of each window: ``(peak - threshold) * mean / peak`` above the threshold.

    The margin ``peak - threshold`` stays near v_max until a whole window is
    stopped; scaled by the window's mean speed over its peak it falls as the
    team slows, keeps the margin's sign, and is continuous at the threshold.
    """
    excess = peak - threshold
    mean = sliding_window_view(s, win).mean(axis=1)
    return np.where(excess > 0, excess * mean / np.where(peak > 0, peak, 1.0), excess)


def _en_route_speed(s: np.ndarray, distances: np.ndarray, opts: Options, win: int) -> float:
    """Slowest mean speed (m/s) over ``win`` consecutive periods while some agent is farther than
    ``opts.approach_radius`` from its goal at every sample of them; ``nan`` when no such run exists.

    ``s``: (K,) team mean speeds per period; ``distances``: (K+1, N) distances to the goals (m).
    """
    en_route = (distances > opts.approach_radius).any(axis=1)
    if len(s) < win:
        return math.nan
    runs = sliding_window_view(en_route, win + 1).all(axis=1)
    if not runs.any():
        return math.nan
    return float(sliding_window_view(s, win).mean(axis=1)[runs].min())


def check_no_deadlock(trace, options: Options | None = None) -> Verdict:
    """``no-deadlock``: no window of ``deadlock_window`` s with mean speed below
    ``deadlock_speed`` while some agent is away from its goal (module docstring).

    NOT_APPLICABLE when the trace is shorter than the window.
    """
    opts = Options.from_mapping(options)
    pid = "no-deadlock"
    k = trace.n_steps
    win = _window(trace, opts.deadlock_window)
    details = {"window_steps": win, "speed_threshold": opts.deadlock_speed, "speed_source": opts.speed_source}
    if k < win:
        return Verdict.not_applicable(pid, f"the trace has {k} steps, fewer than the {win}-step deadlock window "
                                           f"({opts.deadlock_window:g} s)", "m/s", **details)
    s = mean_speeds(trace, opts.speed_source)
    distances = _goal_distances(trace)
    away = distances > goal_tolerance(trace, opts)
    someone = away.any(axis=1)
    peak = sliding_window_view(s, win).max(axis=1)  # window j: periods j..j+win-1
    qualifies = sliding_window_view(someone, win + 1).all(axis=1)  # samples j..j+win
    t = np.asarray(trace.t, float)
    details["min_mean_speed"] = float(s.min())
    if not qualifies.any():
        return Verdict(pid, Status.HOLDS, np.inf, "no window with an agent away from its goal throughout: nothing can be deadlocked",
                       units="m/s", details=details)
    values = np.where(qualifies, peak - opts.deadlock_speed, np.inf)
    worst = int(np.argmin(values))
    margin = float(values[worst])
    en_route = _en_route_speed(s, distances, opts, _window(trace, opts.search_speed_window))
    robustness = (en_route - opts.deadlock_speed if not math.isnan(en_route)
                  else float(np.where(qualifies, _graded_windows(s, win, peak, opts.deadlock_speed), np.inf).min()))

    def witness(j: int, note: str) -> Witness:
        agents = tuple(np.flatnonzero(away[j]).tolist())
        return Witness(step=j, t=float(t[j]), agents=agents, value=float(peak[j]), semantics=Semantics.WINDOW, note=note)

    dead = np.flatnonzero(values < 0)
    details["deadlocked_windows"] = int(len(dead))
    worst_w = witness(worst, f"peak mean speed {peak[worst]:.6g} m/s over steps {worst}..{worst + win - 1}")
    if len(dead):
        j = int(dead[0])  # the first full window: the stop begins at step j
        end = j + win
        while end < k and s[end] < opts.deadlock_speed and someone[end + 1]:
            end += 1
        details["first_deadlock_steps"] = [j, end - 1]
        msg = (f"deadlock: mean speed below {opts.deadlock_speed:g} m/s from step {j} (t={t[j]:.6g} s) to step "
               f"{end - 1} while {int(away[j].sum())} agent(s) are away from their goals")
        return Verdict(pid, Status.VIOLATED, margin, msg,
                       witness(j, f"stopped for {float(t[end] - t[j]):.6g} s (peak mean speed {peak[j]:.6g} m/s)"),
                       worst_w, "m/s", len(dead), details).graded(robustness)
    msg = (f"no deadlock: every {opts.deadlock_window:g} s window with an agent away from its goal has a mean speed "
           f">= {opts.deadlock_speed:g} m/s at some step (lowest peak {peak[worst]:.6g} m/s)")
    return Verdict(pid, Status.HOLDS, margin, msg, worst_w, worst_w, "m/s", 0, details).graded(robustness)


def check_no_livelock(trace, options: Options | None = None) -> Verdict:
    """``no-livelock``: no window of ``livelock_window`` s in which the team moves
    but the mean distance to the goals shrinks by less than ``livelock_progress``.

    NOT_APPLICABLE when the trace is shorter than the window.
    """
    opts = Options.from_mapping(options)
    pid = "no-livelock"
    k = trace.n_steps
    win = _window(trace, opts.livelock_window)
    moving_speed = float(opts.livelock_speed if opts.livelock_speed is not None else trace.scenario.params.u_min)
    details = {"window_steps": win, "moving_speed": moving_speed, "progress_threshold": opts.livelock_progress}
    if k < win:
        return Verdict.not_applicable(pid, f"the trace has {k} steps, fewer than the {win}-step livelock window "
                                           f"({opts.livelock_window:g} s)", "m", **details)
    s = mean_speeds(trace, opts.speed_source)
    away_agents = _away(trace, opts)  # (K+1, N)
    away = away_agents.any(axis=1)
    dist = _goal_distances(trace).mean(axis=1)  # (K+1,)
    mean_speed = sliding_window_view(s, win).mean(axis=1)
    qualifies = sliding_window_view(away, win + 1).all(axis=1) & (mean_speed >= moving_speed)
    progress = dist[:-win] - dist[win:]
    t = np.asarray(trace.t, float)
    if not qualifies.any():
        return Verdict(pid, Status.HOLDS, np.inf, f"no {opts.livelock_window:g} s window in which the team moves "
                                                   f"(mean speed >= {moving_speed:g} m/s) away from its goals",
                       units="m", details=details)
    values = np.where(qualifies, progress - opts.livelock_progress, np.inf)
    worst = int(np.argmin(values))

    def witness(j: int, note: str) -> Witness:
        return Witness(step=j, t=float(t[j]), agents=tuple(np.flatnonzero(away_agents[j]).tolist()),
                       value=float(progress[j]), semantics=Semantics.WINDOW, note=note)

    live = np.flatnonzero(values < 0)
    details["livelocked_windows"] = int(len(live))
    worst_w = witness(worst, f"progress {progress[worst]:.6g} m over steps {worst}..{worst + win} at mean speed "
                             f"{mean_speed[worst]:.6g} m/s")
    if len(live):
        j = int(live[0])
        msg = (f"livelock: from step {j} (t={t[j]:.6g} s) the team moves at {mean_speed[j]:.4g} m/s on average for "
               f"{opts.livelock_window:g} s but its mean distance to the goals shrinks by only {progress[j]:.4g} m "
               f"(< {opts.livelock_progress:g} m)")
        return Verdict(pid, Status.VIOLATED, float(values[worst]), msg,
                       witness(j, f"progress {progress[j]:.6g} m over {win} steps"), worst_w, "m", len(live), details)
    msg = f"no livelock: every moving {opts.livelock_window:g} s window makes >= {opts.livelock_progress:g} m progress"
    return Verdict(pid, Status.HOLDS, float(values[worst]), msg, worst_w, worst_w, "m", 0, details)
