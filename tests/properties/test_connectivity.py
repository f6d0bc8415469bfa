import math

import numpy as np
import pytest

from properties import (Options, Semantics, Status, check_edge_range, check_maintained_connectivity,
                        check_proximity_connectivity)
from properties.graphs import graph_facts, lambda2

from .builders import half_turn, scenario, still, trace

SAMPLES_ONLY = Options(between_samples=False)


def half_turn_trace(edges=None):
    """Agent 0 rests at the origin; agent 1 half-turns around (1.6, 0) with radius 0.2:
    1.6125 m from agent 0 at both samples, 1.8 m > R_s = 1.7 m at t = 0.05 s."""
    s = scenario([(0, 0, 0), (1.6, -0.2, 0)], goals=[(5, 5), (5, 6)])
    v, w = half_turn(0.2, 0.1)
    return trace(s, np.array([[[0.0, 0.0], [v, w]]]), edges=edges)


def test_connected_pair_holds_with_lambda2_of_k2():
    s = scenario([(0, 0, 0), (1.0, 0, 0)], goals=[(5, 5), (5, 6)])
    v = check_proximity_connectivity(trace(s, still(5, 2)))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(2.0)
    assert v.witness.group == 0 and v.details["distance_margin"] == pytest.approx(0.7)


def test_edge_of_exactly_r_s_counts():
    s = scenario([(0, 0, 0), (1.7, 0, 0)], goals=[(5, 5), (5, 6)])
    assert check_proximity_connectivity(trace(s, still(1, 2))).margin == pytest.approx(2.0)


def test_path_of_four_has_its_lambda2():
    s = scenario([(x, 0, 0) for x in (0, 1, 2, 3)], goals=[(5, y) for y in range(4)])
    v = check_proximity_connectivity(trace(s, still(2, 4)))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(2 - 2 * math.cos(math.pi / 4))


def test_disconnection_at_a_sample():
    # agent 2 drives away from agent 1 (1.65 m): 1.68 m at t_1, 1.71 m at t_2
    s = scenario([(0, 0, 0), (1.0, 0, 0), (2.65, 0, 0)], goals=[(5, 0), (5, 1), (5, 2)])
    u = np.zeros((3, 3, 2))
    u[:, 2, 0] = 0.3
    v = check_proximity_connectivity(trace(s, u))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    w = v.witness
    assert w.step == 2 and w.semantics is Semantics.SAMPLE and w.agents == (2,) and w.group == 0
    assert v.details["disconnected_samples"] == 2  # t_2 and t_3
    assert v.details["min_lambda2_at_samples"] == pytest.approx(1.0)  # path of three
    assert v.details["distance_margin"] == pytest.approx(1.7 - (1.65 + 0.09))


def test_disconnection_only_between_samples():
    tr = half_turn_trace()
    v = check_proximity_connectivity(tr)
    assert v.status is Status.VIOLATED and v.margin == -1.0
    w = v.witness
    assert w.semantics is Semantics.BETWEEN_SAMPLES and w.step == 0 and w.group == 0 and len(w.agents) == 1
    assert w.t == pytest.approx(0.05, abs=1e-6)
    assert v.details["disconnected_samples"] == 0 and v.details["disconnected_between_samples_only"] == 1
    assert v.details["distance_margin"] == pytest.approx(1.7 - math.hypot(1.6, 0.2))
    # the piece: |(1.6 + 0.2 sin(phi), -0.2 cos(phi))| > 1.7 for phi in (phi0, pi - phi0), phi = 10 pi t
    phi0 = math.asin((1.7**2 - 1.6**2 - 0.2**2) / (2 * 1.6 * 0.2))
    a, b = phi0 / (10 * math.pi), (math.pi - phi0) / (10 * math.pi)
    assert f"[{a:.9g}"[:8] in w.note and f"{b:.9g}"[:7] in w.note
    s = check_proximity_connectivity(tr, SAMPLES_ONLY)
    assert s.status is Status.HOLDS and s.margin == pytest.approx(2.0)


