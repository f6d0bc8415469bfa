"""The edge-deletion auction of Sec. III-C: safe neighbours, (4a), (4b),
max-consensus, and the guarantee that an auction never disconnects the graph.

Connectivity is checked with networkx, independently of the reference's BFS.
"""

from __future__ import annotations

import json
import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from reference.auction import (
    AuctionParams,
    BidRatio,
    local_lambda2,
    max_consensus,
    mutual_boost,
    run_auction,
    safe_neighbours,
    select_and_bid,
)
from reference.graphs import adjacency


@st.composite
def connected_graphs(draw, *, min_nodes: int = 2, max_nodes: int = 12, max_extra: int = 20):
    """(n, edges): a random spanning tree plus random extra edges."""
    n = draw(st.integers(min_nodes, max_nodes))
    edges = {(draw(st.integers(0, k - 1)), k) for k in range(1, n)}
    for _ in range(draw(st.integers(0, max_extra))):
        i, j = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        if i != j:
            edges.add((min(i, j), max(i, j)))
    return n, sorted(edges)


def nx_graph(n, edges):
    g = nx.Graph()
    g.add_nodes_from(range(n))
    g.add_edges_from(edges)
    return g


# -- safe neighbours ----------------------------------------------------------------


def test_no_edge_of_a_tree_is_safe():
    adj = adjacency(5, [(0, 1), (1, 2), (1, 3), (3, 4)])
    assert all(safe_neighbours(adj, i) == () for i in range(5))


def test_every_edge_of_a_triangle_c4_and_c5_is_safe_but_no_edge_of_c6():
    for n, expected in ((3, True), (4, True), (5, True), (6, False)):
        adj = adjacency(n, [(k, (k + 1) % n) for k in range(n)])
        for i in range(n):
            safe = safe_neighbours(adj, i)
            # in C6 the detour around the cycle leaves i's 2-hop neighbourhood
            assert (safe == tuple(sorted(adj[i]))) is expected, (n, i, safe)


def test_safe_set_widens_with_the_hop_radius():
    adj = adjacency(6, [(k, (k + 1) % 6) for k in range(6)])
    assert safe_neighbours(adj, 0, hops=2) == ()
    assert safe_neighbours(adj, 0, hops=3) == (1, 5)


@given(connected_graphs())
def test_removing_any_one_safe_edge_keeps_the_graph_connected(graph):
    n, edges = graph
    adj = adjacency(n, edges)
    g = nx_graph(n, edges)
    for i in range(n):
        for j in safe_neighbours(adj, i):
            h = g.copy()
            h.remove_edge(i, j)
            assert nx.is_connected(h), (edges, i, j)


@given(connected_graphs())
def test_safe_neighbours_match_a_networkx_oracle_of_the_definition(graph):
    n, edges = graph
    adj = adjacency(n, edges)
    g = nx_graph(n, edges)
    for i in range(n):
        region = nx.single_source_shortest_path_length(g, i, cutoff=2).keys()
        expected = []
        for j in sorted(g[i]):
            h = g.subgraph(region).copy()
            h.remove_edge(i, j)
            if nx.has_path(h, i, j):
                expected.append(j)
        assert safe_neighbours(adj, i) == tuple(expected)


def test_two_safe_edges_removed_at_once_can_disconnect():
    """Why exactly one edge per auction: every edge of C4 is safe, but two opposite ones are a cut."""
    adj = adjacency(4, [(0, 1), (1, 2), (2, 3), (0, 3)])
    assert 1 in safe_neighbours(adj, 0) and 3 in safe_neighbours(adj, 2)
    g = nx_graph(4, [(1, 2), (0, 3)])
    assert not nx.is_connected(g)


# -- (4a), (4b) ----------------------------------------------------------------------


def test_local_lambda2_is_of_the_closed_neighbourhood_minus_the_edge():
    # star centre 0 with a triangle 0-1-2 and a pendant 3
    adj = adjacency(4, [(0, 1), (0, 2), (1, 2), (0, 3)])
    # A^0 = whole graph; minus (0, 1): path 1-2-0-3
    assert local_lambda2(adj, 0, 1) == pytest.approx(2 - np.sqrt(2))
    # A^1 = {1, 0, 2} (3 is two hops away); minus (1, 0): the path 1-2-0
    assert local_lambda2(adj, 1, 0) == pytest.approx(1.0)
    assert local_lambda2(adj, 1, 0, hops=2) == pytest.approx(2 - np.sqrt(2))


