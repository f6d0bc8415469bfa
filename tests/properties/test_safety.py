import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import reference
from properties import Options, Semantics, Status, check_agent_safety, check_obstacle_safety
from properties.arcs import arc_poses, arc_positions

from .builders import half_turn, scenario, still, trace

EXACT = Options(safety_slack=0.0)
SAMPLES_ONLY = Options(between_samples=False, safety_slack=0.0)


def head_on(speed: float, gap: float, offset: float = 0.0, dt: float = 0.1):
    """Agents 0 and 1 on parallel lines ``offset`` apart, driving toward each other at
    ``speed`` from ``gap`` apart along x, for one period."""
    s = scenario([(-gap / 2, 0.0, 0.0), (gap / 2, offset, math.pi)], goals=[(5, 0), (-5, 0)], v_max=50.0, dt=dt)
    return trace(s, np.array([[[speed, 0.0], [speed, 0.0]]]))


def test_agents_passing_through_each_other_between_samples_are_caught():
    # 0.6 m apart at both samples (every sample is safe); they meet at t = 0.05 s
    tr = head_on(6.0, 0.6)
    d0 = np.linalg.norm(tr.poses[0, 0, :2] - tr.poses[0, 1, :2])
    d1 = np.linalg.norm(tr.poses[1, 0, :2] - tr.poses[1, 1, :2])
    assert d0 == pytest.approx(0.6) and d1 == pytest.approx(0.6)
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.VIOLATED
    assert v.margin == pytest.approx(-0.2, abs=1e-9)  # distance 0 at the crossing
    w = v.witness
    assert w.semantics is Semantics.BETWEEN_SAMPLES and w.step == 0 and w.agents == (0, 1)
    assert w.t == pytest.approx(0.05, abs=1e-9) and w.value == pytest.approx(0.0, abs=1e-9)
    assert v.details["violating_samples"] == 0 and v.details["violating_between_samples_only"] == 1
    assert v.details["margin_at_samples"] == pytest.approx(0.4)
    # the samples alone see nothing
    s = check_agent_safety(tr, SAMPLES_ONLY)
    assert s.status is Status.HOLDS and s.margin == pytest.approx(0.4)


def test_side_pass_dipping_below_2dm_only_between_samples():
    # lateral offset 0.199 m: at the samples sqrt(0.1^2 + 0.199^2) = 0.2227 m, aligned at t = 0.05 s
    v = check_agent_safety(head_on(1.0, 0.1, offset=0.199), EXACT)
    assert v.status is Status.VIOLATED
    assert v.margin == pytest.approx(-0.001, abs=1e-9)
    assert v.witness.semantics is Semantics.BETWEEN_SAMPLES
    assert v.witness.t == pytest.approx(0.05, abs=1e-9) and v.witness.value == pytest.approx(0.199, abs=1e-9)
    assert v.count == 1


def test_side_pass_just_outside_2dm_holds_with_the_exact_margin():
    v = check_agent_safety(head_on(1.0, 0.1, offset=0.201), EXACT)
    assert v.status is Status.HOLDS
    assert v.margin == pytest.approx(0.001, abs=1e-9)
    assert v.witness.semantics is Semantics.BETWEEN_SAMPLES and v.witness.agents == (0, 1)
    assert v.details["certified_lower_margin"] >= 0.001 - 2e-9


def test_violation_at_a_sample():
    # agent 0 drives 0.03 m toward agent 1 (0.22 m away): 0.19 m apart at t_1
    s = scenario([(0, 0, 0), (0.22, 0, 0)], goals=[(5, 0), (5, 1)])
    tr = trace(s, np.array([[[0.3, 0.0], [0.0, 0.0]]]))
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(-0.01, abs=1e-12)
    assert v.witness.step == 1 and v.witness.semantics is Semantics.SAMPLE and v.witness.t == pytest.approx(0.1)
    assert v.details["violating_samples"] == 1 and v.details["violating_between_samples_only"] == 0


def test_turning_agent_matches_dense_sampling():
    # agent 0 sweeps an arc past a resting agent 1
    s = scenario([(0.0, 0.0, 0.0), (0.5, 0.25, 0.0)], goals=[(5, 0), (5, 1)], v_max=10.0, omega_max=50.0)
    u = np.array([[[4.0, 12.0], [0.0, 0.0]]])
    tr = trace(s, u)
    v = check_agent_safety(tr, EXACT)
    ss = np.linspace(0, 0.1, 200001)
    p0 = arc_positions(np.broadcast_to(tr.poses[0, 0], (len(ss), 3)), np.broadcast_to(u[0, 0], (len(ss), 2)), ss)
    dense = np.linalg.norm(p0 - tr.poses[0, 1, :2], axis=1).min()
    assert v.margin == pytest.approx(dense - 0.2, abs=1e-7)
    assert v.margin <= dense - 0.2 + 1e-12
    assert v.status is (Status.VIOLATED if dense < 0.2 else Status.HOLDS)