def test_witness_names_the_disconnected_group():
    s = scenario([(0, 0, 0), (1, 0, 0), (0, 5, 0), (1, 5, 0)], goals=[(9, 0), (9, 1), (9, 2), (9, 3)],
                 groups=[0, 0, 1, 1])
    u = np.zeros((2, 4, 2))
    u[0, 3, 0] = 10.0  # agent 3 jumps 1 m away from agent 2: 2 m apart at t_1
    v = check_proximity_connectivity(trace(s, u))
    assert v.status is Status.VIOLATED and v.witness.group == 1 and v.witness.step == 1


def test_eigenvalue_and_search_agree_on_connectivity():
    path = np.array([[0, 1], [1, 2], [2, 3]])
    f = graph_facts(4, path)
    assert f.connected and f.eigen_agrees and f.lambda2 == pytest.approx(0.585786437626905)
    g = graph_facts(4, path[:2])
    assert not g.connected and g.n_components == 2 and g.margin == -1.0 and g.smallest_component == (3,)
    rng = np.random.default_rng(0)
    n = 250  # above DENSE_LIMIT: the sparse shift-invert path
    edges = np.array([(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.02])
    adjacency = np.zeros((n, n))
    adjacency[edges[:, 0], edges[:, 1]] = adjacency[edges[:, 1], edges[:, 0]] = 1.0
    dense = np.linalg.eigvalsh(np.diag(adjacency.sum(axis=1)) - adjacency)[1]
    assert lambda2(n, edges) == pytest.approx(dense, rel=1e-8)


# -- maintained graph -----------------------------------------------------------


def test_maintained_is_not_applicable_without_edges_csv():
    s = scenario([(0, 0, 0), (1.0, 0, 0)], goals=[(5, 5), (5, 6)])
    assert check_maintained_connectivity(trace(s, still(2, 2))).status is Status.NOT_APPLICABLE
    assert check_edge_range(trace(s, still(2, 2))).status is Status.NOT_APPLICABLE


def three_in_a_row(edges, u=None, n_steps=2):
    s = scenario([(0, 0, 0), (1.0, 0, 0), (2.6, 0, 0)], goals=[(5, 0), (5, 1), (5, 2)])
    return trace(s, np.zeros((n_steps, 3, 2)) if u is None else u, edges=[edges] * n_steps)


def test_maintained_path_holds():
    v = check_maintained_connectivity(three_in_a_row([(0, 1), (1, 2)]))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(1.0)
    r = check_edge_range(three_in_a_row([(0, 1), (1, 2)]))
    assert r.status is Status.HOLDS and r.margin == pytest.approx(1.7 - 1.6)


def test_maintained_graph_missing_an_edge_is_disconnected():
    v = check_maintained_connectivity(three_in_a_row([(0, 1)]))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 0 and v.witness.semantics is Semantics.SAMPLE and v.witness.agents == (2,)


def test_maintained_edge_beyond_r_s_carries_no_communication():
    u = np.zeros((2, 3, 2))
    u[0, 2, 0] = 2.0  # agent 2: 1.6 m -> 1.8 m from agent 1 during period 0
    tr = three_in_a_row([(0, 1), (1, 2)], u)
    v = check_maintained_connectivity(tr)
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.details["overlong_edges_at_samples"] == 1
    r = check_edge_range(tr)
    assert r.status is Status.VIOLATED and r.margin == pytest.approx(-0.1)
    assert r.witness.step == 1 and r.witness.semantics is Semantics.SAMPLE and r.witness.agents == (1, 2)
    assert r.witness.value == pytest.approx(1.8) and r.count == 2


def test_maintained_edge_stretching_between_samples():
    tr = half_turn_trace(edges=[[(0, 1)]])
    v = check_maintained_connectivity(tr)
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.semantics is Semantics.BETWEEN_SAMPLES and v.witness.t == pytest.approx(0.05, abs=1e-6)
    r = check_edge_range(tr)
    assert r.status is Status.VIOLATED and r.margin == pytest.approx(-0.1, abs=1e-9)
    assert r.witness.semantics is Semantics.BETWEEN_SAMPLES and r.witness.t == pytest.approx(0.05, abs=1e-6)
    assert r.details["over_between_samples_only"] == 1
    assert check_edge_range(tr, SAMPLES_ONLY).status is Status.HOLDS


def test_a_long_chain_is_connected_whatever_the_size_of_lambda2():
    # 120 agents 1.6 m apart in a line: lambda2 = 2 (1 - cos(pi / 120)) ~ 6.9e-4, still connected
    n = 120
    s = scenario([(1.6 * k, 0, 0) for k in range(n)], goals=[(1.6 * k, 5) for k in range(n)])
    v = check_proximity_connectivity(trace(s, still(3, n)))
    assert v.status is Status.HOLDS
    assert v.margin == pytest.approx(2 * (1 - math.cos(math.pi / n)), rel=1e-6)
    assert v.details["eigen_disagreements"] == 0


# -- away from the origin, several groups, later periods --------------------------------------------


def test_a_disconnection_between_samples_away_from_the_origin():
    # the half-turn of half_turn_trace moved to (7, -4): agent 1 turns around (8.6, -4) with radius 0.2
    s = scenario([(7.0, -4.0, 0.0), (8.6, -4.2, 0.0)], goals=[(12, 1), (12, 2)])
    v_, w_ = half_turn(0.2, 0.1)
    tr = trace(s, np.array([[[0.0, 0.0], [v_, w_]], [[0.0, 0.0], [0.0, 0.0]]]), edges=[[(0, 1)], [(0, 1)]])
    for check in (check_proximity_connectivity, check_maintained_connectivity):
        v = check(tr)
        assert v.status is Status.VIOLATED and v.margin == -1.0 and v.count == 1
        assert v.witness.semantics is Semantics.BETWEEN_SAMPLES and v.witness.step == 0
        assert v.witness.t == pytest.approx(0.05, abs=1e-6)
        assert v.details["disconnected_samples"] == 0 and v.details["disconnected_between_samples_only"] == 1
    r = check_edge_range(tr)
    assert r.status is Status.VIOLATED and r.margin == pytest.approx(-0.1, abs=1e-9)
    assert r.witness.t == pytest.approx(0.05, abs=1e-6) and r.witness.agents == (0, 1)


def test_an_edge_that_forms_during_a_period_keeps_the_group_connected():
    # R_s = 1: agents 0 (10, 10) and 1 (10.9, 10) rest; agent 2 drives in 4 s from (11.8, 10) to
    # (10, 10.9).  Its edge to 1 holds for s/w <= 0.855, its edge to 0 (1.8 m at t_0) from s/w >= 0.505
    # (solve |C(s) - B| = 1 and |C(s) - A| = 1 on the line), so the group is connected throughout:
    # a path at both samples (lambda2 = 1), a triangle in between (lambda2 = 3)
    theta = math.atan2(0.9, -1.8)
    s = scenario([(10.0, 10.0, 0.0), (10.9, 10.0, 0.0), (11.8, 10.0, theta)], goals=[(20, 0), (20, 1), (20, 2)],
                 sensing_radius=1.0, v_max=5.0, dt=4.0)
    tr = trace(s, np.array([[[0.0, 0.0], [0.0, 0.0], [math.hypot(1.8, 0.9) / 4.0, 0.0]]]))
    assert np.allclose(tr.poses[1, 2, :2], (10.0, 10.9))
    v = check_proximity_connectivity(tr)
    assert v.status is Status.HOLDS and v.count == 0
    assert v.margin == pytest.approx(1.0)
    assert v.details["periods_with_crossings"] == 1
    assert v.details["min_lambda2_at_samples"] == pytest.approx(1.0)


def test_a_group_of_one_has_nothing_to_keep_connected():
    # group 0: a pair 1 m apart (lambda2 = 2); group 1: agent 2 alone, 30 m away
    s = scenario([(4.0, 4.0, 0.0), (5.0, 4.0, 0.0), (34.0, 4.0, 0.0)], goals=[(9, 0), (9, 1), (9, 2)],
                 groups=[0, 0, 1])
    tr = trace(s, still(2, 3), edges=[[(0, 1)], [(0, 1)]])
    for check in (check_proximity_connectivity, check_maintained_connectivity):
        v = check(tr)
        assert v.status is Status.HOLDS and v.margin == pytest.approx(2.0) and v.witness.group == 0
    alone = scenario([(4.0, 4.0, 0.0), (34.0, 4.0, 0.0)], goals=[(9, 0), (9, 1)], groups=[0, 1])
    for check in (check_proximity_connectivity, check_maintained_connectivity):
        assert check(trace(alone, still(2, 2), edges=[[], []])).status is Status.NOT_APPLICABLE


def test_an_edge_too_long_at_the_end_of_a_later_period_is_a_sample_excess():
    # agents 0 (6, 3) and 1 (7.5, 3): 1.5 m at t_0 and t_1; agent 1 drives 0.3 m away in period 1:
    # 1.8 m > R_s = 1.7 m at t_2, reached at the end of the period
    s = scenario([(6.0, 3.0, 0.0), (7.5, 3.0, 0.0)], goals=[(12, 0), (12, 1)])
    u = np.zeros((2, 2, 2))
    u[1, 1, 0] = 3.0
    tr = trace(s, u, edges=[[(0, 1)], [(0, 1)]])
    for opts in (None, SAMPLES_ONLY):
        r = check_edge_range(tr, opts)
        assert r.status is Status.VIOLATED and r.count == 1
        assert r.margin == pytest.approx(1.7 - 1.8, abs=1e-9)
        assert r.details["over_at_samples"] == 1 and r.details["over_between_samples_only"] == 0
        assert r.witness.step == 2 and r.witness.semantics is Semantics.SAMPLE
        assert r.witness.value == pytest.approx(1.8, abs=1e-9)


# A chain 0 - 1 - 2 at (10, 5), (11, 5), (12, 5) with R_s = 1.25 and dt = 0.5 s.  Period 0: rest.
# Period 1: agent 2 half-turns left with radius 0.3 around (12, 5.3) to (12, 5.6): its distance to
# agent 1 is sqrt(1.18 + 0.6 sin(phi) - 0.18 cos(phi)), phi = 2 pi s, above R_s in the middle of the
# period only (1.166 m at its end).  Period 2: agent 0 backs off 0.375 m: 1.375 m from agent 1 at t_3.
CHAIN_R = 1.25
SPREAD = math.sqrt(0.6**2 + 0.18**2)  # amplitude of 0.6 sin - 0.18 cos
ALPHA = math.atan2(0.18, 0.6)


def chain(moves=True):
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0), (12.0, 5.0, 0.0)], goals=[(30, 0), (30, 1), (30, 2)],
                 sensing_radius=CHAIN_R, v_max=5.0, omega_max=10.0, dt=0.5)
    u = np.zeros((3, 3, 2))
    if moves:
        u[1, 2] = half_turn(0.3, 0.5)
        u[2, 0, 0] = -0.75
    return trace(s, u, edges=[[(0, 1), (1, 2)]] * 3)


