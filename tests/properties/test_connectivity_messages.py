"""Connectivity: the exact sentences, notes and details of the verdicts a user reads.

Pins the not-applicable verdicts (message, units, details), the message of a
first disconnection at a sample and between samples, the note of a cut-off
component of several agents, and the semantics sentence.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from properties import (Options, Semantics, Status, check_edge_range, check_maintained_connectivity,
                        check_proximity_connectivity)

from .builders import scenario, still, trace

SAMPLES_ONLY = Options(between_samples=False)
CONTINUOUS = "continuous time: G(t) along the held-input arcs, crossings of R_s located to 1e-07 s"


def _alone():
    """Two agents, each alone in its group, 30 m apart."""
    s = scenario([(4.0, 4.0, 0.0), (34.0, 4.0, 0.0)], goals=[(9, 0), (9, 1)], groups=[0, 1])
    return trace(s, still(2, 2), edges=[[(0, 1)], []])


def test_proximity_without_a_group_of_two_is_not_applicable_with_its_details():
    v = check_proximity_connectivity(_alone())
    assert v.status is Status.NOT_APPLICABLE and v.property_id == "connectivity.proximity" and v.units == "1"
    assert v.message == "no group with two or more agents: no proximity graph to keep connected"
    assert math.isnan(v.margin) and v.witness is None
    assert dict(v.details) == {"min_lambda2_at_samples": None, "margin_at_samples": None, "distinct_graphs": 0,
                               "eigen_disagreements": 0, "semantics": CONTINUOUS, "distance_margin": None,
                               "periods_with_crossings": 0}


def test_maintained_without_a_group_of_two_is_not_applicable_and_counts_the_cross_group_edge():
    v = check_maintained_connectivity(_alone())
    assert v.status is Status.NOT_APPLICABLE and v.property_id == "connectivity.maintained" and v.units == "1"
    assert v.message == "no group with two or more agents: no maintained graph to keep connected"
    assert dict(v.details) == {"min_lambda2_at_samples": None, "margin_at_samples": None, "distinct_graphs": 0,
                               "eigen_disagreements": 0, "semantics": CONTINUOUS,
                               "cross_group_edges_ignored": 1, "overlong_edges_at_samples": 0,
                               "periods_with_crossings": 0}


def test_without_edges_csv_the_maintained_checks_say_so():
    s = scenario([(4.0, 4.0, 0.0), (5.0, 4.0, 0.0)], goals=[(9, 0), (9, 1)])
    tr = trace(s, still(2, 2))
    m = check_maintained_connectivity(tr)
    assert (m.status, m.property_id, m.units) == (Status.NOT_APPLICABLE, "connectivity.maintained", "1")
    assert m.message == "the trace has no edges.csv (no maintained graph recorded)"
    r = check_edge_range(tr)
    assert (r.status, r.property_id, r.units) == (Status.NOT_APPLICABLE, "connectivity.edge-range", "m")
    assert r.message == "the trace has no edges.csv (no maintained graph recorded)"


def test_an_edges_csv_without_an_edge_leaves_edge_range_not_applicable():
    s = scenario([(4.0, 4.0, 0.0), (5.0, 4.0, 0.0)], goals=[(9, 0), (9, 1)])
    r = check_edge_range(trace(s, still(2, 2), edges=[[], []]))
    assert (r.status, r.property_id, r.units) == (Status.NOT_APPLICABLE, "connectivity.edge-range", "m")
    assert r.message == "edges.csv holds no edge"


def _two_drive_off(edges=None):
    """Agents at x = 10, 11, 12, 13.5, 14.5 (y = 5), dt = 0.5 s; agents 3 and 4 drive east at 1 m/s:
    the gap 2-3 grows from 1.5 m to 2 m > R_s = 1.7 m at t_1 = 0.5 s, cutting off agents 3 and 4."""
    s = scenario([(x, 5.0, 0.0) for x in (10.0, 11.0, 12.0, 13.5, 14.5)], goals=[(30, k) for k in range(5)],
                 dt=0.5, v_max=1.0)
    u = np.zeros((1, 5, 2))
    u[0, 3:, 0] = 1.0
    return trace(s, u, edges=edges)


def test_a_cut_off_pair_is_named_in_the_note_and_the_message_says_at_a_sample():
    v = check_proximity_connectivity(_two_drive_off())
    assert v.status is Status.VIOLATED and v.count == 1 and v.margin == -1.0
    w = v.witness
    assert (w.step, w.t, w.group, w.agents, w.semantics) == (1, 0.5, 0, (3, 4), Semantics.SAMPLE)
    assert w.note.startswith("2 components (lambda2 = ") and w.note.endswith("); cut off: agents 3,4")
    assert v.message == ("group 0's proximity graph is disconnected first at step 1 (t=0.5 s, at a sample): "
                         "2 components; 1 disconnected samples, 0 periods disconnected only between samples")


def test_the_maintained_note_of_a_cut_off_pair_ends_with_its_qualifier():
    # step 0's edges are judged over period 0 only: the edge 2-3 exceeds R_s from s = 0.2 s to its end
    v = check_maintained_connectivity(_two_drive_off(edges=[[(0, 1), (1, 2), (2, 3), (3, 4)]]))
    assert v.status is Status.VIOLATED and v.count == 1
    w = v.witness
    assert (w.step, w.agents, w.semantics) == (0, (3, 4), Semantics.BETWEEN_SAMPLES)
    found = re.fullmatch(r"2 components \(lambda2 = [^)]+\); cut off: agents 3,4 on \[(\S+), (\S+)\] s "
                         r"\(maintained edges within R_s\)", w.note)
    assert found is not None
    assert float(found[1]) == pytest.approx(0.2, abs=2e-7) and float(found[2]) == 0.5
    assert w.t == pytest.approx(0.35, abs=1e-7)
    assert v.message == ("group 0's maintained graph is disconnected first at step 0 (t=0.35 s, between samples): "
                         "2 components; 0 disconnected samples, 1 periods disconnected only between samples")


def _full_circle(d):
    """Agent 0 rests at (6, 3); agent 1 runs a full circle of radius 0.25 in dt = 2 s around (6 + d, 3),
    starting at its point nearest agent 0: d - 0.25 m away at the samples, d + 0.25 m at t = 1 s."""
    s = scenario([(6.0, 3.0, 0.0), (5.75 + d, 3.0, -math.pi / 2)], goals=[(12, 0), (12, 1)], dt=2.0, v_max=1.0)
    u = np.array([[[0.0, 0.0], [0.25 * math.pi, math.pi]]])
    return trace(s, u, edges=[[(0, 1)]])


def test_a_first_disconnection_between_samples_is_told_so():
    # d = 1.6: 1.35 m at the samples, 1.85 m > 1.7 m at t = 1 s; the piece is symmetric about t = 1 s
    v = check_proximity_connectivity(_full_circle(1.6))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.message == ("group 0's proximity graph is disconnected first at step 0 (t=1 s, between samples): "
                         "2 components; 0 disconnected samples, 1 periods disconnected only between samples")
    assert v.details["semantics"] == CONTINUOUS
    m = check_maintained_connectivity(_full_circle(1.6))
    assert m.message == ("group 0's maintained graph is disconnected first at step 0 (t=1 s, between samples): "
                         "2 components; 0 disconnected samples, 1 periods disconnected only between samples")
    assert m.details["semantics"] == CONTINUOUS


def test_the_semantics_sentence_gives_the_time_tolerance():
    v = check_proximity_connectivity(_full_circle(1.6), Options(time_tolerance=0.25))
    assert v.details["semantics"] == ("continuous time: G(t) along the held-input arcs, crossings of R_s "
                                      "located to 0.25 s")


def test_the_smallest_lambda2_of_the_connected_samples_is_reported():
    # a triangle at t_0 (lambda2 = 3; sides 1 m), then agent 2 steps to (12, 5): a path of three (lambda2 = 1)
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0), (10.5, 5.8, 0.0)], goals=[(30, 0), (30, 1), (30, 2)])
    poses = np.repeat(s.starts[None], 3, axis=0)
    poses[1:, 2, :2] = (12.0, 5.0)
    v = check_proximity_connectivity(trace(s, still(2, 3), poses=poses), SAMPLES_ONLY)
    assert v.status is Status.HOLDS
    assert v.details["min_lambda2_at_samples"] == pytest.approx(1.0)
    assert v.details["margin_at_samples"] == pytest.approx(1.0) and v.details["distinct_graphs"] == 2
