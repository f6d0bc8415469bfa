"""The one "within R_s" rule (reference.proximity) and its independent twin in properties."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from properties.graphs import proximity_edges as checker_edges
from reference.maintained_graph import proximity_edges as controller_edges
from reference.proximity import pairs_within
from reference.qp.build import neighbour_sets


def test_a_pair_exactly_at_the_radius_is_within_although_squared_distances_say_no():
    # ||(1.7, 0)|| is exactly 1.7, but 1.7 * 1.7 = 2.8899999999999997 < fl(2.89): a
    # squared-distance test would drop the edge
    points = np.array([[0.0, 0.0], [1.7, 0.0]])
    assert (1.7 * 1.7) < 2.89
    pairs, dist = pairs_within(points, 1.7)
    assert pairs.tolist() == [[0, 1]] and dist.tolist() == [1.7]
    assert neighbour_sets(points, 1.7)[0].tolist() == [1]
    assert controller_edges(points, np.zeros(2, int), 1.7).tolist() == [[0, 1]]
    assert checker_edges(points, 1.7).tolist() == [[0, 1]]


def test_slack_widens_the_search_and_returns_the_distances():
    points = np.array([[0.0, 0.0], [1.7 + 1e-7, 0.0], [5.0, 0.0]])
    assert pairs_within(points, 1.7)[0].shape == (0, 2)
    pairs, dist = pairs_within(points, 1.7, slack=1e-6)
    assert pairs.tolist() == [[0, 1]] and abs(dist[0] - (1.7 + 1e-7)) < 1e-15


@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=12),
       st.floats(0.1, 3.0), st.floats(0, 2 * np.pi))
def test_controller_and_checker_agree_on_boundary_points(centres, radius, angle):
    # every second point sits at exactly `radius` (as rounded) from its predecessor
    points = []
    for x, y in centres:
        points.append((x, y))
        points.append((x + radius * np.cos(angle), y + radius * np.sin(angle)))
    p = np.array(points)
    expected = [[i, j] for i in range(len(p)) for j in range(i + 1, len(p))
                if np.linalg.norm(p[i] - p[j]) <= radius]
    assert pairs_within(p, radius)[0].tolist() == expected
    assert checker_edges(p, radius).tolist() == expected
    assert controller_edges(p, np.zeros(len(p), int), radius).tolist() == expected


@given(st.integers(0, 2**32 - 1), st.integers(2, 60), st.floats(0.1, 3.0))
def test_every_pair_of_a_few_points_and_the_tree_give_the_same_pairs(seed, n, radius):
    import reference.proximity as proximity

    points = np.random.default_rng(seed).uniform(-3, 3, (n, 2))
    points[1] = points[0] + [radius, 0.0]  # one pair at the radius (as rounded)
    few = pairs_within(points, radius, slack=1e-9)
    saved, proximity._ALL_PAIRS_UP_TO = proximity._ALL_PAIRS_UP_TO, 0
    try:
        tree = pairs_within(points, radius, slack=1e-9)
    finally:
        proximity._ALL_PAIRS_UP_TO = saved
    assert few[0].tolist() == tree[0].tolist() and few[1].tobytes() == tree[1].tobytes()