def _phi_at(d):
    """The two angles of period 1 where agent 2 is d from agent 1."""
    x = math.asin((d * d - 1.18) / SPREAD)
    return ALPHA + x, ALPHA + math.pi - x


def test_edge_range_reports_the_first_and_the_longest_edge_with_every_field():
    r = check_edge_range(chain())
    assert r.status is Status.VIOLATED and r.property_id == "connectivity.edge-range" and r.units == "m"
    assert r.count == 2 and r.margin == pytest.approx(CHAIN_R - 1.375, abs=1e-12)
    longest = math.sqrt(1.18 + SPREAD)
    w = r.witness  # edge (1, 2) in period 1, at phi = ALPHA + pi / 2
    assert (w.step, w.agents, w.semantics) == (1, (1, 2), Semantics.BETWEEN_SAMPLES)
    assert w.t == pytest.approx(0.5 + (ALPHA + math.pi / 2) / (2 * math.pi), abs=1e-6)
    assert w.value == pytest.approx(longest, abs=1e-9) and "> R_s = 1.25 m" in w.note
    worst = r.worst  # edge (0, 1) at the end of period 2
    assert (worst.step, worst.t, worst.agents, worst.value, worst.semantics) == (3, 1.5, (0, 1), 1.375, Semantics.SAMPLE)
    assert "longest maintained edge 1.375 m" in worst.note
    d = dict(r.details)
    assert d.pop("evaluations") > 0
    assert d.pop("certified_margin") == pytest.approx(r.margin, abs=1e-6)  # the longest edge, certified to 1e-6 m
    assert d == {"edges_checked": 6, "over_at_samples": 1, "over_between_samples_only": 1,
                 "search_exhausted": False, "semantics": "continuous time (held-input arcs)"}
    assert f"(1, 2) reaches {longest:.6g} m > R_s = 1.25 m at step 1" in r.message
    assert "2 edge-periods too long (1 only between samples)" in r.message
    s = check_edge_range(chain(), SAMPLES_ONLY)
    assert s.count == 1 and (s.witness.step, s.witness.agents) == (s.worst.step, s.worst.agents) == (3, (0, 1))
    assert s.details["evaluations"] == 0 and s.details["semantics"] == "samples only"


