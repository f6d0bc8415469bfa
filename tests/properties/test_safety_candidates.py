"""Which periods the between-samples search takes up, and what it finds there.

A period is searched (a *candidate*, ``details["candidates"]``) when both certified lower bounds of its
distance are below the cutoff ``max(threshold, closest sample)``: the Lipschitz bound
``(f(0) + f(w) - L w) / 2`` and the chord bound ``dist(chord) - A w^2 / 8`` (properties.extrema); a
bound that reaches the cutoff drops it.  Pinned here: both bounds exactly at the cutoff and just below it,
the curvature of a pair's relative motion (the sum of both agents' |v omega|), periods over 1 s, the
depth limit, several candidates and obstacles at once, and a pass exactly at the threshold.

Exact boundaries use two agents driving in formation (the same pose heading and held input): their
relative position is exactly constant, so that f(0) = f(w) = dist(chord) is the binary fraction they start
apart, while L = 2 |v| and A = 2 |v omega| are binary fractions too.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from properties import Options, Semantics, Status, check_agent_safety, check_obstacle_safety

from .builders import scenario, trace

EXACT = Options(safety_slack=0.0)


def scen(starts, **params) -> reference.Scenario:
    """A scenario with one group per agent and goals far away."""
    goals = [(x + 40.0 + 3.0 * k, y + 40.0) for k, (x, y, _) in enumerate(starts)]
    return scenario(starts, goals=goals, groups=range(len(starts)), v_max=5.0, omega_max=10.0, **params)


def formation(apart: float, cutoff: float, dt: float, v: float, omega: float) -> reference.Trace:
    """Agents 0 (10, 5) and 1 (10 + apart, 5) drive the same arc (v, omega) for one period of dt s;
    agents 2 (20, 5) and 3 (20 + cutoff, 5) rest, the closest pair at the samples, which sets the cutoff."""
    s = scen([(10.0, 5.0, 0.0), (10.0 + apart, 5.0, 0.0), (20.0, 5.0, 0.0), (20.0 + cutoff, 5.0, 0.0)], dt=dt)
    u = np.zeros((1, 4, 2))
    u[0, 0] = u[0, 1] = (v, omega)
    tr = trace(s, u)
    assert np.array_equal(tr.poses[1, 1, :2] - tr.poses[1, 0, :2], [apart, 0.0])
    return tr


def test_a_pair_whose_lipschitz_bound_reaches_the_cutoff_is_not_searched():
    # 1 m apart, v = 0.25 m/s for 2 s: (1 + 1 - 2 * 0.25 * 2) / 2 = 0.5 = the cutoff; the chord bound
    # 1 - 2 * 0.25 * 2.5 * 2^2 / 8 = 0.375 is below it
    v = check_agent_safety(formation(1.0, 0.5, 2.0, 0.25, 2.5), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.5 - 0.2
    assert v.details["candidates"] == 0 and v.details["evaluations"] == 0
    assert v.worst.agents == (2, 3)


def test_a_pair_whose_chord_bound_reaches_the_cutoff_is_not_searched():
    # dt = 1.5 s, v = 0.25 m/s, omega = 2 rad/s: the chord bound 1 - 2 * 0.5 * 2.25 / 8 = 0.71875 = the cutoff;
    # the Lipschitz bound (2 - 2 * 0.25 * 1.5) / 2 = 0.625 is below it
    v = check_agent_safety(formation(1.0, 0.71875, 1.5, 0.25, 2.0), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.71875 - 0.2
    assert v.details["candidates"] == 0 and v.details["evaluations"] == 0


def test_a_pair_whose_bounds_are_just_below_the_cutoff_is_searched():
    # as above with the cutoff 0.75 > 0.71875 (A w^2 / 9 = 0.25 would reach it); the pair stays 1 m apart
    v = check_agent_safety(formation(1.0, 0.75, 1.5, 0.25, 2.0), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.75 - 0.2
    assert v.details["candidates"] == 1
    assert v.worst.agents == (2, 3) and v.details["certified_lower_margin"] == 0.75 - 0.2


def mirrored_half_turns() -> reference.Trace:
    """dt = 2 s.  Both agents rest in period 0; in period 1 agent 0 half-turns left around C0 = (7.5, 3.25)
    and agent 1 right around C1 = C0 + (0.5, -0.125), radius r = 0.25, omega = pi / 2.  Their relative
    position is C0 - C1 + (2 r sin(omega s), 0): it goes out along x and back, so the chord is one point
    hypot(0.5, 0.125) = 0.5154 m from the origin, while the pair is 0.125 m apart at s = 1 s (t = 3 s).
    Each agent's |v omega| = r omega^2 = pi^2 / 16; the relative curvature bound is their sum, pi^2 / 8."""
    r, omega = 0.25, math.pi / 2.0
    s = scen([(7.5, 3.0, 0.0), (8.0, 2.875, math.pi)], dt=2.0)
    u = np.zeros((2, 2, 2))
    u[1, 0] = (r * omega, omega)
    u[1, 1] = (r * omega, -omega)
    return trace(s, u)