def test_selection_4a_maximises_lambda2_times_distance_ratio():
    b = select_and_bid(7, (1, 2, 3), (1.0, 2.0, 1.0), 2.0, (1.0, 1.9, 0.5), 0.1, (0.1, 0.2, 0.3))
    scores = [1.0 * 2 / 1.0, 2.0 * 2 / 1.9, 1.0 * 2 / 0.5]
    assert b.scores == pytest.approx(scores)
    assert b.choice == 3
    # (4b): max over S_i of the speed ratio, capped at 100
    assert b.bid == pytest.approx(3.0)
    c = select_and_bid(7, (1, 2, 3), (1.0, 2.0, 1.0), 2.0, (1.0, 1.9, 0.5), 0.1, (0.1, 0.2, 0.3),
                       AuctionParams(bid_ratio=BidRatio.CHOICE))
    assert c.bid == pytest.approx(3.0)
    d = select_and_bid(7, (1, 2, 3), (1.0, 2.0, 1.0), 2.0, (1.0, 1.9, 2.5), 0.1, (0.1, 0.2, 0.3),
                       AuctionParams(bid_ratio=BidRatio.CHOICE))
    assert d.choice == 2 and d.bid == pytest.approx(2.0)


def test_bid_is_capped_at_100_and_minus_one_without_safe_neighbours():
    b = select_and_bid(0, (1,), (1.0,), 1.0, (0.9,), 0.001, (0.3,))
    assert b.bid == 100.0
    b = select_and_bid(0, (1,), (1.0,), 1.0, (0.9,), 0.0, (0.3,))  # standing still, can move without j
    assert b.bid == 100.0
    b = select_and_bid(0, (1,), (1.0,), 1.0, (0.9,), 0.0, (0.0,))  # 0/0: no change
    assert b.bid == 1.0
    e = select_and_bid(0, (), (), 1.0, (), 0.3, ())
    assert e.choice is None and e.bid == -1.0


def test_ties_in_4a_go_to_the_smallest_neighbour():
    b = select_and_bid(0, (4, 2, 9), (1.0, 1.0, 1.0), 1.0, (1.0, 1.0, 1.0), 0.1, (0.1, 0.1, 0.1))
    assert b.choice == 2


def test_mutual_choice_is_boosted_by_one_plus_epsilon():
    bids = {
        0: select_and_bid(0, (1, 2), (1, 1), 1, (0.5, 1), 0.1, (0.2, 0.1)),  # chooses 1
        1: select_and_bid(1, (0, 2), (1, 1), 1, (0.5, 1), 0.1, (0.1, 0.1)),  # chooses 0
        2: select_and_bid(2, (0, 1), (1, 1), 1, (0.5, 1), 0.1, (0.1, 0.1)),  # chooses 0, not mutual
        3: select_and_bid(3, (), (), 1, (), 0.1, ()),
    }
    final = mutual_boost(bids, 0.05)
    assert final == pytest.approx({0: 2.0 * 1.05, 1: 1.0 * 1.05, 2: 1.0, 3: -1.0})


# -- max-consensus ---------------------------------------------------------------------


@given(connected_graphs(), st.data())
def test_max_consensus_agrees_on_the_max_within_diameter_rounds(graph, data):
    n, edges = graph
    adj = adjacency(n, edges)
    bids = data.draw(st.lists(st.sampled_from([-1.0, 0.5, 1.0, 2.0, 100.0]), min_size=n, max_size=n))
    values = dict(enumerate(bids))
    winner = max(range(n), key=lambda i: (bids[i], -i))
    diam = nx.diameter(nx_graph(n, edges))
    result = max_consensus(adj, values, diam)
    assert result.agreed and result.winner == winner
    assert set(result.beliefs.values()) == {winner}


@given(connected_graphs(min_nodes=2), st.data())
def test_max_consensus_disagrees_with_fewer_rounds_than_the_winners_eccentricity(graph, data):
    n, edges = graph
    adj = adjacency(n, edges)
    bids = data.draw(st.lists(st.floats(0, 10), min_size=n, max_size=n, unique=True))
    winner = int(np.argmax(bids))
    ecc = nx.eccentricity(nx_graph(n, edges), winner)
    result = max_consensus(adj, dict(enumerate(bids)), ecc - 1)
    assert not result.agreed and result.winner is None
    far = [v for v, d in nx.single_source_shortest_path_length(nx_graph(n, edges), winner).items() if d == ecc]
    assert all(result.beliefs[v] != winner for v in far)
    assert result.beliefs[winner] == winner


def test_max_consensus_on_a_path_needs_length_rounds():
    adj = adjacency(5, [(0, 1), (1, 2), (2, 3), (3, 4)])
    values = {0: 9.0, 1: 1.0, 2: 1.0, 3: 1.0, 4: 1.0}
    assert max_consensus(adj, values, 3).beliefs == {0: 0, 1: 0, 2: 0, 3: 0, 4: 1}
    assert max_consensus(adj, values, 4).winner == 0


def test_max_consensus_ties_go_to_the_smallest_agent():
    adj = adjacency(3, [(0, 1), (1, 2)])
    assert max_consensus(adj, {0: 1.0, 1: 5.0, 2: 5.0}, 2).winner == 1


# -- the whole auction -------------------------------------------------------------------