def test_edge_range_holds_with_the_longest_edge_at_its_first_sample():
    h = check_edge_range(chain(moves=False))
    assert h.status is Status.HOLDS and h.count == 0 and h.units == "m" and h.property_id == "connectivity.edge-range"
    assert h.margin == CHAIN_R - 1.0 and h.witness == h.worst
    assert (h.witness.step, h.witness.t, h.witness.agents, h.witness.semantics) == (0, 0.0, (0, 1), Semantics.SAMPLE)
    assert "every maintained edge stays within R_s = 1.25 m (longest 1 m)" == h.message


def test_edge_range_counts_an_edge_of_exactly_r_s_as_within():
    s = scenario([(10.0, 5.0, 0.0), (10.75, 6.0, 0.0)], goals=[(30, 0), (30, 1)], sensing_radius=CHAIN_R)
    h = check_edge_range(trace(s, still(2, 2), edges=[[(0, 1)], [(0, 1)]]))
    assert h.status is Status.HOLDS and h.margin == 0.0


def test_edge_range_orders_edges_too_long_at_the_same_instant_by_length():
    # both edges of agent 1 grow too long at the end of period 0: (0, 1) to 1.375 m, (1, 2) to 1.5 m
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0), (12.0, 5.0, 0.0)], goals=[(30, 0), (30, 1), (30, 2)],
                 sensing_radius=CHAIN_R, v_max=5.0, dt=0.5)
    u = np.zeros((1, 3, 2))
    u[0, 0, 0], u[0, 2, 0] = -0.75, 1.0
    r = check_edge_range(trace(s, u, edges=[[(0, 1), (1, 2)]]))
    assert r.count == 2 and r.witness.agents == (1, 2) and r.witness.value == 1.5 and r.witness.step == 1


