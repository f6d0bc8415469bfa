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
    # R_s = 1: agents 0 (10, 10) and 1 (10.9, 10) rest; agent 2 drives in 2 s from (11.8, 10) to
    # (10, 10.9).  Its edge to 1 holds for s/w <= 0.855, its edge to 0 (1.8 m at t_0) from s/w >= 0.505
    # (solve |C(s) - B| = 1 and |C(s) - A| = 1 on the line), so the group is connected throughout:
    # a path at both samples (lambda2 = 1), a triangle in between (lambda2 = 3)
    theta = math.atan2(0.9, -1.8)
    s = scenario([(10.0, 10.0, 0.0), (10.9, 10.0, 0.0), (11.8, 10.0, theta)], goals=[(20, 0), (20, 1), (20, 2)],
                 sensing_radius=1.0, v_max=5.0, dt=2.0)
    tr = trace(s, np.array([[[0.0, 0.0], [0.0, 0.0], [math.hypot(1.8, 0.9) / 2.0, 0.0]]]))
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
