import networkx as nx
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from properties import safe_neighbour_sets, two_hop_neighbourhood
from properties.safe_neighbours import adjacency


def test_small_graphs():
    triangle = [(0, 1), (1, 2), (0, 2)]
    assert safe_neighbour_sets(range(3), triangle) == {0: {1, 2}, 1: {0, 2}, 2: {0, 1}}
    path = [(0, 1), (1, 2)]
    assert safe_neighbour_sets(range(3), path) == {0: set(), 1: set(), 2: set()}
    square = [(0, 1), (1, 2), (2, 3), (3, 0)]
    assert safe_neighbour_sets(range(4), square)[0] == {1, 3}


def test_a_long_cycle_is_conservative():
    hexagon = [(k, (k + 1) % 6) for k in range(6)]
    assert all(s == set() for s in safe_neighbour_sets(range(6), hexagon).values())
    pentagon = [(k, (k + 1) % 5) for k in range(5)]
    assert all(len(s) == 2 for s in safe_neighbour_sets(range(5), pentagon).values())


def test_the_two_hop_ball_uses_edges_between_two_hop_agents():
    # i=0 - 1 - 3 - 4 - 2 - 0: 3 and 4 are both two hops from 0, and the edge (3, 4) closes the cycle
    edges = [(0, 1), (1, 3), (3, 4), (4, 2), (2, 0)]
    adj = adjacency(range(5), edges)
    assert two_hop_neighbourhood(adj, 0) == {0, 1, 2, 3, 4}
    assert safe_neighbour_sets(range(5), edges)[0] == {1, 2}


def _on_short_cycle(g, i, j):
    h = g.copy()
    h.remove_edge(i, j)
    return any(True for _ in nx.all_simple_paths(h, i, j, cutoff=4))


@settings(max_examples=40)
@given(n=st.integers(2, 14), p=st.floats(0.1, 0.6), seed=st.integers(0, 10**6))
def test_safe_means_on_a_cycle_of_length_at_most_five(n, p, seed):
    g = nx.gnp_random_graph(n, p, seed=seed)
    s = safe_neighbour_sets(g.nodes, g.edges)
    for i, j in g.edges:
        assert (j in s[i]) == _on_short_cycle(g, i, j) == (i in s[j])


@settings(max_examples=40)
@given(n=st.integers(2, 12), p=st.floats(0.15, 0.7), seed=st.integers(0, 10**6))
def test_one_safe_removal_keeps_random_graphs_connected(n, p, seed):
    g = nx.gnp_random_graph(n, p, seed=seed)
    assume(nx.is_connected(g))
    for i, safe in safe_neighbour_sets(g.nodes, g.edges).items():
        for j in safe:
            h = g.copy()
            h.remove_edge(i, j)
            assert nx.is_connected(h)
