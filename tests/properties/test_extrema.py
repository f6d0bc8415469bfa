"""The certified searches against dense sampling, on random arcs."""

import math

import numpy as np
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
