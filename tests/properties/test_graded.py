"""Search robustness (``Verdict.robustness``): the margin's sign, values computed by hand, grading before a violation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, strategies as st

from properties import Options, Status, Verdict, check_no_deadlock, check_trace
from properties.graded import arc_positions_between, maintained_bottleneck

from .builders import scenario, trace

R_S = 1.7


def _drift_apart(gap: float, speed: float, steps: int = 10):
    """Two agents ``gap`` m apart on the x axis; agent 1 drives away along +x at ``speed``."""
    u = np.zeros((steps, 2, 2))
    u[:, 1, 0] = speed
    return trace(scenario([(0.0, 0.0, 0.0), (gap, 0.0, 0.0)]), u)


def test_a_violated_verdict_needs_a_negative_robustness_and_a_holding_one_a_non_negative_one() -> None:
    with pytest.raises(ValueError, match="violated verdict needs a negative robustness"):
        Verdict("p", Status.VIOLATED, -1.0, "m", robustness=0.0)
    with pytest.raises(ValueError, match="holding verdict needs a non-negative robustness"):
        Verdict("p", Status.HOLDS, 1.0, "m", robustness=-1e-9)
    assert Verdict("p", Status.HOLDS, 2.0, "m").robustness == 2.0  # defaults to the margin
    assert math.isnan(Verdict.not_applicable("p", "no data").robustness)


def test_graded_takes_the_value_and_gives_it_the_verdicts_sign() -> None:
    holds = Verdict("p", Status.HOLDS, 1.0, "m")
    assert holds.graded(0.25).robustness == 0.25 and holds.graded(-0.5).robustness == 0.0
    violated = Verdict("p", Status.VIOLATED, -1.0, "m")
    assert violated.graded(-0.25).robustness == -0.25
    assert violated.graded(0.5).robustness < 0 and violated.graded(0.0).robustness < 0
    assert holds.graded(math.nan) is holds and holds.graded(0.25).margin == 1.0


def test_proximity_robustness_is_the_sensing_radius_minus_the_widest_spanning_tree_edge() -> None:
    # 1.0 m apart, agent 1 leaves at 0.3 m/s for 1 s: the widest moment is the last sample, 1.3 m
    verdict = check_trace(_drift_apart(1.0, 0.3), ids=["connectivity.proximity"])[0]
    assert verdict.status is Status.HOLDS
    assert verdict.robustness == pytest.approx(R_S - 1.3, abs=1e-12)
    assert verdict.margin != pytest.approx(verdict.robustness)  # the margin is lambda2, not a distance


def test_proximity_robustness_grades_scenarios_that_all_hold() -> None:
    # lambda2 of two agents within range is the same for every gap: the robustness is not
    margins, robustness = [], []
    for gap in (0.5, 0.9, 1.3):
        verdict = check_trace(_drift_apart(gap, 0.0, steps=3), ids=["connectivity.proximity"])[0]
        margins.append(verdict.margin)
        robustness.append(verdict.robustness)
    assert margins[0] == pytest.approx(margins[2])
    assert robustness == pytest.approx([R_S - 0.5, R_S - 0.9, R_S - 1.3])


def test_proximity_robustness_is_negative_once_the_pair_is_out_of_range() -> None:
    verdict = check_trace(_drift_apart(1.5, 0.3), ids=["connectivity.proximity"])[0]
    assert verdict.status is Status.VIOLATED
    assert verdict.robustness == pytest.approx(R_S - 1.8, abs=1e-12)


def test_the_between_sample_instants_lie_on_the_arcs() -> None:
    tr = _drift_apart(1.0, 0.3, steps=2)
    between = arc_positions_between(tr, substeps=3)
    assert between.shape == (6, 2, 2)
    # agent 1 at 1.0 + 0.3 t, t = k dt + dt j / 4
    expected = [1.0 + 0.3 * (k * 0.1 + 0.1 * j / 4) for k in range(2) for j in (1, 2, 3)]
    np.testing.assert_allclose(between[:, 1, 0], expected, atol=1e-12)
    np.testing.assert_allclose(between[:, 0], 0.0, atol=1e-12)


def test_the_maintained_bottleneck_follows_the_recorded_edges_only() -> None:
    points = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.5]])
    # the path 0-1-2 needs its 1.5 m edge, the triangle does not need more than its two shortest
    assert maintained_bottleneck(points, [[0, 1], [1, 2]]) == pytest.approx(1.5)
    assert maintained_bottleneck(points, [[0, 1], [1, 2], [0, 2]]) == pytest.approx(1.5)
    assert maintained_bottleneck(points, [[0, 2], [1, 2]]) == pytest.approx(math.hypot(1.0, 1.5))
    assert maintained_bottleneck(points, [[0, 1]]) == math.inf  # agent 2 is cut off
    assert maintained_bottleneck(points, []) == math.inf
    assert maintained_bottleneck(points[:1], []) == 0.0
    assert maintained_bottleneck(np.zeros((2, 2)), [[0, 1]]) == 0.0  # coincident, still an edge


def _scipy_bottleneck(points: np.ndarray, edges: np.ndarray) -> float:
    """The longest edge of SciPy's minimum spanning tree of the graph (inf: not connected)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

    n = len(points)
    if n < 2:
        return 0.0
    if len(edges) == 0:
        return math.inf
    length = np.linalg.norm(points[edges[:, 0]] - points[edges[:, 1]], axis=1)
    graph = coo_matrix((np.maximum(length, 1e-300), (edges[:, 0], edges[:, 1])), shape=(n, n)).tocsr()
    if connected_components(graph, directed=False)[0] > 1:
        return math.inf
    i, j = minimum_spanning_tree(graph).nonzero()
    return float(np.linalg.norm(points[i] - points[j], axis=1).max(initial=0.0))