def test_one_agent_is_not_applicable():
    v = check_agent_safety(trace(scenario([(0, 0, 0)], goals=[(1, 1)]), still(3, 1)))
    assert v.status is Status.NOT_APPLICABLE and math.isnan(v.margin)


@settings(max_examples=8)
@given(seed=st.integers(0, 2**31 - 1))
def test_many_agents_agree_with_brute_force(seed):
    rng = np.random.default_rng(seed)
    n, k = 30, 10
    grid = np.array([(x, y) for x in range(6) for y in range(5)], float) * 0.45
    starts = np.column_stack((grid, rng.uniform(-np.pi, np.pi, n)))
    s = scenario(starts, goals=grid + 20.0, sensing_radius=0.5)
    u = np.stack((rng.uniform(-0.3, 0.3, (k, n)), rng.uniform(-2, 2, (k, n))), axis=-1)
    tr = trace(s, u)
    p = tr.poses[..., :2]
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)
    d[:, np.arange(n), np.arange(n)] = np.inf
    assert check_agent_safety(tr, SAMPLES_ONLY).margin == pytest.approx(d.min() - 0.2, abs=1e-12)
    full = check_agent_safety(tr, EXACT)
    assert full.margin <= d.min() - 0.2 + 1e-12
    # dense brute force over each period (error <= relative speed * spacing / 2 = 3e-5 m)
    ss = np.linspace(0, 0.1, 1001)
    dense = np.inf
    iu = np.triu_indices(n, 1)
    for kk in range(k):
        q = arc_positions(tr.poses[kk][None], tr.controls[kk][None], ss[:, None])  # (S, N, 2)
        dense = min(dense, np.linalg.norm(q[:, iu[0]] - q[:, iu[1]], axis=-1).min())
    # the value found is within distance_tolerance of the true minimum, which the dense grid bounds from above
    assert full.margin <= dense - 0.2 + EXACT.distance_tolerance
    assert full.details["certified_lower_margin"] <= dense - 0.2
    assert full.margin == pytest.approx(dense - 0.2, abs=3e-5)


# -- obstacles ---------------------------------------------------------------


def test_box_corner_cut_between_samples():
    # the agent drives along a line whose closest point to the corner (1, 1) is 0.099 m away,
    # 0.1 m before and after it at the samples
    box = reference.Box((0.0, 0.0), (1.0, 1.0))
    e = np.array([1.0, -1.0]) / math.sqrt(2)
    near = np.array([1.0, 1.0]) + 0.099 * np.array([1.0, 1.0]) / math.sqrt(2)
    start = near - 0.1 * e
    s = scenario([(*start, math.atan2(e[1], e[0]))], goals=[(3, 3)], obstacles=[box], v_max=5.0)
    tr = trace(s, np.array([[[2.0, 0.0]]]))
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(-0.001, abs=1e-9)
    assert v.witness.semantics is Semantics.BETWEEN_SAMPLES and v.witness.obstacle == 0 and v.witness.agents == (0,)
    assert v.witness.t == pytest.approx(0.05, abs=1e-9)
    assert v.details["margin_at_samples"] > 0
    assert check_obstacle_safety(tr, SAMPLES_ONLY).status is Status.HOLDS


def test_circle_tangent_pass_between_samples_and_its_safe_twin():
    disc = reference.Circle((0.0, 0.0), 0.5)
    for y, status, margin in ((0.599, Status.VIOLATED, -0.001), (0.601, Status.HOLDS, 0.001)):
        s = scenario([(-0.1, y, 0.0)], goals=[(3, 3)], obstacles=[disc], v_max=5.0)
        v = check_obstacle_safety(trace(s, np.array([[[2.0, 0.0]]])), EXACT)
        assert v.status is status and v.margin == pytest.approx(margin, abs=1e-9)
        assert v.witness.semantics is Semantics.BETWEEN_SAMPLES and v.witness.t == pytest.approx(0.05, abs=1e-9)


def test_agent_inside_a_polygon_at_a_sample():
    tri = reference.Polygon(((0.0, 0.0), (1.0, 0.0), (0.0, 1.0)))
    s = scenario([(-0.15, 0.2, 0.0)], goals=[(3, 3)], obstacles=[tri], v_max=5.0)
    tr = trace(s, np.array([[[2.0, 0.0]], [[0.0, 0.0]]]))  # drives to (0.05, 0.2), inside
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(-0.1, abs=1e-12)
    # the dip begins in period 0 but is visible at the sample t_1: a sample witness
    assert v.witness.step == 1 and v.witness.semantics is Semantics.SAMPLE and v.witness.value == 0.0
    assert v.worst.value == 0.0
    assert v.details["violating_samples"] == 2 and v.details["violating_between_samples_only"] == 0


