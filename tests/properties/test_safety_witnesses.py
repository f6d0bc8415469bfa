"""Safety verdicts word for word: the messages, the witness and worst fields, the details, the
not-applicable verdicts, which violation comes first within one step, the closest approach when an arc
only equals the closest sample, and a minimum at the end of an arc reported at the next sample.

Positions are binary fractions and agents drive along +x (heading 0), so that every distance at the
samples and along the straight arcs is exact.
"""

from __future__ import annotations

import numpy as np
import pytest

import reference
from properties import Options, Semantics, Status, check_agent_safety, check_obstacle_safety
from properties.arcs import arc_poses

from .builders import scenario, trace

EXACT = Options(safety_slack=0.0)
SAMPLES_ONLY = Options(between_samples=False, safety_slack=0.0)
CONTINUOUS = "continuous time (held-input arcs between samples)"


def scen(starts, **params) -> reference.Scenario:
    """A scenario with one group per agent and goals far away."""
    goals = [(x + 40.0 + 3.0 * k, y + 40.0) for k, (x, y, _) in enumerate(starts)]
    return scenario(starts, goals=goals, groups=range(len(starts)), v_max=5.0, omega_max=10.0, **params)


def straight(starts, speeds, dt, **params) -> reference.Trace:
    """Agents driving straight at ``speeds`` (K, N) m/s from ``starts``."""
    speeds = np.asarray(speeds, float)
    return trace(scen(starts, dt=dt, **params), np.stack((speeds, np.zeros_like(speeds)), axis=-1))


def closing_pair() -> reference.Trace:
    """d_m = 0.125 (2 d_m = 0.25), dt = 2 s.  Agent 0 drives from (10, 5) at 0.25 m/s toward agent 1
    resting at (11.5, 5): 1.5, 1.0, 0.5 m apart at t = 0, 2, 4 s, closest at the last sample.  Agent 2
    rests at (20, 7), far from both."""
    return straight([(10.0, 5.0, 0.0), (11.5, 5.0, 0.0), (20.0, 7.0, 0.0)], [[0.25, 0, 0], [0.25, 0, 0]],
                    dt=2.0, safety_distance=0.125)


def test_a_holding_agent_verdict_reads_its_closest_sample_in_full():
    v = check_agent_safety(closing_pair(), EXACT)
    assert v.status is Status.HOLDS and v.property_id == "safety.agents" and v.units == "m" and v.count == 0
    assert v.margin == 0.25
    assert v.message == f"min inter-agent distance 0.5 m >= 0.25 m ({CONTINUOUS}, certified to 1e-09 m)"
    w = v.worst
    assert (w.step, w.t, w.agents, w.obstacle, w.value, w.semantics) == (2, 4.0, (0, 1), None, 0.5, Semantics.SAMPLE)
    assert w.note == "minimum inter-agent distance"
    assert v.witness == w
    # the Lipschitz bound of each period, (1.5 + 1 - 0.5) / 2 = 1 and (1 + 0.5 - 0.5) / 2 = 0.5, reaches the
    # cutoff 0.5: no candidate
    assert dict(v.details) == {
        "threshold_m": 0.25, "margin_at_samples": 0.25, "violating_samples": 0, "violating_between_samples_only": 0,
        "certified_lower_margin": 0.25, "semantics": CONTINUOUS, "candidates": 0, "evaluations": 0,
        "search_exhausted": False,
    }


def test_a_samples_only_agent_verdict_says_so_and_searches_nothing():
    v = check_agent_safety(closing_pair(), SAMPLES_ONLY)
    assert v.status is Status.HOLDS and v.margin == 0.25 and v.count == 0
    assert v.message == "min inter-agent distance 0.5 m >= 0.25 m (samples only)"
    assert (v.worst.step, v.worst.t, v.worst.agents, v.worst.semantics) == (2, 4.0, (0, 1), Semantics.SAMPLE)
    assert dict(v.details) == {
        "threshold_m": 0.25, "margin_at_samples": 0.25, "violating_samples": 0, "violating_between_samples_only": 0,
        "certified_lower_margin": 0.25, "semantics": "samples only", "candidates": 0, "evaluations": 0,
    }


