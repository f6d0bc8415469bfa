"""Certified extrema of a distance along held-input arcs (between samples).

Over one period the curve c(s), s in [0, w], is a relative position of two
agents, ``p_i(s) - p_j(s)``, or an agent's position ``p_i(s)``; the function
is a distance ``f(s) = dist(c(s))`` that is 1-Lipschitz in c.  Two bounds
hold on every sub-interval [a, b] of width h:

* Lipschitz: ``|f'| <= L`` with L the sum of the speeds |v|, so
  ``min f >= (f(a) + f(b) - L h) / 2`` and ``max f <= (f(a) + f(b) + L h) / 2``;
* chord: ``||c''|| <= A`` with A the sum of the accelerations |v omega|, so
  c stays within ``A h^2 / 8`` of the chord [c(a), c(b)] (apply the scalar
  bound |e(s)| <= A (s - a)(b - s) / 2 to u . e for the unit vector u along
  the deviation e); hence ``min f >= dist(chord) - A h^2 / 8`` and, for a
  norm (convex), ``max f <= max(f(a), f(b)) + A h^2 / 8``.

The chord bound is exact for straight motion (A = 0) and converges
quadratically, the Lipschitz bound linearly; both are used.  The search is a
vectorised branch and bound over all candidates at once: a sub-interval is
split until its bound cannot beat the best value found by more than ``tol``,
or cannot reach the cutoff.  The value returned is *achieved* (f at an
actual point of the arc), and ``bound`` is a certified bound on the true
extremum, so the true extremum lies between them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

__all__ = ["Extrema", "certified_minimum", "certified_maximum", "within_intervals"]

Position = Callable[[np.ndarray, np.ndarray], np.ndarray]
Distance = Callable[[np.ndarray, np.ndarray], np.ndarray]
Segment = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True, eq=False)
class Extrema:
    """Result of a certified search over C candidates.

    Attributes
    ----------
    value : ndarray, shape (C,)
        The extremum found: f at an actual point of the curve.
    s : ndarray, shape (C,)
        Time offset (s) in the period where ``value`` is attained.
    bound : ndarray, shape (C,)
        Certified bound on the true extremum (a lower bound for a minimum,
        an upper bound for a maximum).  Either ``|value - bound| <= tol``,
        or the bound is beyond the cutoff (the candidate was pruned).
    evaluations : int
        Number of points of the curve evaluated.
    exhausted : bool
        Whether the depth limit stopped the search before the tolerance was
        met (then ``bound`` is still valid, only looser).
    """

    value: np.ndarray
    s: np.ndarray
    bound: np.ndarray
    evaluations: int
    exhausted: bool


def _improve(best: np.ndarray, best_s: np.ndarray, idx: np.ndarray, f: np.ndarray, s: np.ndarray, sign: float) -> None:
    """In place: best[c] = min (sign=1) or max (sign=-1) of f over rows with idx == c."""
    g = sign * f
    cur = sign * best
    prev = cur.copy()
    np.minimum.at(cur, idx, g)
    better = (g < prev[idx]) & (g == cur[idx])
    best[:] = sign * cur
    best_s[idx[better]] = s[better]


def certified_minimum(
    width: np.ndarray,
    lipschitz: np.ndarray,
    curvature: np.ndarray,
    position: Position,
    distance: Distance,
    segment: Segment,
    start: np.ndarray,
    end: np.ndarray,
    *,
    cutoff: np.ndarray | float,
    tol: float,
    max_depth: int = 60,
) -> Extrema:
    """Minimum over s in [0, width] of ``distance(position(s))`` for each candidate.

    Parameters
    ----------
    width : ndarray, shape (C,)
        Period length (s).
    lipschitz, curvature : ndarray, shape (C,)
        L (m/s) and A (m/s^2) of the curve (see the module docstring).
    position : callable(idx, s) -> (P, 2)
    distance : callable(idx, points) -> (P,)
    segment : callable(idx, a, b) -> (distance to the chord (P,), parameter in [0, 1] of its closest point)
    start, end : ndarray, shape (C, 2)
        The curve at s = 0 and s = width.
    cutoff : float or ndarray (C,)
        Values at or above the cutoff are not of interest: a sub-interval
        whose lower bound reaches it is dropped.
    tol : float
        Accuracy of the minimum (m).
    max_depth : int
        Bisection depth limit.
    """
    width = np.asarray(width, dtype=float)
    c = len(width)
    cutoff = np.broadcast_to(np.asarray(cutoff, dtype=float), (c,))
    everyone = np.arange(c)
    fa_all = distance(everyone, start)
    fb_all = distance(everyone, end)
    best = np.minimum(fa_all, fb_all)
    best_s = np.where(fa_all <= fb_all, 0.0, width)
    bound = np.full(c, np.inf)
    evaluations = 2 * c
    idx, a, b = everyone, np.zeros(c), width.copy()
    pa, pb, fa, fb = np.asarray(start, float), np.asarray(end, float), fa_all, fb_all
    exhausted = False
    for depth in range(max_depth + 1):
        if idx.size == 0:
            break
        h = b - a
        chord, frac = segment(idx, pa, pb)
        lb = np.maximum(chord - curvature[idx] * h * h / 8.0, 0.5 * (fa + fb - lipschitz[idx] * h))
        s_star = a + frac * h
        f_star = distance(idx, position(idx, s_star))
        evaluations += idx.size
        _improve(best, best_s, idx, f_star, s_star, 1.0)
        keep = lb < np.minimum(cutoff[idx], best[idx] - tol)
        np.minimum.at(bound, idx[~keep], lb[~keep])
        if depth == max_depth:
            if keep.any():
                exhausted = True
                np.minimum.at(bound, idx[keep], lb[keep])
            break
        idx, a, b, pa, pb, fa, fb = idx[keep], a[keep], b[keep], pa[keep], pb[keep], fa[keep], fb[keep]
        if idx.size == 0:
            break
        mid = 0.5 * (a + b)
        pm = position(idx, mid)
        fm = distance(idx, pm)
        evaluations += idx.size
        _improve(best, best_s, idx, fm, mid, 1.0)
        idx = np.concatenate((idx, idx))
        a, b = np.concatenate((a, mid)), np.concatenate((mid, b))
        pa, pb = np.concatenate((pa, pm)), np.concatenate((pm, pb))
        fa, fb = np.concatenate((fa, fm)), np.concatenate((fm, fb))
    return Extrema(best, best_s, np.minimum(bound, best), evaluations, exhausted)


def certified_maximum(
    width: np.ndarray,
    lipschitz: np.ndarray,
    curvature: np.ndarray,
    position: Position,
    start: np.ndarray,
    end: np.ndarray,
    *,
    cutoff: np.ndarray | float,
    tol: float,
    max_depth: int = 60,
) -> Extrema:
    """Maximum over s in [0, width] of ``||position(s)||`` for each candidate
    (the length of an edge between two agents; the norm is convex, so the
    chord's largest norm is at an end).  Values at or below ``cutoff`` are
    not of interest.  See :func:`certified_minimum` for the other arguments."""
    width = np.asarray(width, dtype=float)
    c = len(width)
    cutoff = np.broadcast_to(np.asarray(cutoff, dtype=float), (c,))
    everyone = np.arange(c)
    fa_all = np.linalg.norm(start, axis=1)
    fb_all = np.linalg.norm(end, axis=1)
    best = np.maximum(fa_all, fb_all)
    best_s = np.where(fa_all >= fb_all, 0.0, width)
    bound = np.full(c, -np.inf)
    evaluations = 2 * c
    idx, a, b, fa, fb = everyone, np.zeros(c), width.copy(), fa_all, fb_all
    exhausted = False
    for depth in range(max_depth + 1):
        if idx.size == 0:
            break
        h = b - a
        ub = np.minimum(np.maximum(fa, fb) + curvature[idx] * h * h / 8.0, 0.5 * (fa + fb + lipschitz[idx] * h))
        keep = ub > np.maximum(cutoff[idx], best[idx] + tol)
        np.maximum.at(bound, idx[~keep], ub[~keep])
        if depth == max_depth:
            if keep.any():
                exhausted = True
                np.maximum.at(bound, idx[keep], ub[keep])
            break
        idx, a, b, fa, fb = idx[keep], a[keep], b[keep], fa[keep], fb[keep]
        if idx.size == 0:
            break
        mid = 0.5 * (a + b)
        fm = np.linalg.norm(position(idx, mid), axis=1)
        evaluations += idx.size
        _improve(best, best_s, idx, fm, mid, -1.0)
        idx = np.concatenate((idx, idx))
        a, b = np.concatenate((a, mid)), np.concatenate((mid, b))
        fa, fb = np.concatenate((fa, fm)), np.concatenate((fm, fb))
    return Extrema(best, best_s, np.maximum(bound, best), evaluations, exhausted)


def within_intervals(
    width: np.ndarray,
    lipschitz: np.ndarray,
    curvature: np.ndarray,
    position: Position,
    start: np.ndarray,
    end: np.ndarray,
    radius: float,
    *,
    time_tol: float,
    max_depth: int = 60,
) -> list[list[tuple[float, float, bool]]]:
    """When is ``||position(s)|| <= radius`` on [0, width]?  (An edge within R_s.)

    Sub-intervals are classified with the certified bounds: inside when the
    upper bound is <= radius, outside when the lower bound is > radius, and
    split otherwise; one narrower than ``time_tol`` that is still undecided
    takes the state of its midpoint (a crossing located to ``time_tol``).

    Returns
    -------
    list, one per candidate, of (a, b, inside)
        Consecutive maximal sub-intervals covering [0, width], alternating.
    """
    width = np.asarray(width, dtype=float)
    c = len(width)
    idx, a, b = np.arange(c), np.zeros(c), width.copy()
    pa, pb = np.asarray(start, float), np.asarray(end, float)
    fa, fb = np.linalg.norm(pa, axis=1), np.linalg.norm(pb, axis=1)
    done: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    for depth in range(max_depth + 1):
        if idx.size == 0:
            break
        h = b - a
        d = pb - pa
        dd = np.einsum("pk,pk->p", d, d)
        frac = np.where(dd > 0, np.clip(-np.einsum("pk,pk->p", pa, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0), 0.0)
        chord = np.linalg.norm(pa + frac[:, None] * d, axis=1)
        bend = curvature[idx] * h * h / 8.0
        lb = np.maximum(chord - bend, 0.5 * (fa + fb - lipschitz[idx] * h))
        ub = np.minimum(np.maximum(fa, fb) + bend, 0.5 * (fa + fb + lipschitz[idx] * h))
        inside, outside = ub <= radius, lb > radius
        small = ~inside & ~outside & ((h <= time_tol) | (depth == max_depth))
        if small.any():
            mid = 0.5 * (a[small] + b[small])
            inside_mid = np.linalg.norm(position(idx[small], mid), axis=1) <= radius
            inside = inside.copy()
            inside[np.flatnonzero(small)[inside_mid]] = True
            outside = outside.copy()
            outside[np.flatnonzero(small)[~inside_mid]] = True
        decided = inside | outside
        done.append((idx[decided], a[decided], b[decided], inside[decided]))
        rest = ~decided
        idx, a, b, pa, pb, fa, fb = idx[rest], a[rest], b[rest], pa[rest], pb[rest], fa[rest], fb[rest]
        if idx.size == 0:
            break
        mid = 0.5 * (a + b)
        pm = position(idx, mid)
        fm = np.linalg.norm(pm, axis=1)
        idx = np.concatenate((idx, idx))
        a, b = np.concatenate((a, mid)), np.concatenate((mid, b))
        pa, pb = np.concatenate((pa, pm)), np.concatenate((pm, pb))
        fa, fb = np.concatenate((fa, fm)), np.concatenate((fm, fb))
    out: list[list[tuple[float, float, bool]]] = [[] for _ in range(c)]
    if not done:
        return out
    ci = np.concatenate([d[0] for d in done])
    ca = np.concatenate([d[1] for d in done])
    cb = np.concatenate([d[2] for d in done])
    cin = np.concatenate([d[3] for d in done])
    order = np.lexsort((ca, ci))
    for k in order:
        runs = out[ci[k]]
        if runs and runs[-1][2] == bool(cin[k]):
            runs[-1] = (runs[-1][0], float(cb[k]), runs[-1][2])
        else:
            runs.append((float(ca[k]), float(cb[k]), bool(cin[k])))
    return out