def test_obstacle_distance_is_independent_of_the_reference_helpers():
    rng = np.random.default_rng(3)
    box = reference.Box((-0.3, -0.2), (0.4, 0.5))
    disc = reference.Circle((2.0, 0.0), 0.3)
    pts = rng.uniform(-1, 3, (40, 2))
    from properties.geometry import point_distances, shapes

    geo = shapes([box, disc])
    ours = [point_distances(g, pts) for g in geo]
    theirs = [reference.obstacles.distances(o, pts) for o in (box, disc)]
    for a, b in zip(ours, theirs):
        assert np.allclose(a, b, atol=1e-12)
    import shapely

    assert np.allclose(ours[0], shapely.distance(geo[0].geometry, shapely.points(pts)), atol=1e-12)


def test_no_obstacles_is_not_applicable():
    v = check_obstacle_safety(trace(scenario([(0, 0, 0)], goals=[(1, 1)]), still(2, 1)))
    assert v.status is Status.NOT_APPLICABLE


def test_sliding_on_the_bound_within_the_slack_holds_beyond_it_is_violated() -> None:
    inside = check_agent_safety(head_on(1.0, 0.1, offset=0.2 - 1e-10))
    assert inside.status is Status.HOLDS
    assert inside.margin == pytest.approx(1e-9 - 1e-10, abs=1e-12)
    beyond = check_agent_safety(head_on(1.0, 0.1, offset=0.2 - 1e-8))
    assert beyond.status is Status.VIOLATED
    assert beyond.margin == pytest.approx(1e-9 - 1e-8, abs=1e-12)


# -- several agents and obstacles, later periods, exact boundaries, periods over 1 s ---------------
# Positions are binary fractions so that distances at the samples are exact (3-4-5 triangles).


def straight(starts, speeds, dt, **kw):
    """A trace of agents driving straight at ``speeds`` (K, N) from ``starts`` (N, 3), one group each."""
    speeds = np.asarray(speeds, float)
    u = np.stack((speeds, np.zeros_like(speeds)), axis=-1)
    goals = [(x + 40.0 + 3.0 * k, y + 40.0) for k, (x, y, _) in enumerate(starts)]
    return trace(scenario(starts, goals=goals, groups=range(len(starts)), dt=dt, v_max=5.0, **kw), u)


def test_a_pass_between_samples_in_a_later_period_names_the_pair_and_the_time():
    # agents 1 and 3 drive toward each other on lines 0.125 m apart during period 1 (t in [2, 4] s),
    # crossing at t = 3 s; agents 0 and 2 rest 2.5 m and more away; every sample is safe
    starts = [(4.0, -6.0, 0.0), (5.5, -4.0, 0.0), (8.0, -2.0, 0.0), (6.5, -3.875, math.pi)]
    tr = straight(starts, [[0, 0, 0, 0], [0, 0.5, 0, 0.5], [0, 0, 0, 0]], dt=2.0)
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.VIOLATED
    assert v.margin == pytest.approx(0.125 - 0.2, abs=1e-9)
    w = v.witness
    assert w.agents == (1, 3) and w.step == 1 and w.semantics is Semantics.BETWEEN_SAMPLES
    assert w.t == pytest.approx(3.0, abs=1e-4) and w.value == pytest.approx(0.125, abs=1e-9)
    assert v.worst.agents == (1, 3) and v.worst.t == pytest.approx(3.0, abs=1e-4)
    assert v.count == 1
    assert v.details["violating_samples"] == 0 and v.details["violating_between_samples_only"] == 1
    at_samples = math.hypot(1.0, 0.125) - 0.2  # agents 1 and 3 at t = 2 s and t = 4 s
    assert v.details["margin_at_samples"] == pytest.approx(at_samples, abs=1e-12)
    assert v.margin - 1e-9 <= v.details["certified_lower_margin"] <= v.margin
    samples = check_agent_safety(tr, SAMPLES_ONLY)
    assert samples.status is Status.HOLDS and samples.count == 0
    assert samples.margin == pytest.approx(at_samples, abs=1e-12) and samples.witness.agents == (1, 3)


def test_a_dip_that_lasts_to_the_next_sample_is_a_sample_violation_only():
    # agent 1 closes on the resting agent 0 (3, 2): 1.5 m at t_0, t_1; 0.6 m at t_2; 0.15 m at t_3
    starts = [(3.0, 2.0, 0.0), (4.5, 2.0, math.pi)]
    tr = straight(starts, [[0, 0], [0, 0.6], [0, 0.3]], dt=1.5)
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.details["violating_samples"] == 1 and v.details["violating_between_samples_only"] == 0
    assert v.witness.semantics is Semantics.SAMPLE and v.witness.step == 3 and v.witness.t == pytest.approx(4.5)
    assert v.margin == pytest.approx(0.15 - 0.2, abs=1e-9)


