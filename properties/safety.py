"""Problem 1.1, safety: ``||p_i(t) - p_j(t)|| >= 2 d_m`` and
``min_{p in O_l} ||p_i(t) - p|| >= d_m`` for all t >= 0.

Checked at the samples and between them.  Between samples each agent
follows the arc of its held input (:mod:`properties.arcs`); the minimum of
each distance over a period is found by the certified branch and bound of
:mod:`properties.extrema`, so a HOLDS is a proof (up to
``options.distance_tolerance``) that the continuous-time trajectory is safe,
and a VIOLATED exhibits a point of the trajectory that is not.

Margins (m): ``min_t min_{i<j} ||p_i - p_j|| - 2 d_m`` for ``safety.agents``
and ``min_t min_{i,l} dist(p_i, O_l) - d_m`` for ``safety.obstacles``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from .arcs import accelerations, arc_positions, speeds
from .extrema import certified_minimum
from .geometry import point_distances, segment_distances, segment_origin_distances, shapes
from .options import Options
from .tracedata import arc_ends, pairs_within, periods
from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["check_agent_safety", "check_obstacle_safety"]


@dataclass(frozen=True)
class _Record:
    """One violation, or the point where the minimum is attained."""

    step: int
    order: int  # 0: at sample t_step, 1: strictly inside [t_step, t_step+1)
    t: float
    agents: tuple[int, ...]
    obstacle: int | None
    value: float
    semantics: Semantics

    def witness(self, note: str) -> Witness:
        return Witness(step=self.step, t=self.t, agents=self.agents, obstacle=self.obstacle, value=self.value,
                       semantics=self.semantics, note=note)


def _extremum_record(k: int, s: float, width: float, t: np.ndarray, agents: tuple[int, ...], obstacle: int | None,
                     value: float) -> _Record:
    """The record of an extremum found at offset ``s`` of period k: at a sample when s is an end."""
    if s <= 0.0:
        return _Record(k, 0, float(t[k]), agents, obstacle, value, Semantics.SAMPLE)
    if s >= width:
        return _Record(k + 1, 0, float(t[k + 1]), agents, obstacle, value, Semantics.SAMPLE)
    return _Record(k, 1, float(t[k] + s), agents, obstacle, value, Semantics.BETWEEN_SAMPLES)


def _finish(pid: str, threshold: float, what: str, sample_min: _Record, sample_viol: list[_Record],
            between_best: _Record | None, between_viol: list[_Record], certified: float,
            options: Options, extra: dict) -> Verdict:
    """Assemble the verdict from the sample and between-samples findings."""
    worst = sample_min
    if between_best is not None and between_best.value < worst.value:
        worst = between_best
    margin = worst.value - threshold
    violations = sample_viol + between_viol
    semantics = "continuous time (held-input arcs between samples)" if options.between_samples else "samples only"
    details = {
        "threshold_m": threshold,
        "margin_at_samples": sample_min.value - threshold,
        "violating_samples": len(sample_viol),
        "violating_between_samples_only": len(between_viol),
        "certified_lower_margin": min(certified, sample_min.value) - threshold,
        "semantics": semantics,
        **extra,
    }
    worst_w = worst.witness(f"minimum {what}")
    if violations:
        first = min(violations, key=lambda r: (r.step, r.order, r.value))
        where = "between samples" if first.semantics is Semantics.BETWEEN_SAMPLES else "at a sample"
        msg = (f"min {what} {worst.value:.6g} m < {threshold:.6g} m; first at step {first.step} "
               f"(t={first.t:.6g} s, {where}); {len(sample_viol)} violating pair-samples, "
               f"{len(between_viol)} only between samples")
        return Verdict(pid, Status.VIOLATED, margin, msg, first.witness(f"{what} {first.value:.6g} m < {threshold:.6g} m ({where})"),
                       worst_w, "m", len(violations), details)
    msg = f"min {what} {worst.value:.6g} m >= {threshold:.6g} m ({semantics}"
    msg += f", certified to {options.distance_tolerance:g} m)" if options.between_samples else ")"
    return Verdict(pid, Status.HOLDS, margin, msg, worst_w, worst_w, "m", 0, details)


def check_agent_safety(trace, options: Options | None = None) -> Verdict:
    """``safety.agents``: every pair keeps ``2 d_m`` at and between the samples.

    Parameters
    ----------
    trace : reference.Trace
    options : Options, optional

    Returns
    -------
    Verdict
        Margin (m) = smallest inter-agent distance over continuous time minus
        2 d_m; the witness is the first violating pair (at a sample, or only
        between samples), else the closest approach.
    """
    opts = Options.from_mapping(options)
    pid = "safety.agents"
    n = trace.n_agents
    if n < 2:
        return Verdict.not_applicable(pid, "fewer than two agents: no pair to keep apart", "m")
    threshold = 2.0 * trace.scenario.params.safety_distance - opts.safety_slack
    pos = trace.poses[..., :2]
    t = np.asarray(trace.t, float)

    # at the samples: nearest neighbours give the minimum, close pairs the violations
    k1 = pos.shape[0]
    flat = pos.reshape(-1, 2)
    spread = float(np.ptp(flat, axis=0).max())
    scale = 2.0 * spread + 1.0
    tree = cKDTree(np.column_stack((flat, np.repeat(np.arange(k1, dtype=float) * scale, n))))
    dist, nearest = tree.query(tree.data, k=2)
    # the nearest other point: on a tie at distance 0 (two agents at one point) the tree may
    # list the other point before the point itself
    other = np.where(nearest[:, 0] == np.arange(len(flat)), nearest[:, 1], nearest[:, 0])
    best = int(np.argmin(dist[:, 1]))
    k, i, j = best // n, best % n, int(other[best]) % n
    sample_min = _Record(k, 0, float(t[k]), tuple(sorted((i, j))), None, float(dist[best, 1]), Semantics.SAMPLE)
    sk, si, sj = pairs_within(pos, threshold)
    sd = np.linalg.norm(pos[sk, si] - pos[sk, sj], axis=1)
    bad = sd < threshold
    sample_viol = [_Record(int(a), 0, float(t[a]), (int(b), int(c)), None, float(d), Semantics.SAMPLE)
                   for a, b, c, d in zip(sk[bad], si[bad], sj[bad], sd[bad])]

    between_best, between_viol, certified, extra = None, [], np.inf, {"candidates": 0, "evaluations": 0}
    if opts.between_samples and trace.n_steps > 0:
        w = periods(trace)
        v = speeds(trace.controls)  # (K, N)
        cutoff = max(threshold, sample_min.value)
        reach = cutoff + 2.0 * float(v.max(initial=0.0)) * float(w.max())
        ck, ci, cj = pairs_within(pos[:-1], reach)
        ends = arc_ends(trace)
        start = pos[ck, ci] - pos[ck, cj]
        end = ends[ck, ci] - ends[ck, cj]
        lip = v[ck, ci] + v[ck, cj]
        acc = accelerations(trace.controls)
        curv = acc[ck, ci] + acc[ck, cj]
        wc = w[ck]
        fa, fb = np.linalg.norm(start, axis=1), np.linalg.norm(end, axis=1)
        lb = 0.5 * (fa + fb - lip * wc)
        keep = lb < cutoff
        chord, _ = segment_origin_distances(start[keep], end[keep])
        sel = np.flatnonzero(keep)[chord - curv[keep] * wc[keep] ** 2 / 8.0 < cutoff]
        ck, ci, cj, start, end, lip, curv, wc = ck[sel], ci[sel], cj[sel], start[sel], end[sel], lip[sel], curv[sel], wc[sel]
        pose_i, pose_j = trace.poses[ck, ci], trace.poses[ck, cj]
        ctrl_i, ctrl_j = trace.controls[ck, ci], trace.controls[ck, cj]

        def position(idx: np.ndarray, s: np.ndarray) -> np.ndarray:
            return arc_positions(pose_i[idx], ctrl_i[idx], s) - arc_positions(pose_j[idx], ctrl_j[idx], s)

        result = certified_minimum(
            wc, lip, curv, position, lambda idx, p: np.linalg.norm(p, axis=1),
            lambda idx, a, b: segment_origin_distances(a, b), start, end,
            cutoff=cutoff, tol=opts.distance_tolerance, max_depth=opts.max_depth,
        )
        extra = {"candidates": int(len(ck)), "evaluations": int(result.evaluations), "search_exhausted": result.exhausted}
        if len(ck):
            certified = float(result.bound.min())
            c = int(np.argmin(result.value))
            s_at = float(result.s[c])
            between_best = _extremum_record(int(ck[c]), s_at, float(wc[c]), t, (int(ci[c]), int(cj[c])), None,
                                            float(result.value[c]))
            sample_d0 = np.linalg.norm(pos[ck, ci] - pos[ck, cj], axis=1)
            sample_d1 = np.linalg.norm(pos[ck + 1, ci] - pos[ck + 1, cj], axis=1)
            only = (result.value < threshold) & (sample_d0 >= threshold) & (sample_d1 >= threshold)
            between_viol = [
                _Record(int(ck[q]), 1, float(t[ck[q]] + result.s[q]), (int(ci[q]), int(cj[q])), None,
                        float(result.value[q]), Semantics.BETWEEN_SAMPLES)
                for q in np.flatnonzero(only)
            ]
    return _finish(pid, threshold, "inter-agent distance", sample_min, sample_viol, between_best, between_viol,
                   certified, opts, extra)


def check_obstacle_safety(trace, options: Options | None = None) -> Verdict:
    """``safety.obstacles``: every agent keeps ``d_m`` from every obstacle at and between the samples.

    Distances: shapely for boxes and polygons, the closed form for discs;
    0 inside an obstacle, so the margin is at least ``-d_m``.

    Returns
    -------
    Verdict
        Margin (m) = smallest agent-obstacle distance over continuous time
        minus d_m; the witness names the agent and the obstacle.
    """
    opts = Options.from_mapping(options)
    pid = "safety.obstacles"
    geo = shapes(trace.scenario.obstacles)
    if not geo:
        return Verdict.not_applicable(pid, "the scenario has no obstacles", "m")
    threshold = float(trace.scenario.params.safety_distance) - opts.safety_slack
    pos = trace.poses[..., :2]
    t = np.asarray(trace.t, float)
    k1, n = pos.shape[:2]
    m = len(geo)
    d = np.stack([point_distances(g, pos.reshape(-1, 2)).reshape(k1, n) for g in geo], axis=-1)  # (K+1, N, M)
    best = np.unravel_index(int(np.argmin(d)), d.shape)
    sample_min = _Record(int(best[0]), 0, float(t[best[0]]), (int(best[1]),), int(best[2]), float(d[best]), Semantics.SAMPLE)
    vk, vi, vl = np.nonzero(d < threshold)
    sample_viol = [_Record(int(a), 0, float(t[a]), (int(b),), int(c), float(d[a, b, c]), Semantics.SAMPLE)
                   for a, b, c in zip(vk, vi, vl)]

    between_best, between_viol, certified, extra = None, [], np.inf, {"candidates": 0, "evaluations": 0}
    if opts.between_samples and trace.n_steps > 0:
        w = periods(trace)
        v = speeds(trace.controls)
        acc = accelerations(trace.controls)
        ends = arc_ends(trace)
        d_end = np.stack([point_distances(g, ends.reshape(-1, 2)).reshape(k1 - 1, n) for g in geo], axis=-1)
        cutoff = max(threshold, sample_min.value)
        lb = 0.5 * (d[:-1] + d_end - v[..., None] * w[:, None, None])
        ck, ci, cl = np.nonzero(lb < cutoff)
        start, end = pos[ck, ci], ends[ck, ci]
        chord = np.empty(len(ck))
        for g in geo:
            mask = cl == g.index
            if mask.any():
                chord[mask] = segment_distances(g, start[mask], end[mask])[0]
        wc = w[ck]
        sel = chord - acc[ck, ci] * wc**2 / 8.0 < cutoff
        ck, ci, cl, start, end, wc = ck[sel], ci[sel], cl[sel], start[sel], end[sel], wc[sel]
        pose_i, ctrl_i = trace.poses[ck, ci], trace.controls[ck, ci]

        def by_obstacle(idx: np.ndarray, fn, *arrays: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            out, frac = np.empty(len(idx)), np.zeros(len(idx))
            obs = cl[idx]
            for g in geo:
                mask = obs == g.index
                if mask.any():
                    r = fn(g, *(a[mask] for a in arrays))
                    if isinstance(r, tuple):
                        out[mask], frac[mask] = r
                    else:
                        out[mask] = r
            return out, frac

        result = certified_minimum(
            wc, v[ck, ci], acc[ck, ci],
            lambda idx, s: arc_positions(pose_i[idx], ctrl_i[idx], s),
            lambda idx, p: by_obstacle(idx, point_distances, p)[0],
            lambda idx, a, b: by_obstacle(idx, segment_distances, a, b),
            start, end, cutoff=cutoff, tol=opts.distance_tolerance, max_depth=opts.max_depth,
        )
        extra = {"candidates": int(len(ck)), "evaluations": int(result.evaluations), "search_exhausted": result.exhausted}
        if len(ck):
            certified = float(result.bound.min())
            c = int(np.argmin(result.value))
            s_at = float(result.s[c])
            between_best = _extremum_record(int(ck[c]), s_at, float(wc[c]), t, (int(ci[c]),), int(cl[c]),
                                            float(result.value[c]))
            only = (result.value < threshold) & (d[ck, ci, cl] >= threshold) & (d[ck + 1, ci, cl] >= threshold)
            between_viol = [
                _Record(int(ck[q]), 1, float(t[ck[q]] + result.s[q]), (int(ci[q]),), int(cl[q]), float(result.value[q]),
                        Semantics.BETWEEN_SAMPLES)
                for q in np.flatnonzero(only)
            ]
    extra["obstacles"] = m
    return _finish(pid, threshold, "agent-obstacle distance", sample_min, sample_viol, between_best, between_viol,
                   certified, opts, extra)