def test_two_agents_turning_apart_are_searched_by_the_sum_of_their_curvatures():
    tr = mirrored_half_turns()
    assert np.allclose(tr.poses[2, :, :2], [(7.5, 3.5), (8.0, 3.375)], atol=1e-12)
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.margin == pytest.approx(0.125 - 0.2, abs=1e-9)
    w = v.witness
    assert w.step == 1 and w.agents == (0, 1) and w.semantics is Semantics.BETWEEN_SAMPLES
    assert w.t == pytest.approx(3.0, abs=1e-3) and w.value == pytest.approx(0.125, abs=1e-9)
    assert v.details["violating_samples"] == 0 and v.details["violating_between_samples_only"] == 1
    assert v.details["margin_at_samples"] == pytest.approx(math.hypot(0.5, 0.125) - 0.2, abs=1e-12)
    assert v.details["search_exhausted"] is False
    assert v.details["certified_lower_margin"] == pytest.approx(0.125 - 0.2, abs=2e-9)


def test_a_search_stopped_by_the_depth_limit_says_so_and_keeps_a_valid_bound():
    # max_depth = 1: the midpoint s = 1 s (0.125 m) is found, and the halves [0, 1] and [1, 2] s are left with
    # the chord bound 0.125 - (pi^2 / 8) * 1^2 / 8 (above their Lipschitz bound
    # (0.5154 + 0.125 - (pi / 4) * 1) / 2 = -0.072)
    v = check_agent_safety(mirrored_half_turns(), Options(safety_slack=0.0, max_depth=1))
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(0.125 - 0.2, abs=1e-12)
    assert v.witness.t == pytest.approx(3.0, abs=1e-12)
    assert v.details["search_exhausted"] is True
    assert v.details["certified_lower_margin"] == pytest.approx(0.125 - math.pi**2 / 64 - 0.2, abs=1e-12)


def test_an_obstacle_search_stopped_by_the_depth_limit_says_so():
    """dt = 2 s: agent 0 half-turns left around (10, 5), radius 0.25, passing (10.25, 5) at s = 1 s, 0.0625 m
    from the disc (10.5625, 5) r = 0.25 (hypot(0.5625, 0.25) - 0.25 = 0.3655 m at both samples)."""
    omega = math.pi / 2.0
    s = scen([(10.0, 4.75, 0.0)], dt=2.0, obstacles=[reference.Circle((10.5625, 5.0), 0.25)])
    tr = trace(s, np.array([[[0.25 * omega, omega]]]))
    for depth, exhausted in ((1, True), (60, False)):
        v = check_obstacle_safety(tr, Options(safety_slack=0.0, max_depth=depth))
        assert v.status is Status.VIOLATED and v.count == 1
        assert v.margin == pytest.approx(0.0625 - 0.1, abs=1e-9)
        assert v.witness.t == pytest.approx(1.0, abs=1e-3) and v.witness.semantics is Semantics.BETWEEN_SAMPLES
        assert v.details["search_exhausted"] is exhausted
    assert v.details["certified_lower_margin"] == pytest.approx(0.0625 - 0.1, abs=2e-9)


