"""connectivity.edge-range: the boundaries of an edge's length and where a too-long edge is reported.

Pins an edge exactly R_s long at both samples that bulges out between them
(an excess between samples only), the depth limit of the maximum search,
the order of edges too long at the same sample, and every field of a
holding verdict.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from properties import Options, Semantics, Status, check_edge_range

from .builders import scenario, still, trace

R = 1.25


def test_an_edge_of_exactly_r_s_at_both_samples_is_too_long_between_samples_only():
    # R_s = 1.25: agent 0 rests at (10, 5); agent 1 runs a full circle of radius 0.125 in dt = 2 s from
    # (10, 6.25), heading east and turning left around (10, 6.375): exactly R_s away at both samples (the
    # recorded pose at t_1 is the start again), 1.5 m at t = 1 s
    s = scenario([(10.0, 5.0, 0.0), (10.0, 6.25, 0.0)], goals=[(30, 0), (30, 1)], sensing_radius=R, dt=2.0)
    poses = np.repeat(s.starts[None], 2, axis=0)
    r = check_edge_range(trace(s, np.array([[[0.0, 0.0], [0.125 * math.pi, math.pi]]]), poses=poses,
                               edges=[[(0, 1)]]))
    assert r.status is Status.VIOLATED and r.count == 1
    assert r.margin == pytest.approx(R - 1.5, abs=1e-9)
    assert r.details["over_at_samples"] == 0 and r.details["over_between_samples_only"] == 1
    w = r.witness
    assert (w.step, w.agents, w.semantics) == (0, (0, 1), Semantics.BETWEEN_SAMPLES)
    assert w.t == pytest.approx(1.0, abs=1e-9) and w.value == pytest.approx(1.5, abs=1e-9)
    assert r.message == ("maintained edge (0, 1) reaches 1.5 m > R_s = 1.25 m at step 0; 1 edge-periods too long "
                         "(1 only between samples)")


def test_the_depth_limit_of_the_maximum_search_is_the_option():
    # R_s = 1.7: agent 0 rests at (6, 3); agent 1 runs a full circle of radius 0.25 around (7, 3) in dt = 2 s
    # from its side point (7, 2.75): |p_1 - p_0|^2 = 1.0625 + 0.5 sin(pi s), longest 1.25 m at s = 0.5 s.
    # With max_depth = 1 only the midpoint s = 1 s (as far as the samples) is looked at
    s = scenario([(6.0, 3.0, 0.0), (7.0, 2.75, 0.0)], goals=[(12, 0), (12, 1)], dt=2.0, v_max=1.0)
    tr = trace(s, np.array([[[0.0, 0.0], [0.25 * math.pi, math.pi]]]), edges=[[(0, 1)]])
    deep = check_edge_range(tr)
    assert deep.status is Status.HOLDS and deep.margin == pytest.approx(1.7 - 1.25, abs=1e-9)
    assert deep.witness.t == pytest.approx(0.5, abs=1e-6) and deep.witness.semantics is Semantics.BETWEEN_SAMPLES
    shallow = check_edge_range(tr, Options(max_depth=1))
    assert shallow.status is Status.HOLDS and shallow.margin == pytest.approx(1.7 - math.sqrt(1.0625), abs=1e-9)


def test_of_edges_too_long_at_the_same_sample_the_longer_is_reported_first():
    # step 0, dt = 1 s, agents 0 (10, 5) and 1 (11, 5), agents 2 (10, 8) and 3 (11, 8), R_s = 1.25.  Agent 1
    # drives east at 0.75 m/s: 1.75 m at t_1, on its arc and as recorded.  Agent 3 drives east at 0.5 m/s:
    # 1.5 m at the end of its arc, but recorded 1.375 m from agent 2 at t_1.  Both edges are longest at
    # t_1; the longer (1.75 m, edge 0-1) is the first witness
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0), (10.0, 8.0, 0.0), (11.0, 8.0, 0.0)],
                 goals=[(30, 0), (30, 1), (30, 2), (30, 3)], groups=[0, 0, 1, 1], sensing_radius=R, dt=1.0)
    u = np.zeros((1, 4, 2))
    u[0, 1, 0], u[0, 3, 0] = 0.75, 0.5
    poses = np.repeat(s.starts[None], 2, axis=0)
    poses[1, 1, 0], poses[1, 3, 0] = 11.75, 11.375
    r = check_edge_range(trace(s, u, poses=poses, edges=[[(2, 3), (0, 1)]]))
    assert r.status is Status.VIOLATED and r.count == 2 and r.margin == R - 1.75
    w = r.witness
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (1, 1.0, (0, 1), 1.75, Semantics.SAMPLE)
    assert w.note == "maintained edge 1.75 m > R_s = 1.25 m"
    assert r.message == ("maintained edge (0, 1) reaches 1.75 m > R_s = 1.25 m at step 0; 2 edge-periods too long "
                         "(0 only between samples)")
    assert r.details["over_at_samples"] == 2


def test_a_holding_edge_range_verdict_has_its_details():
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0)], goals=[(30, 0), (30, 1)], sensing_radius=R)
    h = check_edge_range(trace(s, still(2, 2), edges=[[(0, 1)], [(0, 1)]]))
    assert h.status is Status.HOLDS and h.margin == R - 1.0
    assert dict(h.details) == {"edges_checked": 2, "over_at_samples": 0, "over_between_samples_only": 0,
                               "evaluations": 4, "search_exhausted": False, "certified_margin": R - 1.0,
                               "semantics": "continuous time (held-input arcs)"}
    assert h.witness.note == "longest maintained edge 1 m (R_s = 1.25 m)"


def test_an_edge_shorter_than_the_longest_at_the_samples_is_not_searched_further():
    # R_s = 1.7, dt = 2 s.  Edge 0-1: agents 0 (6, 3) and 1 (7.5, 3) rest, 1.5 m.  Edge 2-3: agent 2 rests at
    # (6, 8); agent 3 runs a full circle of radius 0.125 (v = 0.125 pi, omega = pi) from (7, 8): 1 m at both
    # samples, 1.25 m at t = 1 s.  The cutoff is the longest length at the samples, 1.5 m; edge 2-3's Lipschitz
    # bound (1 + 1 + 0.125 pi * 2) / 2 = 1.39 m is below it, so each edge costs its two ends only
    s = scenario([(6.0, 3.0, 0.0), (7.5, 3.0, 0.0), (6.0, 8.0, 0.0), (7.0, 8.0, -math.pi / 2)],
                 goals=[(30, 0), (30, 1), (30, 2), (30, 3)], groups=[0, 0, 1, 1], dt=2.0, v_max=1.0)
    u = np.zeros((1, 4, 2))
    u[0, 3] = (0.125 * math.pi, math.pi)
    r = check_edge_range(trace(s, u, edges=[[(0, 1), (2, 3)]]))
    assert r.status is Status.HOLDS and r.margin == pytest.approx(0.2, abs=1e-12)
    assert r.details["evaluations"] == 4
    assert (r.witness.agents, r.witness.step, r.witness.semantics) == ((0, 1), 0, Semantics.SAMPLE)