@given(n=st.integers(1, 12), seed=st.integers(0, 2**32 - 1), density=st.floats(0.0, 1.0),
       grid=st.booleans())
def test_the_maintained_bottleneck_is_the_longest_edge_of_scipys_spanning_tree(n, seed, density, grid) -> None:
    """Bit for bit, on random graphs (unique undirected edges, as the maintained graph records them),
    with ties of length on a grid and coincident points."""
    rng = np.random.default_rng(seed)
    points = rng.integers(0, 3, (n, 2)).astype(float) if grid else rng.normal(size=(n, 2)) * 2.0
    pairs = np.array([(i, j) for i in range(n) for j in range(i + 1, n)], dtype=int).reshape(-1, 2)
    edges = pairs[rng.random(len(pairs)) < density]
    assert maintained_bottleneck(points, edges) == _scipy_bottleneck(points, edges)


@given(sizes=st.lists(st.integers(1, 6), min_size=1, max_size=4), seed=st.integers(0, 2**32 - 1),
       density=st.floats(0.0, 1.0), grid=st.booleans())
def test_a_forest_of_groups_has_the_largest_of_the_groups_bottlenecks(sizes, seed, density, grid) -> None:
    """``parts`` = the number of groups, edges only within groups: the largest per-group bottleneck
    (inf when a group is cut), bit for bit, with the groups' agents interleaved."""
    rng = np.random.default_rng(seed)
    n = sum(sizes)
    group = rng.permutation(np.repeat(np.arange(len(sizes)), sizes))
    points = rng.integers(0, 3, (n, 2)).astype(float) if grid else rng.normal(size=(n, 2)) * 2.0
    pairs = np.array([(i, j) for i in range(n) for j in range(i + 1, n) if group[i] == group[j]],
                     dtype=int).reshape(-1, 2)
    edges = pairs[rng.random(len(pairs)) < density]
    per_group = []
    for g in range(len(sizes)):
        members = np.flatnonzero(group == g)
        local = {int(a): k for k, a in enumerate(members)}
        inside = np.array([[local[a], local[b]] for a, b in edges.tolist() if group[a] == g], dtype=int).reshape(-1, 2)
        per_group.append(maintained_bottleneck(points[members], inside))
    assert maintained_bottleneck(points, edges, parts=len(sizes)) == max(per_group)


def _team(speeds: np.ndarray, goal_x: float = 5.0):
    """Two agents driving along +x at ``speeds`` (m/s, one per period of 0.1 s) towards goals at ``goal_x``."""
    u = np.zeros((len(speeds), 2, 2))
    u[:, :, 0] = speeds[:, None]
    return trace(scenario([(0.0, 0.0, 0.0), (0.0, 1.0, 0.0)], goals=((goal_x, 0.0), (goal_x, 1.0))), u)


def test_no_deadlock_robustness_falls_as_the_team_slows_while_the_margin_stays() -> None:
    # a team that crawls for 40 periods of every 50-period window but one: the peak, the margin, is the same;
    # far from its goals throughout, its robustness is the slowest half second: the crawl
    threshold = Options().deadlock_speed
    values = []
    for crawl in (0.2, 0.05, 0.01):
        speeds = np.r_[np.full(10, 0.3), np.full(40, crawl), np.full(10, 0.3)]
        verdict = check_no_deadlock(_team(speeds))
        assert verdict.status is Status.HOLDS and verdict.margin == pytest.approx(0.3 - threshold)
        values.append(verdict.robustness)
        assert verdict.robustness == pytest.approx(crawl - threshold)
    assert values[0] > values[1] > values[2] > 0