def test_edge_range_without_edges():
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0)], goals=[(30, 0), (30, 1)])
    for edges, what in (([[], []], "holds no edge"), ([], "holds no edge")):
        v = check_edge_range(trace(s, still(len(edges), 2) if edges else None, poses=None if edges else
                                   np.array([s.starts]), edges=edges))
        assert v.status is Status.NOT_APPLICABLE and v.units == "m" and what in v.message
    v = check_edge_range(trace(s, still(2, 2)))
    assert v.status is Status.NOT_APPLICABLE and v.units == "m" and "no edges.csv" in v.message


def test_proximity_reports_the_pieces_samples_and_every_field():
    v = check_proximity_connectivity(chain())
    assert v.status is Status.VIOLATED and v.property_id == "connectivity.proximity" and v.units == "1"
    assert v.count == 2 and v.margin == -1.0
    a, b = _phi_at(CHAIN_R)
    w = v.witness  # agent 2 cut off during period 1
    assert (w.step, w.group, w.agents, w.value, w.semantics) == (1, 0, (2,), -1.0, Semantics.BETWEEN_SAMPLES)
    assert w.t == pytest.approx(0.5 + (a + b) / 2 / (2 * math.pi), abs=1e-6)
    assert "cut off: agents 2 on [" in w.note
    piece = [float(x) for x in w.note.split(" on [")[1].removesuffix("] s").split(", ")]
    assert piece == pytest.approx([0.5 + a / (2 * math.pi), 0.5 + b / (2 * math.pi)], abs=1e-6)
    assert v.worst == w
    assert v.details == {"min_lambda2_at_samples": pytest.approx(1.0), "margin_at_samples": -1.0, "distinct_graphs": 3,
                         "eigen_disagreements": 0, "semantics": v.details["semantics"],
                         "distance_margin": pytest.approx(CHAIN_R - 1.375), "periods_with_crossings": 2,
                         "disconnected_samples": 1, "disconnected_between_samples_only": 1}
    assert "1e-07 s" in v.details["semantics"] and v.details["semantics"].startswith("continuous time")
    assert "group 0's proximity graph is disconnected first at step 1" in v.message and "between samples" in v.message
    samples = check_proximity_connectivity(chain(), SAMPLES_ONLY)
    assert samples.count == 1 and samples.witness.step == 3 and samples.witness.semantics is Semantics.SAMPLE
    assert samples.details["semantics"] == "samples only" and samples.details["periods_with_crossings"] == 0
    assert "at a sample" in samples.message