def test_pairs_exactly_at_two_dm_hold_and_a_dip_between_such_samples_does_not():
    # d_m = 0.3125: 2 d_m = 0.625 = |(0.375, 0.5)|.  Agent 0 rests at (5, 3); agent 2 rests exactly
    # 0.625 away at (5.375, 2.5); agent 1 drives from (4.625, 3.5) to (5.375, 3.5) in 1.5 s, 0.625 m
    # from agent 0 at both samples and 0.5 m at t = 0.75 s
    starts = [(5.0, 3.0, 0.0), (4.625, 3.5, 0.0), (5.375, 2.5, 0.0)]
    tr = straight(starts, [[0, 0.5, 0]], dt=1.5, safety_distance=0.3125)
    assert np.linalg.norm(tr.poses[1, 1, :2] - tr.poses[1, 0, :2]) == 0.625
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.details["violating_samples"] == 0 and v.details["violating_between_samples_only"] == 1
    assert v.margin == pytest.approx(0.5 - 0.625, abs=1e-9)
    assert v.witness.agents == (0, 1) and v.witness.t == pytest.approx(0.75, abs=1e-4)
    assert v.details["margin_at_samples"] == 0.0
    resting = straight(starts, [[0, 0, 0]], dt=1.5, safety_distance=0.3125)
    for opts in (EXACT, SAMPLES_ONLY):
        h = check_agent_safety(resting, opts)
        assert h.status is Status.HOLDS and h.margin == 0.0 and h.count == 0
        assert h.witness.agents in ((0, 1), (0, 2))


def test_a_pass_within_a_period_longer_than_a_second_is_a_candidate():
    # dt = 4 s: agents 3 m apart drive at 0.5 m/s toward each other on lines 0.125 m apart and
    # cross at t = 3 s; at the samples they are 3 m and 1 m apart (reach 2 v dt = 4 m)
    starts = [(12.0, 7.0, 0.0), (15.0, 7.125, math.pi)]
    v = check_agent_safety(straight(starts, [[0.5, 0.5]], dt=4.0), EXACT)
    assert v.status is Status.VIOLATED
    assert v.margin == pytest.approx(0.125 - 0.2, abs=1e-9)
    assert v.witness.t == pytest.approx(3.0, abs=1e-4)
    assert v.details["margin_at_samples"] == pytest.approx(math.hypot(1.0, 0.125) - 0.2, abs=1e-12)


def test_an_obstacle_pass_within_a_period_longer_than_a_second_is_a_candidate():
    # circle (10, 5), r = 0.5: agent 0 drives along y = 5.55 from x = 8 to 12 in 4 s (0.05 m from the
    # circle at t = 2 s); agent 1 rests 0.2 m from it, so that the cutoff is 0.2 m
    disc = reference.Circle((10.0, 5.0), 0.5)
    starts = [(8.0, 5.55, 0.0), (10.0, 4.3, 0.0)]
    tr = straight(starts, [[1.0, 0.0]], dt=4.0, obstacles=[disc])
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.VIOLATED
    assert v.margin == pytest.approx(0.05 - 0.1, abs=1e-9)
    assert v.witness.agents == (0,) and v.witness.obstacle == 0 and v.witness.t == pytest.approx(2.0, abs=1e-4)
    assert v.details["margin_at_samples"] == pytest.approx(0.2 - 0.1, abs=1e-12)


def test_an_agent_exactly_at_dm_holds_and_a_dip_between_such_samples_does_not():
    # circle (5, 3), r = 0.375, d_m = 0.25: r + d_m = 0.625 = |(0.375, 0.5)|.  Agent 0 drives from
    # (4.625, 3.5) to (5.375, 3.5), exactly d_m from the circle at both samples, 0.125 m at t = 0.75 s
    disc = reference.Circle((5.0, 3.0), 0.375)
    starts = [(4.625, 3.5, 0.0)]
    tr = straight(starts, [[0.5]], dt=1.5, obstacles=[disc], safety_distance=0.25)
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.details["violating_samples"] == 0 and v.details["violating_between_samples_only"] == 1
    assert v.margin == pytest.approx(0.125 - 0.25, abs=1e-9)
    assert v.witness.semantics is Semantics.BETWEEN_SAMPLES and v.witness.t == pytest.approx(0.75, abs=1e-4)
    assert v.details["margin_at_samples"] == 0.0
    for opts in (EXACT, SAMPLES_ONLY):
        h = check_obstacle_safety(straight(starts, [[0.0]], dt=1.5, obstacles=[disc], safety_distance=0.25), opts)
        assert h.status is Status.HOLDS and h.margin == 0.0 and h.count == 0