@given(connected_graphs(), st.data())
def test_an_auction_never_disconnects_and_removes_at_most_one_safe_edge(graph, data):
    n, edges = graph
    adj = adjacency(n, edges)
    table = data.draw(st.lists(st.tuples(st.floats(0, 5), st.floats(0, 0.3)), min_size=n * n, max_size=n * n))
    d_now = {i: data.draw(st.floats(0, 5)) for i in range(n)}
    speed = {i: data.draw(st.floats(0, 0.3)) for i in range(n)}
    out = run_auction(adj, range(n), d_now, speed, lambda i, j: table[i * n + j])
    g = nx_graph(n, edges)
    if out.removed is not None:
        i, j = out.removed
        assert out.winner == i
        assert j in safe_neighbours(adj, i)
        g.remove_edge(i, j)
    assert nx.is_connected(g)
    assert g.number_of_edges() >= len(edges) - 1
    json.dumps(out.event().to_json(), allow_nan=False)


def test_hand_built_auction_removes_the_winners_choice():
    # a square with one diagonal: 0-1-2-3-0 and 0-2
    adj = adjacency(4, [(0, 1), (1, 2), (2, 3), (0, 3), (0, 2)])
    speed = {0: 0.1, 1: 0.1, 2: 0.1, 3: 0.1}
    d_now = {0: 1.0, 1: 1.0, 2: 1.0, 3: 1.0}

    def evaluate(i, j):  # dropping (1, 2) lets agent 1 move at 0.3
        return (0.5, 0.3) if (i, j) == (1, 2) else (1.0, 0.1)

    out = run_auction(adj, range(4), d_now, speed, evaluate, AuctionParams(epsilon=0.1))
    assert out.removed == (1, 2) and out.winner == 1
    assert out.final_bids[1] == pytest.approx(3.0)
    ev = out.event().to_json()
    assert ev["kind"] == "auction" and ev["removed"] == [1, 2] and ev["winner"] == 1 and ev["rounds"] == 3
    assert ev["safe_sets"]["1"] == [0, 2] and ev["choices"]["1"] == 2
    assert set(ev) >= {"group", "safe_sets", "choices", "bids", "rounds", "winner", "removed"}


def test_prepare_sees_every_evaluated_pair_once_and_in_order_before_the_first_evaluation():
    adj = adjacency(4, [(0, 1), (1, 2), (2, 3), (0, 3), (0, 2)])
    calls: list[tuple[int, int]] = []
    prepared: list[list[tuple[int, int]]] = []

    def evaluate(i, j):
        assert prepared, "evaluate before prepare"
        calls.append((i, j))
        return (0.5, 0.3) if (i, j) == (1, 2) else (1.0, 0.1)

    out = run_auction(adj, [3, 1, 0, 2], {i: 1.0 for i in range(4)}, {i: 0.1 for i in range(4)}, evaluate,
                      AuctionParams(epsilon=0.1), prepare=prepared.append)
    assert prepared == [calls] and len(calls) == len(set(calls)) == 10
    assert [i for i, _ in calls] == sorted(i for i, _ in calls)      # members in increasing order
    assert out.removed == run_auction(adj, range(4), {i: 1.0 for i in range(4)}, {i: 0.1 for i in range(4)},
                                      evaluate, AuctionParams(epsilon=0.1)).removed == (1, 2)


def test_auction_on_a_tree_removes_nothing():
    adj = adjacency(3, [(0, 1), (1, 2)])
    out = run_auction(adj, range(3), {i: 1.0 for i in range(3)}, {i: 0.1 for i in range(3)}, lambda i, j: (1.0, 0.3))
    assert out.removed is None and out.winner is None
    assert out.event().bids == ((0, -1.0), (1, -1.0), (2, -1.0))
    assert out.event().to_json()["bids"] == {"0": -1.0, "1": -1.0, "2": -1.0}


def test_too_few_rounds_remove_nothing():
    adj = adjacency(5, [(0, 1), (1, 2), (2, 3), (3, 4), (0, 2)])
    speed = {i: 0.1 for i in range(5)}
    out = run_auction(adj, range(5), {i: 1.0 for i in range(5)}, speed,
                      lambda i, j: (1.0, 0.3 if i == 0 else 0.1), AuctionParams(rounds=1))
    assert not out.consensus.agreed and out.removed is None


def test_min_bid_blocks_removals_that_do_not_help():
    adj = adjacency(3, [(0, 1), (1, 2), (0, 2)])
    same = run_auction(adj, range(3), {i: 1.0 for i in range(3)}, {i: 0.2 for i in range(3)},
                       lambda i, j: (1.0, 0.2), AuctionParams(min_bid=1.5))
    assert same.removed is None


def test_auction_params_are_validated():
    with pytest.raises(ValueError, match="epsilon"):
        AuctionParams(epsilon=0.0)
    with pytest.raises(ValueError, match="rounds"):
        AuctionParams(rounds=-1)
    assert math.isinf(AuctionParams().bid_cap) is False