def test_maintained_reports_both_periods_and_every_field():
    v = check_maintained_connectivity(chain())
    assert v.status is Status.VIOLATED and v.property_id == "connectivity.maintained" and v.units == "1"
    assert v.count == 2 and v.margin == -1.0
    w = v.witness
    assert (w.step, w.group, w.agents, w.semantics) == (1, 0, (2,), Semantics.BETWEEN_SAMPLES)
    assert w.note.endswith("s (maintained edges within R_s)")
    assert v.details == {"min_lambda2_at_samples": pytest.approx(1.0), "margin_at_samples": pytest.approx(1.0),
                         "distinct_graphs": 3, "eigen_disagreements": 0, "semantics": v.details["semantics"],
                         "cross_group_edges_ignored": 0, "overlong_edges_at_samples": 0, "periods_with_crossings": 2,
                         "disconnected_samples": 0, "disconnected_between_samples_only": 2}
    assert "group 0's maintained graph is disconnected first at step 1" in v.message
    h = check_maintained_connectivity(chain(), SAMPLES_ONLY)
    assert h.status is Status.HOLDS and h.count == 0 and h.margin == pytest.approx(1.0) and h.units == "1"
    assert h.witness == h.worst and h.witness.value == pytest.approx(1.0) and h.witness.group == 0
    assert h.witness.note == "connected, lambda2 = 1 (maintained edges within R_s)"
    assert "every group's maintained graph stays connected (samples only); min lambda2 1" == h.message


def test_a_holding_proximity_verdict_has_every_field():
    h = check_proximity_connectivity(chain(moves=False))
    assert h.status is Status.HOLDS and h.count == 0 and h.units == "1" and h.margin == pytest.approx(1.0)
    assert h.witness == h.worst and h.witness.value == pytest.approx(1.0) and h.witness.step == 0
    assert h.witness.note == "connected, lambda2 = 1"
    assert h.details["distance_margin"] == pytest.approx(CHAIN_R - 1.0) and h.details["periods_with_crossings"] == 0
    assert h.details["distinct_graphs"] == 1 and h.details["margin_at_samples"] == pytest.approx(1.0)
    near = scenario([(10.0, 5.0, 0.0), (10.5, 5.0, 0.0)], goals=[(30, 0), (30, 1)])
    assert check_proximity_connectivity(trace(near, still(1, 2))).details["distance_margin"] == pytest.approx(1.2)
    one = check_proximity_connectivity(trace(near, poses=np.array([near.starts])))  # a single sample
    assert one.status is Status.HOLDS and one.details["periods_with_crossings"] == 0