def test_a_dip_into_an_obstacle_margin_that_lasts_to_the_next_sample_is_a_sample_violation_only():
    # circle (3, 2), r = 0.5: agent 0 closes from 1.5 m (t_0, t_1) to 0.6 m (t_2) and 0.05 m (t_3)
    disc = reference.Circle((3.0, 2.0), 0.5)
    tr = straight([(5.0, 2.0, math.pi)], [[0], [0.6], [0.3666666666666667]], dt=1.5, obstacles=[disc])
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.details["violating_samples"] == 1 and v.details["violating_between_samples_only"] == 0
    assert v.witness.semantics is Semantics.SAMPLE and v.witness.step == 3
    assert v.margin == pytest.approx(0.05 - 0.1, abs=1e-9)


def test_several_agents_and_obstacles_report_the_closest_approach_and_the_first_violation():
    # box [20, 21] x [-3, -2] and circle (24, -2.5) r = 0.5, d_m = 0.1, dt = 2 s, three periods.
    # Agent 0 drives along y = -1.96 over the box in period 0 (0.04 m above it for x in [20, 21]);
    # agent 1 along y = -2.5 toward the circle in period 2, stopping 0.07 m from it;
    # agent 2 along y = -1.85 over the circle in period 1 (0.15 m away at x = 24): safe
    box = reference.Box((20.0, -3.0), (21.0, -2.0))
    disc = reference.Circle((24.0, -2.5), 0.5)
    starts = [(19.0, -1.96, 0.0), (22.43, -2.5, 0.0), (23.0, -1.85, 0.0)]
    speeds = [[1.5, 0, 0], [0, 0, 1.0], [0, 0.5, 0]]
    tr = straight(starts, speeds, dt=2.0, obstacles=[box, disc])
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.VIOLATED
    assert v.worst.agents == (0,) and v.worst.obstacle == 0 and v.worst.value == pytest.approx(0.04, abs=1e-9)
    assert v.margin == pytest.approx(0.04 - 0.1, abs=1e-9)
    # the first violation in time: agent 0 over the box in period 0, between samples (x = 19 -> 22)
    assert v.witness.agents == (0,) and v.witness.obstacle == 0 and v.witness.step == 0
    assert v.witness.semantics is Semantics.BETWEEN_SAMPLES
    # agent 1 stops 0.07 m from the circle at t_3 = 6 s: a sample violation
    assert v.details["violating_samples"] == 1 and v.details["violating_between_samples_only"] == 1
    assert v.count == 2
    assert v.details["margin_at_samples"] == pytest.approx(0.07 - 0.1, abs=1e-9)
    safe = straight(starts, [[0, 0, 0], [0, 0, 1.0], [0, 0, 0]], dt=2.0, obstacles=[box, disc])
    h = check_obstacle_safety(safe, EXACT)
    assert h.status is Status.HOLDS and h.count == 0
    assert h.worst.agents == (2,) and h.worst.obstacle == 1 and h.worst.step == 1
    assert h.margin == pytest.approx(0.15 - 0.1, abs=1e-9) and h.worst.t == pytest.approx(3.0, abs=1e-4)


def test_obstacle_verdict_fields_slack_and_samples_only():
    disc = reference.Circle((10.0, 5.0), 0.5)
    # agent 0 rests 0.1 - 5e-10 m from the disc: inside d_m by less than the default slack of 1e-9 m
    s = scenario([(11.0, 5.0, 0.0), (13.0, 5.0, 0.0)], goals=[(40, 40), (43, 40)], groups=[0, 1], obstacles=[disc])
    tr = trace(s, still(2, 2), poses=np.repeat(np.array([[(10.6 - 5e-10, 5.0, 0.0), (13.0, 5.0, 0.0)]]), 3, axis=0))
    h = check_obstacle_safety(tr)
    assert h.status is Status.HOLDS and h.count == 0 and h.units == "m" and h.property_id == "safety.obstacles"
    assert h.margin == pytest.approx(5e-10, abs=1e-15)
    w = h.worst
    assert (w.step, w.t, w.agents, w.obstacle, w.semantics) == (0, 0.0, (0,), 0, Semantics.SAMPLE)
    assert h.details["obstacles"] == 1 and h.details["threshold_m"] == pytest.approx(0.1 - 1e-9, abs=1e-18)
    assert "agent-obstacle distance" in h.message and "certified to 1e-09 m" in h.message
    s = check_obstacle_safety(tr, SAMPLES_ONLY)
    assert s.details["candidates"] == 0 and s.details["evaluations"] == 0 and s.details["semantics"] == "samples only"
    one = check_obstacle_safety(trace(tr.scenario, poses=tr.poses[:1]))  # a single sample
    assert one.status is Status.HOLDS and one.details["candidates"] == 0
    none = check_obstacle_safety(trace(scenario([(0, 0, 0)], goals=[(1, 1)]), still(1, 1)))
    assert none.status is Status.NOT_APPLICABLE and none.units == "m" and "no obstacles" in none.message


