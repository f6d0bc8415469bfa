"""The certified searches: which bound prunes a piece, the bound reported, the evaluation counts, the depth limit.

Each test isolates one bound of the module docstring on a curve worked out
by hand: the chord bound ``A h^2 / 8`` (for a straight line any A >= 0 is a
valid, loose, curvature bound), the Lipschitz bounds ``(f(a) + f(b) -/+ L h) / 2``,
and the bisection depth (60 by default, as ``Options.max_depth``).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from properties.extrema import certified_maximum, certified_minimum, within_intervals

from .test_extrema import _arc, _maximum, _minimum


def _line(x0, y0, vx, width, curvature=0.0):
    """p(s) = (x0 + vx s, y0) on [0, width], declared with the curvature bound ``curvature``."""

    def position(idx, s):
        s = np.asarray(s, float)
        return np.column_stack((x0 + vx * s, np.full_like(s, y0)))

    w = np.array([float(width)])
    return position, np.array([abs(vx)]), np.array([curvature]), w, position(None, [0.0]), position(None, w)


def test_a_minimum_within_tol_of_its_chord_bound_is_pruned_at_once():
    # p(s) = (s - 0.25, 1), A = 4e-9: chord 1 (at s = 0.25), bound 1 - A / 8 = 1 - 5e-10 >= 1 - tol
    res = _minimum(_line(-0.25, 1.0, 1.0, 1.0, curvature=4e-9))
    assert res.value.tolist() == [1.0] and res.s.tolist() == [0.25] and res.evaluations == 3
    assert res.bound[0] == pytest.approx(1.0 - 5e-10, abs=1e-16)


def test_the_lipschitz_lower_bound_prunes_what_the_chord_bound_cannot():
    # p(s) = (2 + s, 0) on [0, 1], A = 100: chord 2 - 12.5 < 0, but (f(a) + f(b) - L h) / 2 = (2 + 3 - 1) / 2 = 2
    # reaches the cutoff 1.5
    res = _minimum(_line(2.0, 0.0, 1.0, 1.0, curvature=100.0), cutoff=1.5)
    assert res.value.tolist() == [2.0] and res.bound.tolist() == [2.0] and res.evaluations == 3


def test_the_lipschitz_upper_bound_prunes_what_the_chord_bound_cannot():
    # p(s) = (2 + s, 0) on [0, 1], A = 100: max(f) + 12.5, but (2 + 3 + 1) / 2 = 3 = the end's value
    res = _maximum(_line(2.0, 0.0, 1.0, 1.0, curvature=100.0))
    assert res.value.tolist() == [3.0] and res.s.tolist() == [1.0] and res.bound.tolist() == [3.0]
    assert res.evaluations == 2


def test_a_maximum_within_tol_of_its_chord_bound_is_pruned_at_once():
    # p(s) = (2 s, 1) on [0, 0.5], A = 1.6e-8: the chord bound sqrt(2) + A (0.5)^2 / 8 = sqrt(2) + 5e-10 is within
    # tol of the end's value; the Lipschitz bound (1 + sqrt(2) + 1) / 2 is not
    res = _maximum(_line(0.0, 1.0, 2.0, 0.5, curvature=1.6e-8))
    assert res.value[0] == pytest.approx(math.sqrt(2.0), abs=1e-15) and res.s.tolist() == [0.5]
    assert res.bound[0] == pytest.approx(math.sqrt(2.0) + 5e-10, abs=1e-16) and res.evaluations == 2


def test_the_bound_of_a_pruned_maximum_is_its_chord_bound():
    # an arc of radius 0.2 around (0, 7.8), 1 rad of it in 2 s centred on its top (0, 8), the farthest point,
    # reached at the midpoint s = 1; A = 0.2 * 0.5^2 = 0.05.  With tol = 0.01 both halves are pruned: their
    # chord bound 8 + A 1^2 / 8 = 8.00625 (the Lipschitz bound (7.976 + 8 + 0.1) / 2 is larger)
    res = _maximum(_arc((0.0, 7.8), 0.2, math.pi / 2 - 0.5, 0.5, 2.0), tol=0.01)
    assert res.value[0] == pytest.approx(8.0, abs=1e-12) and res.s.tolist() == [1.0]
    assert res.bound[0] == pytest.approx(8.0 + 0.05 / 8, abs=1e-12)
    assert res.evaluations == 3 and res.exhausted is False


def test_a_depth_one_search_counts_the_ends_and_each_point_it_evaluates():
    # maximum: the two ends and the midpoint; minimum: the ends, the chord's closest point of [0, w], the
    # midpoint, and the closest points of the two halves
    bulge = _arc((0.0, 0.2), 1.0, math.pi / 2 - 2.0, 0.5, 8.0)
    top = _maximum(bulge, max_depth=1)
    assert top.evaluations == 3 and top.exhausted is True and top.value[0] == pytest.approx(1.2, abs=1e-12)
    dip = _arc((0.0, 1.999), 1.0, -math.pi / 2 - 0.5, 0.25, 4.0)
    low = _minimum(dip, max_depth=1)
    assert low.evaluations == 6 and low.exhausted is True and low.value[0] == pytest.approx(0.999, abs=1e-12)


def test_within_intervals_stops_after_sixty_halvings_by_default():
    # p(s) = (0.25 + 2^30 s, 0) on [0, 1] (exact at every dyadic s used), R = 0.5 + 3 * 2^-33: it leaves the disc
    # at s_c = 2^-32 + 3 * 2^-63.  With time_tol 0 the piece [2^-32, 2^-32 + 2^-60] holding s_c reaches depth 60
    # undecided, and its midpoint 2^-32 + 2^-61 is outside; at depth 61 the piece [2^-32, 2^-32 + 2^-61]
    # has the midpoint 2^-32 + 2^-62 <= s_c, inside
    position, lip, acc, w, start, end = _line(0.25, 0.0, 2.0**30, 1.0)
    radius = 0.5 + 3 * 2.0**-33
    runs = within_intervals(w, lip, acc, position, start, end, radius, time_tol=0.0)[0]
    assert runs == [(0.0, 2.0**-32, True), (2.0**-32, 1.0, False)]
    deeper = within_intervals(w, lip, acc, position, start, end, radius, time_tol=0.0, max_depth=61)[0]
    assert deeper == [(0.0, 2.0**-32 + 2.0**-61, True), (2.0**-32 + 2.0**-61, 1.0, False)]


def test_undecided_pieces_of_several_candidates_take_each_its_own_midpoint():
    # p(s) = (0.5 + s, 0) and (0.53 + s, 0) on [0, 1], R = 0.8: crossings at 0.3 and 0.27, both in the piece
    # [0.25, 0.3125] (time_tol 0.1) at the same depth; its midpoint 0.28125 is inside for the first (0.78125)
    # and outside for the second (0.81125)
    first, second = _line(0.5, 0.0, 1.0, 1.0), _line(0.53, 0.0, 1.0, 1.0)

    def position(idx, s):
        idx = np.asarray(idx)
        return np.where((idx == 0)[:, None], first[0](idx, s), second[0](idx, s))

    w = np.array([1.0, 1.0])
    start, end = np.vstack((first[4], second[4])), np.vstack((first[5], second[5]))
    runs = within_intervals(w, np.ones(2), np.zeros(2), position, start, end, 0.8, time_tol=0.1)
    assert runs == [[(0.0, 0.3125, True), (0.3125, 1.0, False)], [(0.0, 0.25, True), (0.25, 1.0, False)]]


def test_a_minimum_at_the_start_of_the_period_is_known_before_any_search():
    # a quarter of the unit circle around (0, 0.1), from its lowest point (0, -0.9) to (1, 0.1) in 1 s: the
    # distance sqrt(1.01 + 0.2 sin(phi)) is least, 0.9, at s = 0; the chord's closest point (0.45, -0.45) and
    # those of the halves are inside the period, so no point the search evaluates is the start
    quarter = _arc((0.0, 0.1), 1.0, -math.pi / 2, math.pi / 2, 1.0)
    res = _minimum(quarter, max_depth=1)
    assert res.value[0] == pytest.approx(0.9, abs=1e-15) and res.s.tolist() == [0.0]
    assert res.evaluations == 6 and res.exhausted is True and res.bound[0] < 0.9


def test_a_depth_limit_reached_by_some_pieces_only_is_reported_with_their_bound():
    # the same quarter circle with max_depth = 2: some of the last pieces are pruned, the others still undecided
    # at the depth limit; the search is exhausted and its bound is theirs, below the value found
    quarter = _arc((0.0, 0.1), 1.0, -math.pi / 2, math.pi / 2, 1.0)
    res = _minimum(quarter, max_depth=2)
    assert res.value[0] == pytest.approx(0.9, abs=1e-15) and res.evaluations == 12
    assert res.exhausted is True and res.bound[0] < 0.9 - 1e-3


def test_a_maximum_search_stopped_at_the_depth_limit_says_so_with_its_bound():
    # a quarter of the unit circle around (0, 0.1) from its top (0, 1.1), the farthest point, in 1 s, with
    # max_depth = 2: the pieces next to the start are still undecided at the limit, so the bound stays above 1.1
    quarter = _arc((0.0, 0.1), 1.0, math.pi / 2, math.pi / 2, 1.0)
    res = _maximum(quarter, max_depth=2)
    assert res.value[0] == pytest.approx(1.1, abs=1e-15) and res.s.tolist() == [0.0] and res.evaluations == 5
    assert res.exhausted is True and res.bound[0] > 1.1 + 1e-3