def test_maintained_counts_cross_group_and_overlong_edges_over_all_steps():
    # group 0 = agents 0, 1 (1 m apart), group 1 = agent 2; R_s = 1.25; an edge of exactly R_s counts
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0), (10.75, 6.0, 0.0)], goals=[(30, 0), (30, 1), (30, 2)],
                 groups=[0, 0, 1], sensing_radius=CHAIN_R)
    edges = [[(0, 1), (0, 2)], [], [(0, 1), (1, 2), (0, 2)]]
    v = check_maintained_connectivity(trace(s, still(3, 3), edges=edges))
    assert v.details["cross_group_edges_ignored"] == 3 and v.details["overlong_edges_at_samples"] == 0
    assert v.count == 1 and v.witness.step == 1 and v.witness.agents in ((0,), (1,))  # step 1 has no edge at all
    far = scenario([(10.0, 5.0, 0.0), (11.25, 5.0, 0.0), (13.0, 5.0, 0.0)], goals=[(30, 0), (30, 1), (30, 2)],
                   sensing_radius=CHAIN_R, groups=[0, 0, 1])
    edges = [[(0, 1)], [(0, 1)], [(0, 1)]]
    assert check_maintained_connectivity(trace(far, still(3, 3), edges=edges)).status is Status.HOLDS
    too_far = trace(far, still(3, 3), edges=[[(1, 0)], [], []], poses=np.repeat(
        np.array([[(10.0, 5.0, 0.0), (11.5, 5.0, 0.0), (13.0, 5.0, 0.0)]]), 4, axis=0))
    v = check_maintained_connectivity(too_far)
    assert v.details["overlong_edges_at_samples"] == 1 and v.count == 3


def test_several_groups_and_periods_with_crossings_are_told_apart():
    # group 0 = agents 0 (rest at (10, 5)) and 1; group 1 = agents 2 (rest at (20, 5)) and 3.  Each
    # period starts (recorded poses) with the mover 1 m east of its partner, heading east, and
    # half-turns with radius 0.3 as in chain(): agent 1 in periods 0, 1 and 2, agent 3 in period 0
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0), (20.0, 5.0, 0.0), (21.0, 5.0, 0.0)],
                 goals=[(30, 0), (30, 1), (30, 2), (30, 3)], groups=[0, 0, 1, 1], sensing_radius=CHAIN_R,
                 v_max=5.0, omega_max=10.0, dt=0.5)
    u = np.zeros((3, 4, 2))
    u[:, 1] = half_turn(0.3, 0.5)
    u[0, 3] = half_turn(0.3, 0.5)
    poses = np.repeat(s.starts[None], 4, axis=0)
    v = check_proximity_connectivity(trace(s, u, poses=poses))
    assert v.status is Status.VIOLATED and v.count == 4 and v.details["periods_with_crossings"] == 4
    assert v.details["disconnected_between_samples_only"] == 4 and v.details["disconnected_samples"] == 0
    assert (v.witness.step, v.witness.group) == (0, 0)  # group 0 before group 1 in the same period


def test_a_group_too_far_apart_to_meet_has_no_candidates():
    s = scenario([(10.0, 5.0, 0.0), (11.0, 5.0, 0.0), (40.0, 5.0, 0.0), (41.0, 5.0, 0.0)],
                 goals=[(30, 0), (30, 1), (30, 2), (30, 3)], groups=[0, 0, 1, 1])
    poses = np.repeat(s.starts[None], 3, axis=0)
    poses[1:, 3, 0] = 50.0  # agent 3 is 10 m from agent 2 at t_1 and t_2
    v = check_proximity_connectivity(trace(s, still(2, 4), poses=poses))
    assert v.count == 2 and v.witness.group == 1 and v.witness.step == 1
    assert v.details["periods_with_crossings"] == 0


def test_an_edge_of_exactly_r_s_throughout_is_fixed():
    s = scenario([(10.0, 5.0, 0.0), (10.75, 6.0, 0.0)], goals=[(30, 0), (30, 1)], sensing_radius=CHAIN_R)
    v = check_proximity_connectivity(trace(s, still(2, 2)))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(2.0) and v.details["periods_with_crossings"] == 0