def test_the_closest_sample_is_named_when_it_is_the_minimum():
    # three agents, two obstacles; the closest approach is agent 2 to obstacle 1 at t_2 (0.5 m), at a sample
    box = reference.Box((20.0, -3.0), (21.0, -2.0))
    disc = reference.Circle((30.0, 4.0), 0.5)
    starts = [(18.0, 0.0, 0.0), (25.0, 0.0, 0.0), (31.0, 6.0, -math.pi / 2)]
    tr = straight(starts, [[0, 0, 0.25], [0, 0, 0.25], [0, 0, 0]], dt=2.0, obstacles=[box, disc])
    h = check_obstacle_safety(tr, EXACT)
    assert h.status is Status.HOLDS and h.margin == pytest.approx(math.hypot(1.0, 1.0) - 0.5 - 0.1, abs=1e-9)
    w = h.worst
    assert (w.step, w.t, w.agents, w.obstacle, w.semantics) == (2, 4.0, (2,), 1, Semantics.SAMPLE)


def test_a_sample_violation_comes_before_a_pass_in_the_same_period_at_the_same_step():
    # agent 0 closes on the disc in period 0 and rests 0.05 m from it (sample violations at steps 1, 2);
    # agent 1 passes over the box in period 1 at 0.02 m (between samples only, step 1 as well): at step 1
    # the sample comes first in time
    disc = reference.Circle((10.0, 5.0), 0.5)
    box = reference.Box((20.0, 4.0), (21.0, 5.0))
    starts = [(11.55, 5.0, math.pi), (19.0, 5.02, 0.0)]
    tr = straight(starts, [[0.5, 0], [0, 1.5]], dt=2.0, obstacles=[disc, box])
    v = check_obstacle_safety(tr, EXACT)
    assert v.details["margin_at_samples"] == pytest.approx(-0.05, abs=1e-9)
    assert v.details["violating_samples"] == 2 and v.details["violating_between_samples_only"] == 1
    assert v.count == 3 and v.witness.step == 1 and v.witness.semantics is Semantics.SAMPLE
    assert v.witness.agents == (0,) and v.worst.agents == (1,) and v.worst.obstacle == 1


def test_a_turning_pass_whose_chord_stays_away_is_still_searched():
    # agent 0 half-turns (radius 0.3) around C = (10, 5.3) in 0.1 s, from (10, 5) to (10, 5.6); a disc of
    # radius 0.05 sits 0.4 m from C at the angle -pi/6, which the arc passes at s = 0.1 / 3: the arc
    # comes within 0.05 m of it, the chord x = 10 within 0.296 m, the samples 0.31 m.  Agent 1 rests
    # 0.15 m from a box, so that the cutoff is 0.15 m
    centre = (10.0 + 0.4 * math.cos(-math.pi / 6), 5.3 + 0.4 * math.sin(-math.pi / 6))
    disc = reference.Circle(centre, 0.05)
    box = reference.Box((20.0, 4.0), (21.0, 5.0))
    s = scenario([(10.0, 5.0, 0.0), (21.15, 4.5, 0.0)], goals=[(40, 40), (43, 40)], groups=[0, 1],
                 obstacles=[disc, box], v_max=50.0, omega_max=50.0)
    u = np.zeros((1, 2, 2))
    u[0, 0] = half_turn(0.3, 0.1)
    v = check_obstacle_safety(trace(s, u), EXACT)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.margin == pytest.approx(0.05 - 0.1, abs=1e-9)
    assert v.witness.semantics is Semantics.BETWEEN_SAMPLES and v.witness.t == pytest.approx(0.1 / 3, abs=1e-6)


