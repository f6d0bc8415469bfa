"""Connectivity between samples: which edges the certified bounds fix, which they leave to the crossing search.

An edge whose length provably stays within R_s over a period is fixed in,
one provably beyond R_s is left out, and only the others are searched for
crossings (``details["periods_with_crossings"]`` counts the periods with
such an edge).  Each test puts one bound at work alone: the chord bound
``A h^2 / 8``, the Lipschitz bounds ``(f(a) + f(b) -/+ L h) / 2``, a lower
bound exactly at R_s, and the depth limit of the crossing search.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from properties import Options, Semantics, Status, check_maintained_connectivity, check_proximity_connectivity

from .builders import scenario, trace


def test_an_edge_fixed_by_the_chord_bound_needs_no_crossing_search():
    # agents 0 (4, 7) and 1 (5, 7) both head north with (v, omega) = (1, 1) for dt = 1 s: the same arc shifted,
    # so their edge stays 1 m.  Chord bound 1 + A h^2 / 8 = 1 + 2 / 8 = 1.25 <= 1.7 fixes it; the Lipschitz
    # bound (1 + 1 + 2) / 2 = 2 alone would not
    s = scenario([(4.0, 7.0, math.pi / 2), (5.0, 7.0, math.pi / 2)], goals=[(12, 0), (12, 1)], dt=1.0, v_max=1.0)
    v = check_proximity_connectivity(trace(s, np.ones((1, 2, 2))))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(2.0)
    assert v.details["periods_with_crossings"] == 0


def _spinner():
    """Group 0: agents 0 (10, 5), 2 (11.5, 5) and 1 (13, 5), a path 0 - 2 - 1 with 1.5 m hops; agent 1 spins
    on a circle of radius 0.0025 m ((v, omega) = (0.05, 20), A = 1 m/s^2) for dt = 4 s.  Agent 3, alone in
    group 1 at (30, 5), drives at 1 m/s, so pairs up to 1.7 + 2 * 1 * 4 m apart are candidates."""
    s = scenario([(10.0, 5.0, 0.0), (13.0, 5.0, 0.0), (11.5, 5.0, 0.0), (30.0, 5.0, 0.0)],
                 goals=[(40, 0), (40, 1), (40, 2), (40, 3)], groups=[0, 0, 0, 1], dt=4.0, v_max=1.0, omega_max=20.0)
    u = np.zeros((1, 4, 2))
    u[0, 1] = (0.05, 20.0)
    u[0, 3] = (1.0, 0.0)
    return trace(s, u)


def test_the_lipschitz_bounds_decide_edges_the_chord_bound_cannot():
    # edge 2-1 (1.5 +- 0.005 m): chord bound 1.5 + A h^2 / 8 = 3.5, Lipschitz (f(a) + f(b) + 0.05 * 4) / 2
    # ~ 1.6 <= 1.7: fixed in.  Edge 0-1 (3 +- 0.005 m, a candidate): chord bound 3 - 2 = 1 <= 1.7, Lipschitz
    # (f(a) + f(b) - 0.2) / 2 ~ 2.9 > 1.7: left out.  Nothing is left to search
    v = check_proximity_connectivity(_spinner())
    assert v.status is Status.HOLDS and v.margin == pytest.approx(1.0)
    assert v.details["periods_with_crossings"] == 0
    assert v.details["min_lambda2_at_samples"] == pytest.approx(1.0)


def test_an_edge_whose_lower_bound_is_exactly_r_s_is_searched():
    # R_s = 1.25: agent 1 passes agent 0 (10, 5) straight along y = 6.25, from x = 9.5 to 10.5 in dt = 1 s:
    # the chord is exactly 1.25 m from agent 0 (at x = 10), the Lipschitz bound sqrt(0.25 + 1.5625) - 0.5 less,
    # so the edge is neither fixed in nor out.  Agent 2 at (10, 5.625) keeps the group connected throughout
    s = scenario([(10.0, 5.0, 0.0), (9.5, 6.25, 0.0), (10.0, 5.625, 0.0)], goals=[(30, 0), (30, 1), (30, 2)],
                 sensing_radius=1.25, dt=1.0, v_max=1.0)
    u = np.zeros((1, 3, 2))
    u[0, 1, 0] = 1.0
    v = check_proximity_connectivity(trace(s, u))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(1.0)
    assert v.details["periods_with_crossings"] == 1


# Agent 0 rests at (3, 2); agent 1 runs 1 rad of a circle of radius 0.2 around (3, 9.8) in dt = 2 s,
# centred on its top, the point farthest from agent 0: 7.8 + 0.2 cos(0.5) = 7.97609 m away at both samples
# (to first order), 8 m at t = 1 s.  With R_s = 7.999 the edge breaks in the middle of the period; the
# chord bound max(f) + A h^2 / 8 = 7.97609 + 0.025 = 8.00109 m (A = 0.2 * 0.5^2 = 0.05) leaves it to the
# crossing search, by 0.0021 m.
R_FAR = 7.999


def _far_arc():
    phi0 = math.pi / 2 - 0.5
    start = (3.0 + 0.2 * math.cos(phi0), 9.8 + 0.2 * math.sin(phi0), phi0 + math.pi / 2)
    s = scenario([(3.0, 2.0, 0.0), start], goals=[(20, 0), (20, 1)], sensing_radius=R_FAR, dt=2.0)
    return trace(s, np.array([[[0.0, 0.0], [0.1, 0.5]]]), edges=[[(0, 1)]])


def test_an_edge_bulging_out_by_nearly_the_chord_bound_is_found():
    # |p_1 - p_0|^2 = 7.8^2 + 0.2^2 + 2 (7.8)(0.2) cos(psi), psi = 0.5 (s - 1) the angle from the top:
    # beyond R_s for |psi| < psi0
    psi0 = math.acos((R_FAR**2 - 7.8**2 - 0.2**2) / (2 * 7.8 * 0.2))
    for check in (check_proximity_connectivity, check_maintained_connectivity):
        v = check(_far_arc())
        assert v.status is Status.VIOLATED and v.count == 1 and v.margin == -1.0
        w = v.witness
        assert (w.step, w.agents, w.semantics) == (0, (0,), Semantics.BETWEEN_SAMPLES)
        assert w.t == pytest.approx(1.0, abs=1e-7)
        piece = [float(x) for x in w.note.split(" on [")[1].split("] s")[0].split(", ")]
        assert piece == pytest.approx([1.0 - psi0 / 0.5, 1.0 + psi0 / 0.5], abs=2e-7)
        assert v.details["periods_with_crossings"] == 1


def _full_circle():
    """Agent 0 rests at (6, 3); agent 1 runs a full circle of radius 0.25 in dt = 2 s around (7.6, 3),
    from its point nearest agent 0: |p_1 - p_0|^2 = 1.6^2 + 0.25^2 - 0.8 cos(pi s)."""
    s = scenario([(6.0, 3.0, 0.0), (7.35, 3.0, -math.pi / 2)], goals=[(12, 0), (12, 1)], dt=2.0, v_max=1.0)
    return trace(s, np.array([[[0.0, 0.0], [0.25 * math.pi, math.pi]]]))


def test_the_crossings_are_located_to_the_time_tolerance():
    # beyond 1.7 m for cos(pi s) < (2.6225 - 2.89) / 0.8 = -0.334375
    a = math.acos(-0.334375) / math.pi
    v = check_proximity_connectivity(_full_circle())
    piece = [float(x) for x in v.witness.note.split(" on [")[1].removesuffix("] s").split(", ")]
    assert piece == pytest.approx([a, 2.0 - a], abs=2e-7)


def test_the_depth_limit_of_the_crossing_search_is_the_option():
    # max_depth = 3: [0, 0.5] is decided inside at depth 2 (its Lipschitz bound (1.35 + 1.6194 + 0.3927) / 2
    # = 1.681 <= 1.7), and [0.5, 0.75], [0.75, 1] reach the depth limit undecided: their midpoints
    # (cos(0.625 pi) = -0.383, 1.711 m; and beyond) are outside, so the piece is [0.5, 1.5] exactly
    v = check_proximity_connectivity(_full_circle(), Options(max_depth=3))
    assert v.status is Status.VIOLATED and v.witness.t == 1.0
    assert v.witness.note.endswith("cut off: agents 0 on [0.5, 1.5] s")


def _forming_edge(t):
    """Agents 0 (10, 10) and 2 (10, 10.75) rest; agent 1 drives west at 1 m/s along y = 11.5 from x = 11 to 9
    during the last period (2 s), after resting through the others.  Edge 0-1 is 1.803 m > R_s = 1.7 m at
    both ends of that period and 1.5 m in its middle: it forms and breaks again.  Edges 0-2 (0.75 m) and
    1-2 (at most 1.25 m) stay in range: a path at the samples, a triangle in between."""
    s = scenario([(10.0, 10.0, 0.0), (11.0, 11.5, math.pi), (10.0, 10.75, 0.0)], goals=[(30, 0), (30, 1), (30, 2)],
                 v_max=1.0)
    k = len(t) - 1
    u = np.zeros((k, 3, 2))
    u[-1, 1, 0] = 1.0
    poses = np.repeat(s.starts[None], k + 1, axis=0)
    poses[-1, 1, 0] = 9.0
    return replace(trace(s, u, poses=poses), t=np.asarray(t, float))


def test_an_edge_that_forms_during_the_longest_of_uneven_periods_is_searched():
    # periods of 1/32 s and 2 s: a pair as far apart as R_s + 2 * 1 m/s * 2 s can meet in the second (not only
    # R_s + 2 * 1 m/s / 32 = 1.7625 m)
    v = check_proximity_connectivity(_forming_edge([0.0, 0.03125, 2.03125]))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(1.0)
    assert v.details["periods_with_crossings"] == 1 and v.details["distinct_graphs"] == 2
    w = v.witness
    assert (w.step, w.semantics, w.value) == (0, Semantics.SAMPLE, pytest.approx(1.0))
