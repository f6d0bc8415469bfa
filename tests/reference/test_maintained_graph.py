"""The maintained graph (A19): initial proximity graph, joins, removals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from reference.graphs import adjacency, diameter, hop_neighbourhood, is_connected, lambda2, normalize_edges
from reference.maintained_graph import JoinRule, MaintainedGraph, proximity_edges


def positions_and_groups(*, min_agents: int = 2, max_agents: int = 12, max_groups: int = 3):
    return st.integers(min_agents, max_agents).flatmap(
        lambda n: st.tuples(
            st.lists(st.tuples(st.floats(-4, 4), st.floats(-4, 4)), min_size=n, max_size=n),
            st.lists(st.integers(0, max_groups - 1), min_size=n, max_size=n),
        )
    )


@given(positions_and_groups(), st.floats(0.2, 3.0))
def test_initial_graph_is_each_groups_proximity_graph(data, radius):
    pts, groups = np.array(data[0]), np.array(data[1])
    g = MaintainedGraph.initial(pts, groups, radius)
    expected = {
        (i, j)
        for i in range(len(pts)) for j in range(i + 1, len(pts))
        if groups[i] == groups[j] and np.linalg.norm(pts[i] - pts[j]) <= radius
    }
    assert {tuple(e) for e in g.edges.tolist()} == expected
    assert np.all(g.edges[:, 0] < g.edges[:, 1]) if len(g.edges) else True


def test_initial_graph_has_no_edge_between_groups():
    pts = np.array([[0, 0], [0.5, 0], [1.0, 0], [1.5, 0]], float)
    g = MaintainedGraph.initial(pts, np.array([0, 0, 1, 1]), 1.7)
    assert g.edges.tolist() == [[0, 1], [2, 3]]


def test_without_removes_exactly_one_edge_and_refuses_a_missing_one():
    g = MaintainedGraph(4, np.array([[0, 1], [1, 2], [2, 3], [0, 3]]))
    h = g.without(2, 1)
    assert h.edges.tolist() == [[0, 1], [0, 3], [2, 3]]
    assert g.edges.tolist() == [[0, 1], [0, 3], [1, 2], [2, 3]]  # immutable
    with pytest.raises(KeyError, match=r"\(1, 2\)"):
        h.without(1, 2)


def test_out_of_range_edge_is_refused():
    with pytest.raises(ValueError, match="outside agents"):
        MaintainedGraph(3, np.array([[0, 3]]))


def test_a_pair_crossing_the_join_radius_joins():
    g = MaintainedGraph(3, np.array([[0, 1]]))
    prev = np.array([[0, 0], [1, 0], [3, 0]], float)
    cur = np.array([[0, 0], [1, 0], [2.3, 0]], float)
    h, added = g.joined(prev, cur, np.zeros(3, int), 1.5)
    assert added.tolist() == [[1, 2]]
    assert h.edges.tolist() == [[0, 1], [1, 2]]


def test_a_removed_pair_that_stays_close_does_not_rejoin():
    g = MaintainedGraph(2, np.array([[0, 1]])).without(0, 1)
    prev = np.array([[0, 0], [1, 0]], float)
    cur = np.array([[0, 0], [0.9, 0]], float)
    h, added = g.joined(prev, cur, np.zeros(2, int), 1.5)
    assert len(added) == 0 and len(h.edges) == 0
    # ... but it rejoins after moving apart and coming back
    _, added = h.joined(np.array([[0, 0], [1.6, 0]]), np.array([[0, 0], [1.4, 0]]), np.zeros(2, int), 1.5)
    assert added.tolist() == [[0, 1]]


def test_pairs_of_different_groups_never_join_and_never_rule_adds_nothing():
    g = MaintainedGraph(2, np.empty((0, 2), int))
    prev, cur = np.array([[0, 0], [3, 0]], float), np.array([[0, 0], [1, 0]], float)
    assert len(g.joined(prev, cur, np.array([0, 1]), 1.5)[1]) == 0
    assert len(g.joined(prev, cur, np.array([0, 0]), 1.5, JoinRule.NEVER)[1]) == 0
    assert len(g.joined(prev, cur, np.array([0, 0]), 1.5, JoinRule.CROSSING)[1]) == 1


def test_proximity_edges_of_one_point_is_empty():
    assert proximity_edges(np.zeros((1, 2)), np.zeros(1, int), 1.0).shape == (0, 2)


# -- graph helpers -------------------------------------------------------------------


def test_normalize_edges_sorts_dedups_and_refuses_self_loops():
    assert normalize_edges([(2, 1), (1, 2), (0, 3)]).tolist() == [[0, 3], [1, 2]]
    with pytest.raises(ValueError, match="self-loop"):
        normalize_edges([(1, 1)])


def test_lambda2_and_connectivity_of_small_graphs():
    path = adjacency(4, [(0, 1), (1, 2), (2, 3)])
    assert is_connected(path, range(4))
    assert not is_connected(path, range(4), without_edge=(1, 2))
    assert lambda2(path, range(4)) == pytest.approx(2 - np.sqrt(2))
    assert lambda2(path, range(4), without_edge=(2, 1)) == pytest.approx(0.0, abs=1e-12)
    complete = adjacency(4, [(i, j) for i in range(4) for j in range(i + 1, 4)])
    assert lambda2(complete, range(4)) == pytest.approx(4.0)
    assert diameter(path, range(4)) == 3
    assert hop_neighbourhood(path, 0, 2) == frozenset({0, 1, 2})


@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)).filter(lambda e: e[0] != e[1]), max_size=25))
def test_normalize_edges_is_the_unique_sorted_rows(edges):
    arr = np.asarray(edges, dtype=int).reshape(-1, 2)
    want = np.unique(np.sort(arr, axis=1), axis=0).reshape(-1, 2)
    got = normalize_edges(edges)
    assert got.dtype == want.dtype and got.tolist() == want.tolist()


@given(st.lists(st.tuples(st.integers(0, 6), st.integers(0, 6)).filter(lambda e: e[0] != e[1]), max_size=25),
       st.sets(st.integers(0, 6)), st.integers(0, 6), st.integers(0, 6))
def test_lambda2_is_that_of_the_induced_laplacian(edges, nodes, a, b):
    """Bit for bit the second eigenvalue of D - A of the induced subgraph minus (a, b)."""
    adj = adjacency(7, edges)
    order = sorted(nodes)
    kept = {frozenset(e) for e in edges} - {frozenset((a, b))}
    got = lambda2(adj, nodes, without_edge=(a, b))
    if len(order) <= 1:
        assert got == float("inf")
    else:
        mat = np.array([[1.0 if frozenset((v, w)) in kept else 0.0 for w in order] for v in order])
        value = float(np.linalg.eigvalsh(np.diag(mat.sum(axis=1)) - mat)[1])
        assert got == (max(value, 0.0) if abs(value) < 1e-12 else value)