def test_a_pass_in_a_later_period_after_a_far_start_is_found():
    # agent 0 starts 2.45 m from the disc (10, 5) r = 0.5 and rests in period 0; in period 1 it drives
    # to (9.4, 5.55); in period 2 along y = 5.55 to (10.6, 5.55), 0.05 m from the disc at x = 10
    disc = reference.Circle((10.0, 5.0), 0.5)
    poses = np.array([[[9.4, 8.0, 0.0]], [[9.4, 8.0, 0.0]], [[9.4, 5.55, 0.0]], [[10.6, 5.55, 0.0]]])
    controls = np.array([[[0.0, 0.0]], [[0.0, 0.0]], [[0.6, 0.0]]])  # only period 2's arc matters
    s = scenario([(9.4, 8.0, 0.0)], goals=[(40, 40)], obstacles=[disc], dt=2.0)
    v = check_obstacle_safety(trace(s, controls, poses=poses), EXACT)
    assert v.status is Status.VIOLATED and v.witness.step == 2
    assert v.margin == pytest.approx(0.05 - 0.1, abs=1e-9) and v.witness.t == pytest.approx(5.0, abs=1e-6)


# -- the message, the details, periods of unequal length, several passes in one period ------------


def test_the_message_and_the_note_say_where_the_first_violation_is():
    # between samples: agents 0.6 m apart at both samples meet at t = 0.05 s
    between = check_agent_safety(head_on(6.0, 0.6), EXACT)
    assert "first at step 0 (t=0.05 s, between samples)" in between.message
    assert "at a sample" not in between.message
    assert between.witness.note.endswith("m < 0.2 m (between samples)")
    # at a sample: agent 0 ends the period 0.19 m from agent 1, at t_1 = 0.1 s
    s = scenario([(0, 0, 0), (0.22, 0, 0)], goals=[(5, 0), (5, 1)])
    sample = check_agent_safety(trace(s, np.array([[[0.3, 0.0], [0.0, 0.0]]])), EXACT)
    assert "first at step 1 (t=0.1 s, at a sample)" in sample.message
    assert sample.witness.note == "inter-agent distance 0.19 m < 0.2 m (at a sample)"
    # the same for an obstacle: circle (3, 2) r = 0.5, the agent reaches 0.05 m from it at t_3 = 4.5 s
    disc = reference.Circle((3.0, 2.0), 0.5)
    tr = straight([(5.0, 2.0, math.pi)], [[0], [0.6], [0.3666666666666667]], dt=1.5, obstacles=[disc])
    obstacle = check_obstacle_safety(tr, EXACT)
    assert "first at step 3 (t=4.5 s, at a sample)" in obstacle.message
    assert obstacle.witness.note.endswith("m < 0.1 m (at a sample)")
    # circle (10, 5) r = 0.5: agent 0 passes 0.05 m from it at t = 2 s, 1.57 m away at both samples
    disc = reference.Circle((10.0, 5.0), 0.5)
    tr = straight([(8.0, 5.55, 0.0), (10.0, 4.3, 0.0)], [[1.0, 0.0]], dt=4.0, obstacles=[disc])
    obstacle = check_obstacle_safety(tr, EXACT)
    assert "first at step 0 (t=2 s, between samples)" in obstacle.message
    assert obstacle.witness.note.endswith("m < 0.1 m (between samples)")


def test_obstacle_details_count_the_search():
    # circle (10, 5) r = 0.5; agent 0 drives along y = 5.55 from x = 8 to 12 in 4 s; agent 1 rests 0.2 m
    # from the circle, so that the cutoff is 0.2 m.  Agent 0's period is the one candidate (Lipschitz
    # bound (1.574 + 1.574 - 4) / 2 < 0, chord 0.05 m); agent 1's is not (bound (0.2 + 0.2) / 2 = cutoff).
    # Straight motion: the chord bound is exact, so the search evaluates the two ends and the chord's
    # closest point and stops there, the tolerance met
    disc = reference.Circle((10.0, 5.0), 0.5)
    tr = straight([(8.0, 5.55, 0.0), (10.0, 4.3, 0.0)], [[1.0, 0.0]], dt=4.0, obstacles=[disc])
    d = check_obstacle_safety(tr, EXACT).details
    assert d["candidates"] == 1 and d["evaluations"] == 3
    assert d["search_exhausted"] is False
    assert d["obstacles"] == 1


def uneven(starts, speeds, widths, **kw):
    """Like :func:`straight`, with periods of the given lengths (s): t_k is their running sum."""
    speeds = np.asarray(speeds, float)
    u = np.stack((speeds, np.zeros_like(speeds)), axis=-1)
    goals = [(x + 40.0 + 3.0 * k, y + 40.0) for k, (x, y, _) in enumerate(starts)]
    s = scenario(starts, goals=goals, groups=range(len(starts)), v_max=5.0, **kw)
    poses = [s.starts.copy()]
    for uk, wk in zip(u, widths):
        poses.append(arc_poses(poses[-1], uk, wk))
    tr = trace(s, u, poses=np.stack(poses))
    return dataclasses.replace(tr, t=np.concatenate(([0.0], np.cumsum(widths))))


