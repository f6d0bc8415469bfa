"""The certified searches against dense sampling, on random arcs."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from properties.arcs import accelerations, arc_positions, speeds
from properties.extrema import certified_maximum, certified_minimum, within_intervals
from properties.geometry import segment_origin_distances

coord = st.floats(-1, 1)
speed = st.floats(-3, 3)
turn = st.floats(-40, 40)


def _pair(pi, ui, pj, uj, width):
    pi, ui, pj, uj = (np.asarray(a, float)[None] for a in (pi, ui, pj, uj))

    def position(idx, s):
        return arc_positions(pi[idx], ui[idx], s) - arc_positions(pj[idx], uj[idx], s)

    lip = speeds(ui) + speeds(uj)
    acc = accelerations(ui) + accelerations(uj)
    w = np.array([width])
    start = position(np.array([0]), np.array([0.0]))
    end = position(np.array([0]), w)
    dense = np.linspace(0, width, 20001)
    f = np.linalg.norm(position(np.zeros(len(dense), int), dense), axis=1)
    return position, lip, acc, w, start, end, dense, f


@settings(max_examples=60)
@given(x=coord, y=coord, a=st.floats(-4, 4), b=st.floats(-4, 4), vi=speed, vj=speed, wi=turn, wj=turn)
def test_minimum_is_achieved_and_certified(x, y, a, b, vi, vj, wi, wj):
    position, lip, acc, w, start, end, dense, f = _pair([x, y, a], [vi, wi], [0, 0, b], [vj, wj], 0.1)
    tol = 1e-9
    res = certified_minimum(w, lip, acc, position, lambda i, p: np.linalg.norm(p, axis=1),
                            lambda i, p, q: segment_origin_distances(p, q), start, end, cutoff=np.inf, tol=tol)
    value, bound, s = res.value[0], res.bound[0], res.s[0]
    assert bound <= f.min() + 1e-12  # a proven lower bound
    assert value <= f.min() + 1e-9  # as good as dense sampling
    assert value - bound <= tol + 1e-12
    assert math.isclose(np.linalg.norm(position(np.array([0]), np.array([s]))[0]), value, abs_tol=1e-12)  # achieved


@settings(max_examples=60)
@given(x=coord, y=coord, a=st.floats(-4, 4), b=st.floats(-4, 4), vi=speed, vj=speed, wi=turn, wj=turn)
def test_maximum_is_achieved_and_certified(x, y, a, b, vi, vj, wi, wj):
    position, lip, acc, w, start, end, dense, f = _pair([x, y, a], [vi, wi], [0, 0, b], [vj, wj], 0.1)
    res = certified_maximum(w, lip, acc, position, start, end, cutoff=-np.inf, tol=1e-9)
    assert res.bound[0] >= f.max() - 1e-12
    assert res.value[0] >= f.max() - 1e-9
    assert res.bound[0] - res.value[0] <= 1e-9 + 1e-12


def test_cutoff_prunes_far_candidates():
    position, lip, acc, w, start, end, _, f = _pair([1, 0, 0], [0.1, 0], [0, 0, 0], [0, 0], 0.1)
    res = certified_minimum(w, lip, acc, position, lambda i, p: np.linalg.norm(p, axis=1),
                            lambda i, p, q: segment_origin_distances(p, q), start, end, cutoff=0.5, tol=1e-9)
    assert res.bound[0] >= 0.5 and res.evaluations <= 4


def test_within_intervals_locates_both_crossings_of_a_half_turn():
    # agent 0 at the origin, agent 1 half-turns around (1.6, 0) with radius 0.2: it is
    # beyond 1.7 m exactly while its angle from the circle's bottom is in (phi0, pi - phi0)
    r, c, radius, dt = 0.2, 1.6, 1.7, 0.1
    omega = math.pi / dt
    position, lip, acc, w, start, end, dense, f = _pair([c, -r, 0], [r * omega, omega], [0, 0, 0], [0, 0], dt)
    runs = within_intervals(w, lip, acc, position, start, end, radius, time_tol=1e-9)[0]
    assert [inside for _, _, inside in runs] == [True, False, True]
    # |(c + r sin(phi), -r cos(phi))| = radius  =>  c^2 + r^2 + 2 c r sin(phi) = radius^2
    phi = math.asin((radius**2 - c**2 - r**2) / (2 * c * r))
    assert math.isclose(runs[0][1], phi / omega, abs_tol=2e-9)
    assert math.isclose(runs[1][1], (math.pi - phi) / omega, abs_tol=2e-9)
    assert runs[-1][1] == dt


# -- within_intervals on curves worked out by hand ----------------------------------------------------


def _line(x0, y0, vx, width):
    """p(s) = (x0 + vx s, y0) on [0, width]: straight, so the chord bounds are exact."""

    def position(idx, s):
        s = np.asarray(s, float)
        return np.column_stack((x0 + vx * s, np.full_like(s, y0)))

    w = np.array([float(width)])
    return position, np.array([abs(vx)]), np.array([0.0]), w, position(None, [0.0]), position(None, w)


def _runs(curve, radius, **kw):
    position, lip, acc, w, start, end = curve
    return within_intervals(w, lip, acc, position, start, end, radius, **kw)[0]


def test_an_undecided_piece_takes_the_state_of_its_midpoint():
    # p(s) = (0.5 + s, 0) leaves the disc of radius R at t_c = R - 0.5.  With time_tol = 0.1 the piece
    # holding t_c is bisected down to width 1/16: [0.25, 0.3125] for t_c in it, midpoint 0.28125
    line = _line(0.5, 0.0, 1.0, 1.0)
    assert _runs(line, 0.8, time_tol=0.1) == [(0.0, 0.3125, True), (0.3125, 1.0, False)]  # midpoint inside
    assert _runs(line, 0.77, time_tol=0.1) == [(0.0, 0.25, True), (0.25, 1.0, False)]    # midpoint outside
    assert _runs(line, 0.78125, time_tol=0.1) == [(0.0, 0.3125, True), (0.3125, 1.0, False)]  # on the circle
    # a piece exactly time_tol wide is not split again: t_c = 0.29 lies in [0.28125, 0.3125] of the next level
    assert _runs(line, 0.79, time_tol=0.0625) == [(0.0, 0.3125, True), (0.3125, 1.0, False)]
    assert _runs(line, 0.79, time_tol=0.03125) == [(0.0, 0.28125, True), (0.28125, 1.0, False)]


def test_the_depth_limit_decides_by_midpoint_too():
    # time_tol 0: only the depth limit stops; after 3 halvings the piece [0.25, 0.375] holds t_c = 0.3,
    # and its midpoint 0.3125 is outside
    assert _runs(_line(0.5, 0.0, 1.0, 1.0), 0.8, time_tol=0.0, max_depth=3) == [(0.0, 0.25, True),
                                                                                (0.25, 1.0, False)]


def test_touching_the_radius_counts_as_within():
    # p(s) = (s - 0.28125, 0.8): at distance exactly 0.8 only at s = 0.28125, the midpoint of [0.25, 0.3125]
    runs = _runs(_line(-0.28125, 0.8, 1.0, 1.0), 0.8, time_tol=0.1)
    assert runs == [(0.0, 0.25, False), (0.25, 0.3125, True), (0.3125, 1.0, False)]


def test_no_candidate_no_runs():
    empty = np.empty((0, 2))
    assert within_intervals(np.empty(0), np.empty(0), np.empty(0), None, empty, empty, 1.0, time_tol=1e-9) == []


def _arc(center, r, phi0, omega, width):
    """p(s) = center + r (cos, sin)(phi0 + omega s): uniform circular motion, |p''| = r omega^2."""
    c = np.asarray(center, float)

    def position(idx, s):
        phi = phi0 + omega * np.asarray(s, float)
        return c + r * np.column_stack((np.cos(phi), np.sin(phi)))

    w = np.array([float(width)])
    return position, np.array([abs(r * omega)]), np.array([r * omega**2]), w, position(None, [0.0]), position(None, w)


def test_a_dip_hidden_inside_a_long_period_is_found():
    # a unit circle centred 1.999 m above the origin: its lowest point (0, 0.999) is reached at s = 2 of a
    # 4 s period; the chord of the whole period is r (1 - cos 0.5) = 0.122 m higher, the bound A h^2 / 8
    # = 0.125 m just covers it, and the Lipschitz bound (f(a) + f(b) - L h) / 2 = 0.72 m is below R = 1
    arc = _arc((0.0, 1.999), 1.0, -math.pi / 2 - 0.5, 0.25, 4.0)
    runs = _runs(arc, 1.0, time_tol=1e-9)
    assert [inside for _, _, inside in runs] == [False, True, False]
    # |p(s)| = 1 where 1.999^2 + 1 - 2 (1.999) cos(theta) = 1, theta the angle from the bottom
    theta = math.acos(1.999 / 2)
    assert math.isclose(runs[0][1], 2 - theta / 0.25, abs_tol=1e-8)
    assert math.isclose(runs[1][1], 2 + theta / 0.25, abs_tol=1e-8)


def test_a_bulge_outside_inside_a_long_period_is_found():
    # a unit circle centred at (0, 0.2), 4 rad of it in 8 s around its top (1.2 m from the origin): both
    # ends are sqrt(1.04 + 0.4 cos 2) = 0.935 m away, inside R = 1; the Lipschitz bound
    # (f(a) + f(b) + L h) / 2 = 2.93 m does not decide the period
    arc = _arc((0.0, 0.2), 1.0, math.pi / 2 - 2.0, 0.5, 8.0)
    position, _, _, _, start, end = arc
    assert np.linalg.norm(start) == pytest.approx(math.sqrt(1.04 + 0.4 * math.cos(2.0)))
    runs = _runs(arc, 1.0, time_tol=1e-9)
    assert [inside for _, _, inside in runs] == [True, False, True]
    # |p| = 1 where 1.04 + 0.4 sin(phi) = 1: phi = -asin(0.1) and pi + asin(0.1)
    phi = -math.asin(0.1)
    assert math.isclose(runs[0][1], (phi - (math.pi / 2 - 2.0)) / 0.5, abs_tol=1e-8)
    assert math.isclose(runs[1][1], (math.pi - phi - (math.pi / 2 - 2.0)) / 0.5, abs_tol=1e-8)


# -- certified_minimum / certified_maximum: evaluation counts, cutoffs at the value, depth limit ------


def _norm(i, p):
    return np.linalg.norm(p, axis=1)


def _origin_segment(i, a, b):
    return segment_origin_distances(a, b)


def _minimum(curve, **kw):
    position, lip, acc, w, start, end = curve
    kw.setdefault("cutoff", np.inf)
    kw.setdefault("tol", 1e-9)
    return certified_minimum(w, lip, acc, position, _norm, _origin_segment, start, end, **kw)


def _maximum(curve, **kw):
    position, lip, acc, w, start, end = curve
    kw.setdefault("cutoff", -np.inf)
    kw.setdefault("tol", 1e-9)
    return certified_maximum(w, lip, acc, position, start, end, **kw)


def test_a_straight_pass_is_solved_by_its_chord_in_one_evaluation():
    # p(s) = (s - 0.25, 1): the chord bound is exact, its closest point s = 0.25 is evaluated and the
    # search stops: the two ends and that point
    res = _minimum(_line(-0.25, 1.0, 1.0, 1.0))
    assert res.value.tolist() == [1.0] and res.s.tolist() == [0.25] and res.bound.tolist() == [1.0]
    assert res.evaluations == 3 and res.exhausted is False
    # an interval whose bound equals the best value found cannot improve it, even with tol = 0
    assert _minimum(_line(-0.25, 1.0, 1.0, 1.0), tol=0.0).evaluations == 3


def test_a_straight_edge_is_longest_at_an_end_and_the_first_end_on_a_tie():
    two = [_line(-0.5, 1.0, 1.0, 1.0), _line(-0.25, 1.0, 1.0, 1.0)]
    position = lambda idx, s: np.where(np.asarray(idx)[:, None] == 0, two[0][0](idx, s), two[1][0](idx, s))  # noqa: E731
    w = np.array([1.0, 1.0])
    start = np.vstack((two[0][4], two[1][4]))
    end = np.vstack((two[0][5], two[1][5]))
    res = certified_maximum(w, np.ones(2), np.zeros(2), position, start, end, cutoff=-np.inf, tol=1e-9)
    assert res.value == pytest.approx([math.hypot(0.5, 1.0), math.hypot(0.75, 1.0)])
    assert res.s.tolist() == [0.0, 1.0]  # equal ends: the first
    assert res.evaluations == 4 and res.exhausted is False and np.array_equal(res.bound, res.value)
    assert _maximum(_line(-0.25, 1.0, 1.0, 1.0), tol=0.0).evaluations == 2


def test_a_minimum_at_both_ends_is_reported_at_the_first():
    # p(s) = (0, 1 + s (1 - s)) on [0, 1]: |p| = 1 at both ends exactly, larger between; |p'| <= 1, |p''| = 2
    def position(idx, s):
        s = np.asarray(s, float)
        return np.column_stack((np.zeros_like(s), 1.0 + s * (1.0 - s)))

    ends = position(None, [0.0, 1.0])
    res = certified_minimum(np.array([1.0]), np.array([1.0]), np.array([2.0]), position, _norm, _origin_segment,
                            ends[:1], ends[1:], cutoff=np.inf, tol=1e-9)
    assert res.value.tolist() == [1.0] and res.s.tolist() == [0.0]


def test_the_depth_limit_leaves_a_valid_but_looser_bound():
    # the dip of test_a_dip_hidden...: the minimum 0.999 is at s = 2 of the 4 s period
    arc = _arc((0.0, 1.999), 1.0, -math.pi / 2 - 0.5, 0.25, 4.0)
    deep = _minimum(arc)
    assert deep.exhausted is False and deep.value[0] == pytest.approx(0.999, abs=1e-9)
    assert deep.value[0] - 1e-9 <= deep.bound[0] <= 0.999
    shallow = _minimum(arc, max_depth=1)
    assert shallow.exhausted is True and shallow.bound[0] < deep.bound[0] - 1e-6 and shallow.bound[0] <= 0.999
    assert shallow.evaluations < deep.evaluations
    bulge = _arc((0.0, 0.2), 1.0, math.pi / 2 - 2.0, 0.5, 8.0)
    top = _maximum(bulge)
    assert top.exhausted is False and top.value[0] == pytest.approx(1.2, abs=1e-9) and top.s[0] == pytest.approx(4.0)
    cut = _maximum(bulge, max_depth=1)
    assert cut.exhausted is True and cut.bound[0] > top.bound[0] + 1e-6 and cut.bound[0] >= 1.2


def test_no_candidates_no_search():
    empty = np.empty((0, 2))
    res = certified_minimum(np.empty(0), np.empty(0), np.empty(0), None, _norm, _origin_segment, empty, empty,
                            cutoff=np.inf, tol=1e-9)
    assert res.value.shape == res.bound.shape == (0,) and res.evaluations == 0 and res.exhausted is False
    res = certified_maximum(np.empty(0), np.empty(0), np.empty(0), None, empty, empty, cutoff=-np.inf, tol=1e-9)
    assert res.value.shape == (0,) and res.evaluations == 0 and res.exhausted is False
