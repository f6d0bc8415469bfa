"""Connectivity: the search robustness (graded distances) and the details of the maintained graph.

Pins ``R_s -`` the widest bottleneck of the proximity graph (samples, and the
3 interior instants of each period only with between-samples semantics), the
group size up to which it is computed, the maintained graph's bottleneck and
its ``-R_s`` when the recorded edges leave a group unconnected, and the
maintained graph's counts.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from properties import Options, Status, check_maintained_connectivity, check_proximity_connectivity
from properties.connectivity import BOTTLENECK_LIMIT

from .builders import scenario, still, trace

SAMPLES_ONLY = Options(between_samples=False)


def _full_circle():
    """Agent 0 rests at (6, 3); agent 1 runs a full circle of radius 0.25 around (7, 3) in dt = 2 s, from its
    point nearest agent 0: 0.75 m at the samples, 1.25 m at t = 1 s (the middle of the 3 interior instants
    t = 0.5, 1, 1.5 s), sqrt(1 + 0.0625) m at the other two."""
    s = scenario([(6.0, 3.0, 0.0), (6.75, 3.0, -math.pi / 2)], goals=[(12, 0), (12, 1)], dt=2.0, v_max=1.0)
    return trace(s, np.array([[[0.0, 0.0], [0.25 * math.pi, math.pi]]]))


def test_the_proximity_robustness_reads_the_interior_instants_between_samples():
    v = check_proximity_connectivity(_full_circle())
    assert v.status is Status.HOLDS and v.margin == pytest.approx(2.0)
    assert v.robustness == pytest.approx(1.7 - 1.25, abs=1e-12)
    assert v.details["distance_margin"] == pytest.approx(1.7 - 0.75, abs=1e-12)


def test_the_proximity_robustness_reads_the_samples_only_without_between_samples():
    v = check_proximity_connectivity(_full_circle(), SAMPLES_ONLY)
    assert v.status is Status.HOLDS
    assert v.robustness == pytest.approx(1.7 - 0.75, abs=1e-12)


def test_a_group_of_exactly_the_bottleneck_limit_gets_its_distance_margin():
    # 300 agents 1 m apart on a line: the spanning tree's longest edge is 1 m
    n = BOTTLENECK_LIMIT
    assert n == 300
    s = scenario([(5.0 + k, 2.0, 0.0) for k in range(n)], goals=[(5.0 + k, 9.0) for k in range(n)])
    v = check_proximity_connectivity(trace(s, still(1, n)), SAMPLES_ONLY)
    assert v.status is Status.HOLDS
    assert v.details["distance_margin"] == pytest.approx(0.7, abs=1e-12)
    assert v.robustness == pytest.approx(0.7, abs=1e-12)


def _pair_and_single(edges):
    """Group 0: agents 0 (10, 5) and 1 (11.25, 5), 1.25 m apart; group 1: agent 2 at (13, 5); R_s = 1.7."""
    s = scenario([(10.0, 5.0, 0.0), (11.25, 5.0, 0.0), (13.0, 5.0, 0.0)], goals=[(30, 0), (30, 1), (30, 2)],
                 groups=[0, 0, 1])
    return trace(s, still(len(edges), 3), edges=edges)


def test_the_maintained_robustness_is_r_s_minus_its_longest_edge():
    v = check_maintained_connectivity(_pair_and_single([[(1, 0)], [(0, 1), (1, 2)]]))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(2.0)
    assert v.robustness == pytest.approx(1.7 - 1.25, abs=1e-12)
    assert v.details["cross_group_edges_ignored"] == 1


def test_a_group_its_recorded_edges_leave_unconnected_has_robustness_minus_r_s():
    v = check_maintained_connectivity(_pair_and_single([[(0, 1)], [], [(0, 1)]]))
    assert v.status is Status.VIOLATED and v.count == 1 and v.margin == -1.0 and v.witness.step == 1
    assert v.robustness == -1.7


def test_a_maintained_graph_without_any_edge_is_disconnected_throughout():
    v = check_maintained_connectivity(_pair_and_single([[], []]))
    assert v.status is Status.VIOLATED and v.count == 2 and v.witness.step == 0
    assert v.robustness == -1.7
    assert v.details["periods_with_crossings"] == 0 and v.details["disconnected_samples"] == 2


def test_an_edge_of_exactly_r_s_is_not_overlong():
    # R_s = 1.25 and the pair 1.25 m apart
    s = scenario([(10.0, 5.0, 0.0), (11.25, 5.0, 0.0)], goals=[(30, 0), (30, 1)], sensing_radius=1.25)
    v = check_maintained_connectivity(trace(s, still(2, 2), edges=[[(0, 1)], [(0, 1)]]))
    assert v.status is Status.HOLDS and v.details["overlong_edges_at_samples"] == 0
    assert v.robustness == 0.0


def test_the_maintained_details_samples_only():
    v = check_maintained_connectivity(_pair_and_single([[(0, 1)], [(0, 1)]]), SAMPLES_ONLY)
    assert v.status is Status.HOLDS
    assert dict(v.details) == {"min_lambda2_at_samples": pytest.approx(2.0), "margin_at_samples": pytest.approx(2.0),
                               "distinct_graphs": 1, "eigen_disagreements": 0, "semantics": "samples only",
                               "cross_group_edges_ignored": 0, "overlong_edges_at_samples": 0,
                               "periods_with_crossings": 0, "disconnected_samples": 0,
                               "disconnected_between_samples_only": 0}