def sample_then_pass() -> reference.Trace:
    """2 d_m = 0.25 m, dt = 2 s.  Agent 1 drives from (9, 5) at 0.40625 m/s in period 0 to (9.8125, 5),
    0.1875 m from agent 0 resting at (10, 5): violating samples at t_1 and t_2.  In period 1 agent 3 drives
    along y = 5 from (19, 5) to (21, 5) under agent 2 resting at (20, 5.125): 0.125 m apart at t = 3 s,
    hypot(1, 0.125) m at t_1 and t_2 (between samples only)."""
    starts = [(10.0, 5.0, 0.0), (9.0, 5.0, 0.0), (20.0, 5.125, 0.0), (19.0, 5.0, 0.0)]
    return straight(starts, [[0, 0.40625, 0, 0], [0, 0, 0, 1.0]], dt=2.0, safety_distance=0.125)


def test_a_sample_violation_at_t_k_comes_before_a_deeper_pass_in_period_k():
    v = check_agent_safety(sample_then_pass(), EXACT)
    assert v.status is Status.VIOLATED and v.property_id == "safety.agents" and v.units == "m"
    assert v.count == 3 and v.margin == -0.125
    assert v.message == ("min inter-agent distance 0.125 m < 0.25 m; first at step 1 (t=2 s, at a sample); "
                         "2 violating pair-samples, 1 only between samples")
    w = v.witness
    assert (w.step, w.t, w.agents, w.obstacle, w.value, w.semantics) == (1, 2.0, (0, 1), None, 0.1875, Semantics.SAMPLE)
    assert w.note == "inter-agent distance 0.1875 m < 0.25 m (at a sample)"
    b = v.worst
    assert (b.step, b.agents, b.obstacle, b.value, b.semantics) == (1, (2, 3), None, 0.125, Semantics.BETWEEN_SAMPLES)
    assert b.t == pytest.approx(3.0, abs=1e-9) and b.note == "minimum inter-agent distance"


def test_a_dip_already_visible_at_a_sample_is_not_counted_between_samples():
    # agent 1's approach (period 0) and rest (period 1) dip to 0.1875 m too, but the samples see it
    d = check_agent_safety(sample_then_pass(), EXACT).details
    assert d["violating_samples"] == 2 and d["violating_between_samples_only"] == 1
    assert d["margin_at_samples"] == -0.0625
    assert d["certified_lower_margin"] == pytest.approx(0.125 - 0.25, abs=1e-9)
    assert d["candidates"] == 3 and d["search_exhausted"] is False and d["semantics"] == CONTINUOUS


def test_a_violation_at_t_k_that_clears_by_t_k_plus_1_is_not_counted_between_samples():
    """2 d_m = 0.25 m, dt = 2 s, one period.  Agent 1 is recorded 0.1875 m from agent 0 (10, 5) at t_0 and
    drives away at 0.25 m/s, 0.6875 m off at t_1: its period dips below 0.25 m at t_0 only, a sample.
    Agent 3 drives along y = 5 from (19, 5) to (21, 5) under agent 2 (20, 5.125): 0.125 m at t = 1 s, a
    pass between samples."""
    s = scen([(10.0, 5.0, 0.0), (10.5, 5.0, 0.0), (20.0, 5.125, 0.0), (19.0, 5.0, 0.0)], dt=2.0,
             safety_distance=0.125)
    start = np.array([(10.0, 5.0, 0.0), (10.1875, 5.0, 0.0), (20.0, 5.125, 0.0), (19.0, 5.0, 0.0)])
    u = np.array([[[0.0, 0.0], [0.25, 0.0], [0.0, 0.0], [1.0, 0.0]]])
    v = check_agent_safety(trace(s, u, poses=np.stack((start, arc_poses(start, u[0], 2.0)))), EXACT)
    assert v.status is Status.VIOLATED and v.count == 2 and v.margin == -0.125
    assert v.details["violating_samples"] == 1 and v.details["violating_between_samples_only"] == 1
    assert v.message == ("min inter-agent distance 0.125 m < 0.25 m; first at step 0 (t=0 s, at a sample); "
                         "1 violating pair-samples, 1 only between samples")
    assert (v.witness.step, v.witness.agents, v.witness.value) == (0, (0, 1), 0.1875)
    assert (v.worst.agents, v.worst.t, v.worst.value) == ((2, 3), 1.0, 0.125)