def full_turn_past_a_disc(rest_at: float) -> reference.Trace:
    """dt = 2 s.  Agent 0 drives a full circle (v = 0.25 m/s, omega = pi) from (18.5, 5), 1 m from the disc
    (20, 5) r = 0.5, back to where it started (its arc ends exactly there); agent 1 rests ``rest_at`` m
    above the box [30, 31] x [3, 4], the closest sample, which sets the cutoff."""
    obstacles = [reference.Circle((20.0, 5.0), 0.5), reference.Box((30.0, 3.0), (31.0, 4.0))]
    s = scen([(18.5, 5.0, 0.0), (30.5, 4.0 + rest_at, 0.0)], dt=2.0, obstacles=obstacles)
    tr = trace(s, np.array([[[0.25, math.pi], [0.0, 0.0]]]))
    assert np.array_equal(tr.poses[1, 0, :2], [18.5, 5.0])
    return tr


def test_an_obstacle_period_whose_lipschitz_bound_reaches_the_cutoff_is_not_searched():
    # (1 + 1 - 0.25 * 2) / 2 = 0.75 = the cutoff; the chord bound 1 - 0.25 pi * 4 / 8 = 0.61 is below it
    v = check_obstacle_safety(full_turn_past_a_disc(0.75), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.75 - 0.1
    assert v.details["candidates"] == 0 and v.details["evaluations"] == 0
    assert v.worst.agents == (1,) and v.worst.obstacle == 1


def turn_away_from_a_disc(rest_at: float) -> reference.Trace:
    """dt = 1.5 s.  Agent 0 starts 0.75 m above the disc (10, 5) r = 0.5, at (10, 6.25), heading -1.4 rad,
    and turns left (v = 0.25 m/s, omega = 2 rad/s, |v omega| = 0.5) by 3 rad: its chord points 0.1 rad above
    +x, away from the disc, so that the chord's closest point is the start, 0.75 m away.  Chord bound:
    0.75 - 0.5 * 1.5^2 / 8 = 0.609375; the arc ends 0.7988 m from the disc, so that the Lipschitz bound
    (0.75 + 0.7988 - 0.375) / 2 = 0.587 is lower.  Agent 1 rests ``rest_at`` m above the box
    [20, 21] x [3, 4], the closest sample, which sets the cutoff."""
    obstacles = [reference.Circle((10.0, 5.0), 0.5), reference.Box((20.0, 3.0), (21.0, 4.0))]
    s = scen([(10.0, 6.25, -1.4), (20.5, 4.0 + rest_at, 0.0)], dt=1.5, obstacles=obstacles)
    return trace(s, np.array([[[0.25, 2.0], [0.0, 0.0]]]))


def test_an_obstacle_period_whose_chord_bound_reaches_the_cutoff_is_not_searched():
    v = check_obstacle_safety(turn_away_from_a_disc(0.609375), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.609375 - 0.1
    assert v.details["candidates"] == 0 and v.details["evaluations"] == 0


def test_an_obstacle_period_whose_bounds_are_just_below_the_cutoff_is_searched():
    # cutoff 0.625: 0.609375 < 0.625 (0.75 - 0.5 * 2.25 / 9 = 0.625 would reach it), and 0.587 < 0.625
    # (1.5 times it would not be)
    v = check_obstacle_safety(turn_away_from_a_disc(0.625), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.625 - 0.1
    assert v.details["candidates"] == 1
    assert v.worst.agents == (1,) and v.worst.obstacle == 1


def passes_over_two_obstacles() -> reference.Trace:
    """dt = 2 s, d_m = 0.1, disc 0 (10, 5) r = 0.5, box 1 [20, 21] x [4, 5].  In period 0, at 1 m/s along
    +x: agent 0 along y = 5.55 from x = 9 to 11, 0.05 m from the disc at t = 1 s (0.6413 m at the samples);
    agent 1 along y = 5.08 from x = 19.5 to 21.5, 0.08 m above the box for x in [20, 21] (0.5064 m at the
    samples); agent 2 along y = 5.7 from x = 19.5 to 21.5, 0.7 m above the box: its Lipschitz bound
    (2 * 0.8602 - 2) / 2 is below the cutoff 0.5064 (the closest sample), its chord 0.7 m is not."""
    obstacles = [reference.Circle((10.0, 5.0), 0.5), reference.Box((20.0, 4.0), (21.0, 5.0))]
    s = scen([(9.0, 5.55, 0.0), (19.5, 5.08, 0.0), (19.5, 5.7, 0.0)], dt=2.0, obstacles=obstacles)
    return trace(s, np.array([[[1.0, 0.0]] * 3]))


def test_passes_over_two_obstacles_are_each_found_and_the_deepest_is_the_worst():
    v = check_obstacle_safety(passes_over_two_obstacles(), EXACT)
    assert v.status is Status.VIOLATED and v.count == 2
    assert v.details["violating_samples"] == 0 and v.details["violating_between_samples_only"] == 2
    assert v.details["candidates"] == 2
    assert v.margin == pytest.approx(0.05 - 0.1, abs=1e-9)
    assert v.details["certified_lower_margin"] == pytest.approx(0.05 - 0.1, abs=2e-9)
    assert v.details["margin_at_samples"] == pytest.approx(math.hypot(0.5, 0.08) - 0.1, abs=1e-12)
    for w in (v.witness, v.worst):
        assert (w.step, w.agents, w.obstacle, w.semantics) == (0, (0,), 0, Semantics.BETWEEN_SAMPLES)
        assert w.t == pytest.approx(1.0, abs=1e-6) and w.value == pytest.approx(0.05, abs=1e-9)
    assert "2 only between samples" in v.message


def test_a_pass_over_the_box_alone_is_found_at_its_depth():
    # the same passes without agent 0: the worst is agent 1 over box 1, 0.08 m while x is in [20, 21]
    tr = passes_over_two_obstacles()
    s = scen([(19.5, 5.08, 0.0), (19.5, 5.7, 0.0)], dt=2.0, obstacles=tr.scenario.obstacles)
    v = check_obstacle_safety(trace(s, np.array([[[1.0, 0.0]] * 2])), EXACT)
    assert v.status is Status.VIOLATED and v.count == 1 and v.details["candidates"] == 1
    assert v.margin == pytest.approx(0.08 - 0.1, abs=1e-9)
    assert (v.worst.agents, v.worst.obstacle) == ((0,), 1) and v.worst.value == pytest.approx(0.08, abs=1e-9)
    assert 0.5 - 1e-9 <= v.worst.t <= 1.5 + 1e-9


def test_a_pass_exactly_at_2_d_m_holds_with_margin_zero():
    # 2 d_m = 0.25: agent 0 drives from (9, 5) to (11, 5) in 2 s under agent 1 resting at (10, 5.25)
    s = scen([(9.0, 5.0, 0.0), (10.0, 5.25, 0.0)], dt=2.0, safety_distance=0.125)
    v = check_agent_safety(trace(s, np.array([[[1.0, 0.0], [0.0, 0.0]]])), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.0 and v.count == 0
    w = v.worst
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (0, 1.0, (0, 1), 0.25, Semantics.BETWEEN_SAMPLES)
    assert v.details["violating_between_samples_only"] == 0


def test_a_pass_exactly_at_d_m_from_an_obstacle_holds_with_margin_zero():
    # d_m = 0.125: agent 0 drives along y = 5.625 from x = 9 to 11 in 2 s over disc 1 (10, 5) r = 0.5
    obstacles = [reference.Box((30.0, 30.0), (31.0, 31.0)), reference.Circle((10.0, 5.0), 0.5)]
    s = scen([(9.0, 5.625, 0.0)], dt=2.0, safety_distance=0.125, obstacles=obstacles)
    v = check_obstacle_safety(trace(s, np.array([[[1.0, 0.0]]])), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.0 and v.count == 0
    w = v.worst
    assert (w.step, w.t, w.agents, w.obstacle, w.value, w.semantics) == (0, 1.0, (0,), 1, 0.125,
                                                                         Semantics.BETWEEN_SAMPLES)