def test_an_edge_that_bulges_out_during_a_long_period_is_broken_there():
    # R_s = 1: agent 0 rests at (10, 5); agent 1 runs 4 rad of the unit circle around (10, 5.2) in 8 s,
    # centred on its top: 0.935 m from agent 0 at both samples, 1.2 m at t = 4 s.  The Lipschitz bound
    # on the edge's length, (f(a) + f(b) + L h) / 2 = 2.9 m, does not fix the edge in
    phi0 = math.pi / 2 - 2.0
    start = (10.0 + math.cos(phi0), 5.2 + math.sin(phi0), phi0 + math.pi / 2)
    s = scenario([(10.0, 5.0, 0.0), start], goals=[(30, 0), (30, 1)], sensing_radius=1.0, dt=8.0)
    tr = trace(s, np.array([[[0.0, 0.0], [0.5, 0.5]]]), edges=[[(0, 1)]])
    assert np.linalg.norm(tr.poses[1, 1, :2] - tr.poses[1, 0, :2]) == pytest.approx(math.sqrt(1.04 + 0.4 * math.cos(2)))
    for check in (check_proximity_connectivity, check_maintained_connectivity):
        v = check(tr)
        assert v.status is Status.VIOLATED and v.witness.semantics is Semantics.BETWEEN_SAMPLES
        assert v.witness.t == pytest.approx(4.0, abs=1e-6)


def test_an_edge_range_search_cut_short_by_max_depth_says_so_with_its_certified_margin():
    """Agent 1 drives a full circle of radius 0.25 m around (7, 3) in 2 s while agent 0 rests at (6, 3): the
    edge reaches 1.25 m > R_s = 1.2 m at t = 1 s.  One halving cannot find that maximum; the verdict must say
    its search was cut short, and the certified margin (from the upper bound) stays below the true -0.05 m."""
    s = scenario([(6.0, 3.0, 0.0), (7.0, 2.75, 0.0)], goals=[(9, 0), (9, 1)], sensing_radius=1.2, dt=2.0)
    controls = np.array([[[0.0, 0.0], [0.25 * np.pi, np.pi]]])
    tr = trace(s, controls, edges=[[(0, 1)]])
    full = check_edge_range(tr)
    assert full.status is Status.VIOLATED and full.margin == pytest.approx(-0.05, abs=1e-6)
    assert full.details["search_exhausted"] is False
    assert full.details["certified_margin"] == pytest.approx(-0.05, abs=1e-6)
    short = check_edge_range(tr, Options(max_depth=1))
    assert short.details["search_exhausted"] is True
    assert short.details["certified_margin"] <= -0.05 + 1e-9 < short.margin
    samples = check_edge_range(tr, SAMPLES_ONLY)
    assert samples.details["search_exhausted"] is False
    assert samples.details["certified_margin"] == samples.margin == pytest.approx(1.2 - math.hypot(1.0, 0.25))


def test_the_certified_margin_is_that_of_the_longest_edge_among_several():
    """Beside the circling pair (longest 1.25 m between samples), agent 2 rests 1 m above agent 0: the certified
    margin is the circling edge's, not the resting one's."""
    s = scenario([(6.0, 3.0, 0.0), (7.0, 2.75, 0.0), (6.0, 4.0, 0.0)], goals=[(9, 0), (9, 1), (9, 2)],
                 sensing_radius=1.2, dt=2.0)
    controls = np.array([[[0.0, 0.0], [0.25 * np.pi, np.pi], [0.0, 0.0]]])
    tr = trace(s, controls, edges=[[(0, 1), (0, 2)]])
    assert check_edge_range(tr).details["certified_margin"] == pytest.approx(-0.05, abs=1e-6)
    samples = check_edge_range(tr, SAMPLES_ONLY)
    assert samples.details["certified_margin"] == pytest.approx(1.2 - math.hypot(1.0, 0.25))