def test_an_arc_that_only_equals_the_closest_sample_leaves_the_sample_as_the_closest_approach():
    """Agents 2 and 3 drive in formation on the same arc, 0.5 m apart all along; agents 0 and 1 rest
    0.5 m apart.  The first closest pair at the samples, (0, 1) at t_0, is the closest approach."""
    s = scen([(10.0, 5.0, 0.0), (10.5, 5.0, 0.0), (20.0, 5.0, 0.0), (20.5, 5.0, 0.0)], dt=2.0, safety_distance=0.125)
    u = np.zeros((1, 4, 2))
    u[0, 2] = u[0, 3] = (0.25, 0.5)
    tr = trace(s, u)
    assert np.array_equal(tr.poses[1, 3, :2] - tr.poses[1, 2, :2], [0.5, 0.0])
    v = check_agent_safety(tr, EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.25
    w = v.worst
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (0, 0.0, (0, 1), 0.5, Semantics.SAMPLE)
    assert v.details["candidates"] == 1


def test_an_agent_arc_closest_at_its_end_is_reported_at_the_next_sample():
    """The recorded poses need not be where the held input's arc ends (a simulator integrates on its own).
    dt = 2 s: agent 0 rests at (10, 5); agent 1 is recorded at (8.5, 5) at every sample, 1.5 m away, but its
    held input in period 1 (0.5 m/s along +x) ends its arc at (9.5, 5), 0.5 m from agent 0, at t_2 = 4 s."""
    s = scen([(10.0, 5.0, 0.0), (8.5, 5.0, 0.0)], dt=2.0, safety_distance=0.125)
    u = np.zeros((3, 2, 2))
    u[1, 1] = (0.5, 0.0)
    v = check_agent_safety(trace(s, u, poses=np.repeat(s.starts[None], 4, axis=0)), EXACT)
    assert v.status is Status.HOLDS and v.margin == 0.5 - 0.25
    assert v.details["margin_at_samples"] == 1.5 - 0.25
    w = v.worst
    assert (w.step, w.t, w.agents, w.obstacle, w.value, w.semantics) == (2, 4.0, (0, 1), None, 0.5, Semantics.SAMPLE)
    assert v.witness == w and w.note == "minimum inter-agent distance"


def test_an_obstacle_arc_closest_at_its_end_is_reported_at_the_next_sample():
    """As above for an obstacle: box 1 [10, 11] x [4, 6]; agent 0 is recorded at (8.5, 5), 1.5 m from it,
    at every sample; its arc of period 1 ends at (9.5, 5), 0.5 m from the box, at t_2 = 4 s."""
    obstacles = [reference.Circle((30.0, 30.0), 0.5), reference.Box((10.0, 4.0), (11.0, 6.0))]
    s = scen([(8.5, 5.0, 0.0)], dt=2.0, obstacles=obstacles)
    u = np.zeros((3, 1, 2))
    u[1, 0] = (0.5, 0.0)
    v = check_obstacle_safety(trace(s, u, poses=np.repeat(s.starts[None], 4, axis=0)), EXACT)
    assert v.status is Status.HOLDS and v.margin == pytest.approx(0.4, abs=1e-15)
    w = v.worst
    assert (w.step, w.t, w.agents, w.obstacle, w.value, w.semantics) == (2, 4.0, (0,), 1, 0.5, Semantics.SAMPLE)
    assert v.witness == w and w.note == "minimum agent-obstacle distance"


def test_the_closest_obstacle_sample_names_its_step_time_agent_and_obstacle():
    """dt = 2 s, disc 0 at (30, 4) r = 0.5, box 1 [20, 21] x [4, 6].  Agent 1 drives from (18, 5) at
    0.25 m/s toward the box: 2, 1.5, 1, 0.5 m from it at t = 0, 2, 4, 6 s.  Agent 0 rests 4 m from the
    box, agent 2 2.5 m from the disc."""
    obstacles = [reference.Circle((30.0, 4.0), 0.5), reference.Box((20.0, 4.0), (21.0, 6.0))]
    tr = straight([(25.0, 5.0, 0.0), (18.0, 5.0, 0.0), (30.0, 7.0, 0.0)], [[0, 0.25, 0]] * 3, dt=2.0,
                  obstacles=obstacles)
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.HOLDS and v.property_id == "safety.obstacles" and v.units == "m" and v.count == 0
    assert v.margin == pytest.approx(0.4, abs=1e-15)
    w = v.worst
    assert (w.step, w.t, w.agents, w.obstacle, w.value, w.semantics) == (3, 6.0, (1,), 1, 0.5, Semantics.SAMPLE)
    assert v.message == f"min agent-obstacle distance 0.5 m >= 0.1 m ({CONTINUOUS}, certified to 1e-09 m)"
    assert v.details["obstacles"] == 2 and v.details["candidates"] == 0
    s = check_obstacle_safety(tr, SAMPLES_ONLY)
    assert s.message == "min agent-obstacle distance 0.5 m >= 0.1 m (samples only)"
    assert (s.worst.step, s.worst.t, s.worst.agents, s.worst.obstacle) == (3, 6.0, (1,), 1)


def test_an_obstacle_sample_violation_names_its_obstacle_in_the_message_and_witness():
    """Disc 0 at (10, 5) r = 0.5 with agent 0 recorded 0.5 m from it; box 1 [20, 21] x [4, 6] with agent 1
    recorded 0.0625 m above it at t = 0, 2, 4 s: three violating samples, the first at t_0."""
    obstacles = [reference.Circle((10.0, 5.0), 0.5), reference.Box((20.0, 4.0), (21.0, 6.0))]
    s = scen([(11.0, 5.0, 0.0), (20.5, 6.5, 0.0)], dt=2.0, obstacles=obstacles)
    poses = np.repeat(np.array([[(11.0, 5.0, 0.0), (20.5, 6.0625, 0.0)]]), 3, axis=0)
    tr = trace(s, np.zeros((2, 2, 2)), poses=poses)
    v = check_obstacle_safety(tr, EXACT)
    assert v.status is Status.VIOLATED and v.property_id == "safety.obstacles" and v.units == "m" and v.count == 3
    assert v.margin == pytest.approx(0.0625 - 0.1, abs=1e-15)
    assert v.message == ("min agent-obstacle distance 0.0625 m < 0.1 m; first at step 0 (t=0 s, at a sample); "
                         "3 violating pair-samples, 0 only between samples")
    w = v.witness
    assert (w.step, w.t, w.agents, w.obstacle, w.value, w.semantics) == (0, 0.0, (1,), 1, 0.0625, Semantics.SAMPLE)
    assert w.note == "agent-obstacle distance 0.0625 m < 0.1 m (at a sample)"
    b = v.worst
    assert (b.step, b.agents, b.obstacle, b.value, b.note) == (0, (1,), 1, 0.0625, "minimum agent-obstacle distance")


def test_fewer_than_two_agents_or_no_obstacle_is_not_applicable_with_the_reason():
    one = check_agent_safety(straight([(3.0, 4.0, 0.0)], [[0.0]], dt=1.0))
    assert one.status is Status.NOT_APPLICABLE and one.property_id == "safety.agents" and one.units == "m"
    assert one.message == "fewer than two agents: no pair to keep apart"
    none = check_obstacle_safety(straight([(3.0, 4.0, 0.0)], [[0.0]], dt=1.0))
    assert none.status is Status.NOT_APPLICABLE and none.property_id == "safety.obstacles" and none.units == "m"
    assert none.message == "the scenario has no obstacles"


def test_a_single_sample_is_judged_at_that_sample_without_a_search():
    s = scen([(10.0, 5.0, 0.0), (10.75, 5.0, 0.0)], obstacles=[reference.Circle((10.0, 4.0), 0.5)],
             safety_distance=0.125)
    tr = trace(s, poses=s.starts[None])
    a = check_agent_safety(tr, EXACT)
    assert a.status is Status.HOLDS and a.margin == 0.5
    assert (a.worst.step, a.worst.t, a.worst.agents) == (0, 0.0, (0, 1))
    assert dict(a.details) == {
        "threshold_m": 0.25, "margin_at_samples": 0.5, "violating_samples": 0, "violating_between_samples_only": 0,
        "certified_lower_margin": 0.5, "semantics": CONTINUOUS, "candidates": 0, "evaluations": 0,
    }
    o = check_obstacle_safety(tr, EXACT)
    assert o.status is Status.HOLDS and o.margin == 0.375
    assert (o.worst.step, o.worst.t, o.worst.agents, o.worst.obstacle) == (0, 0.0, (0,), 0)
    assert dict(o.details) == {
        "threshold_m": 0.125, "margin_at_samples": 0.375, "violating_samples": 0, "violating_between_samples_only": 0,
        "certified_lower_margin": 0.375, "semantics": CONTINUOUS, "candidates": 0, "evaluations": 0, "obstacles": 1,
    }