def test_no_deadlock_robustness_averages_over_the_search_speed_window() -> None:
    # one period at 0.05 m/s among periods at 0.3: every 5-period (0.5 s) window holding it has mean (4 * 0.3 + 0.05) / 5
    threshold = Options().deadlock_speed
    speeds = np.full(60, 0.3)
    speeds[30] = 0.05
    assert check_no_deadlock(_team(speeds)).robustness == pytest.approx((4 * 0.3 + 0.05) / 5 - threshold)
    # a window of 1 s (10 periods) dilutes it twice as much
    wide = check_no_deadlock(_team(speeds), Options(search_speed_window=1.0))
    assert wide.robustness == pytest.approx((9 * 0.3 + 0.05) / 10 - threshold)


def test_no_deadlock_robustness_ignores_the_slowdown_of_arrival() -> None:
    # 55 periods at 0.3 m/s bring the pair to 0.35 m of goals 2 m ahead (1.65 m), then it crawls at 0.01 m/s:
    # the crawl is within approach_radius = 0.5 m of the goals, so the robustness is the en-route speed, while
    # the margin is the peak of the 5 s windows of the crawl at the end
    threshold = Options().deadlock_speed
    speeds = np.r_[np.full(55, 0.3), np.full(60, 0.01)]
    verdict = check_no_deadlock(_team(speeds, goal_x=2.0))
    assert verdict.holds and verdict.margin == pytest.approx(0.01 - threshold)
    assert verdict.robustness == pytest.approx(0.3 - threshold)
    # with an approach radius of 0.2 m the crawl at 0.35 m counts: the slowest en-route window is the crawl
    strict = check_no_deadlock(_team(speeds, goal_x=2.0), Options(approach_radius=0.2))
    assert strict.robustness == pytest.approx(0.01 - threshold)


def test_a_team_never_en_route_is_graded_by_its_windows() -> None:
    # goals 0.4 m ahead, crawling: no agent is ever farther than approach_radius from its goal, and the
    # robustness is the worst 5 s window's (peak - thr) * mean / peak
    threshold = Options().deadlock_speed
    speeds = np.r_[np.full(10, 0.02), np.full(40, 0.005), np.full(10, 0.02)]
    verdict = check_no_deadlock(_team(speeds, goal_x=0.4))
    assert verdict.holds and verdict.margin == pytest.approx(0.02 - threshold)
    mean = (40 * 0.005 + 10 * 0.02) / 50
    assert verdict.robustness == pytest.approx((0.02 - threshold) * mean / 0.02)


def test_no_deadlock_robustness_is_continuous_at_the_threshold_and_negative_below_it() -> None:
    threshold = Options().deadlock_speed
    above = check_no_deadlock(_team(np.full(60, threshold * (1 + 1e-9))))
    below = check_no_deadlock(_team(np.full(60, threshold * (1 - 1e-9))))
    assert above.status is Status.HOLDS and below.status is Status.VIOLATED
    assert 0 <= above.robustness < 1e-11 and -1e-11 < below.robustness < 0
    assert check_no_deadlock(_team(np.zeros(60))).robustness == pytest.approx(-threshold)


def test_a_brief_stop_en_route_grades_to_zero_and_never_violates() -> None:
    # stopped for 2 s (20 periods) of a 5 s window: the verdict holds, so the negative en-route value is clipped to 0
    speeds = np.r_[np.full(20, 0.3), np.zeros(20), np.full(30, 0.3)]
    verdict = check_no_deadlock(_team(speeds))
    assert verdict.holds and verdict.robustness == 0.0


def test_proximity_robustness_is_decided_by_the_widest_group() -> None:
    # group 0: a pair 1.0 m apart; group 1: a pair 1.4 m apart, 5 m away; nobody moves
    scen = scenario([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 5.0, 0.0), (1.4, 5.0, 0.0)], groups=[0, 0, 1, 1])
    verdict = check_trace(trace(scen, np.zeros((3, 4, 2))), ids=["connectivity.proximity"])[0]
    assert verdict.holds and verdict.robustness == pytest.approx(R_S - 1.4, abs=1e-12)