def test_a_pass_in_the_longest_of_unequal_periods_is_a_candidate():
    # periods 0.5 s then 4 s (t = 0, 0.5, 4.5 s).  Agents 0 (12, 7) and 1 (15, 7.125) rest in period 0 and
    # drive toward each other at 0.5 m/s in period 1 on lines 0.125 m apart: 3.0026 m apart at t_0 and t_1,
    # 1.0078 m at t_2, crossing at t = 0.5 + 3 = 3.5 s.  Agents 2 and 3 rest 0.25 m apart (the cutoff).
    # A pair can close by 2 * 0.5 m/s * 4 s = 4 m in the long period (by only 0.5 m in the short one)
    starts = [(12.0, 7.0, 0.0), (15.0, 7.125, math.pi), (20.0, 3.0, 0.0), (20.25, 3.0, 0.0)]
    tr = uneven(starts, [[0, 0, 0, 0], [0.5, 0.5, 0, 0]], [0.5, 4.0])
    assert np.allclose(tr.poses[2, :2, :2], [(14.0, 7.0), (13.0, 7.125)], atol=1e-12)
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.margin == pytest.approx(0.125 - 0.2, abs=1e-9)
    w = v.witness
    assert w.agents == (0, 1) and w.step == 1 and w.semantics is Semantics.BETWEEN_SAMPLES
    assert w.t == pytest.approx(3.5, abs=1e-4) and w.value == pytest.approx(0.125, abs=1e-9)
    assert v.details["violating_samples"] == 0 and v.details["violating_between_samples_only"] == 1
    assert v.details["margin_at_samples"] == pytest.approx(0.25 - 0.2, abs=1e-12)
    assert v.details["certified_lower_margin"] <= 0.125 - 0.2 + 1e-12


def test_the_certified_margin_is_the_lowest_over_several_passes():
    # dt = 2 s, one period.  Agents 0 (4, -6) and 1 (5, -5.875) drive toward each other at 0.5 m/s on lines
    # 0.125 m apart, agents 2 (10, -6) and 3 (11, -5.8125) on lines 0.1875 m apart: both pairs cross at
    # t = 1 s and are 1 m apart along x at both samples (hypot(1, 0.125) = 1.0078 m is the sample minimum,
    # the cutoff); the pairs are 5 m apart, beyond the reach 1.0078 + 2 m.  Two candidates, straight
    # motion: the bound of each is its exact minimum, 0.125 m and 0.1875 m
    starts = [(4.0, -6.0, 0.0), (5.0, -5.875, math.pi), (10.0, -6.0, 0.0), (11.0, -5.8125, math.pi)]
    v = check_agent_safety(straight(starts, [[0.5, 0.5, 0.5, 0.5]], dt=2.0), EXACT)
    assert v.details["candidates"] == 2
    assert v.status is Status.VIOLATED and v.count == 2
    assert v.details["violating_between_samples_only"] == 2
    assert v.details["margin_at_samples"] == pytest.approx(math.hypot(1.0, 0.125) - 0.2, abs=1e-12)
    assert v.margin == pytest.approx(0.125 - 0.2, abs=1e-9)
    assert v.worst.agents == (0, 1) and v.witness.agents == (0, 1) and v.witness.t == pytest.approx(1.0, abs=1e-4)
    # a lower bound of the true margin: at most the smaller pass's, within the tolerance of it
    assert v.details["certified_lower_margin"] <= 0.125 - 0.2 + 1e-12
    assert v.details["certified_lower_margin"] == pytest.approx(0.125 - 0.2, abs=2e-9)


def test_agents_meeting_at_a_sample_are_named_as_the_closest_pair():
    # regression: the k-d tree may list the other agent before the point itself on a tie at
    # distance 0, and the closest pair at the samples was then reported as (i, i)
    # dt = 2 s: agent 1 drives down from (5, 3), agent 2 up from (5, 1), both at 0.5 m/s; at t_1 = 2 s both
    # are at (5, 2), distance 0; agent 0 rests 2 m away at (3, 2).  The worst point is the pair (1, 2) at t_1
    starts = [(3.0, 2.0, 0.0), (5.0, 3.0, -math.pi / 2), (5.0, 1.0, math.pi / 2)]
    tr = straight(starts, [[0.0, 0.5, 0.5]], dt=2.0)
    assert np.array_equal(tr.poses[1, 1, :2], tr.poses[1, 2, :2])
    for opts in (EXACT, SAMPLES_ONLY):
        v = check_agent_safety(tr, opts)
        assert v.status is Status.VIOLATED and v.margin == pytest.approx(-0.2, abs=1e-12)
        assert v.witness.agents == (1, 2) and v.witness.step == 1 and v.witness.semantics is Semantics.SAMPLE
        assert v.worst.step == 1 and v.worst.value == 0.0
        assert v.worst.agents == (1, 2)
