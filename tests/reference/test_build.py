"""Local QP instances from the closed-loop state (reference.qp.build): neighbour
sets and the neighbour order of each problem, against plain per-agent loops."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from reference.proximity import distance
from reference.qp.build import local_problems, neighbour_sets


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 15), radius=st.floats(0.2, 2.0))
@settings(deadline=None)
def test_neighbour_sets_are_every_other_agent_within_the_radius(seed, n, radius):
    points = np.random.default_rng(seed).uniform(-2, 2, (n, 2))
    sets = neighbour_sets(points, radius)
    assert len(sets) == n
    for i, nb in enumerate(sets):
        want = [j for j in range(n) if j != i and distance(points[i], points[j]) <= radius]
        assert nb.dtype.kind == "i" and nb.tolist() == want


@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12), maintained=st.booleans())
@settings(max_examples=40, deadline=None)
def test_connected_neighbours_come_first_each_part_in_increasing_order(seed, n, maintained):
    """N~_i (the maintained edges, or every same-group neighbour) first, then the
    rest of N_i, as the old per-agent construction ordered them."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    # a jittered 4-wide grid of pitch 0.5 m: consecutive agents within R_s, so each group is connected
    starts = np.column_stack((0.5 * (k % 4), 0.5 * (k // 4))) + rng.uniform(-0.025, 0.025, (n, 2))
    size = int(rng.integers(1, 4))
    agents = tuple(reference.Agent((float(x), float(y), 0.0), (float(x) + 5, float(y)), int(a) // size)
                   for a, (x, y) in zip(k, starts))
    scenario = reference.Scenario("sets", reference.Params(), agents, ())
    edges = None
    if maintained:
        pairs = [(i, j) for i in range(n) for j in range(i + 1, n) if rng.random() < 0.4]
        edges = np.asarray(pairs, dtype=int).reshape(-1, 2)
    poses = scenario.starts
    problems = local_problems(scenario, poses, np.zeros((n, 2)), np.zeros((n, 2)), scenario.goals,
                              connected_edges=edges)
    sets = neighbour_sets(poses, scenario.params.sensing_radius)
    for i, p in enumerate(problems):
        if edges is None:
            partners = {int(j) for j in sets[i] if scenario.groups[j] == scenario.groups[i]}
        else:
            partners = {int(b) for a, b in edges if a == i} | {int(a) for a, b in edges if b == i}
        connected = [int(j) for j in sets[i] if j in partners]
        assert p.neighbour_ids.tolist() == connected + [int(j) for j in sets[i] if j not in partners]
        assert p.n_connected == len(connected)
        assert p.neighbour_poses.tobytes() == poses[p.neighbour_ids].tobytes()
