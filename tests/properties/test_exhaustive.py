"""Exhaustive bounded verification of the auction lemma on the graph atlas."""

import networkx as nx
import pytest

from properties import exhaustive
from properties.exhaustive import connected_mask, verify_single_removal


@pytest.fixture(scope="module")
def report():
    return verify_single_removal(7)


def test_single_safe_removal_never_disconnects_any_graph_up_to_seven_nodes(report):
    assert report.holds and report.failures == () and report.disagreements == 0
    assert report.graphs == 995  # every connected atlas graph with an edge (996 with the 1-node graph)
    assert report.removals == 19754


def test_two_simultaneous_safe_removals_can_disconnect(report):
    bad = report.smallest_simultaneous
    assert bad is not None and report.simultaneous_graphs > 0
    g = nx.Graph(list(bad.edges))
    assert sorted(g.edges) == [(0, 1), (0, 2), (1, 2)]  # the triangle is the smallest instance
    (i, j), (k, l) = bad.first, bad.second
    assert i != k
    for a, b in (bad.first, bad.second):  # each removal alone is fine...
        h = g.copy()
        h.remove_edge(a, b)
        assert nx.is_connected(h)
    g.remove_edges_from([bad.first, bad.second])  # ...both at once are not
    assert not nx.is_connected(g)


def test_the_criterion_is_conservative(report):
    assert report.conservative == 64


def test_a_planted_wrong_criterion_is_caught(monkeypatch):
    # "every neighbour is safe" breaks the lemma: the check must be able to fail
    monkeypatch.setattr(exhaustive, "safe_neighbours", lambda adj, i: frozenset(adj[i]))
    bad = verify_single_removal(4, simultaneous=False)
    assert not bad.holds and bad.failures
    f = bad.failures[0]
    g = nx.Graph(list(f.edges))
    g.remove_edge(f.agent, f.neighbour)
    assert not nx.is_connected(g)


def test_bitmask_connectivity():
    assert connected_mask(3, [0b010, 0b101, 0b010])
    assert not connected_mask(3, [0b010, 0b001, 0b000])
    assert connected_mask(1, [0])
