import numpy as np
import pytest

from properties import (Options, Semantics, Status, check_goal_permutation, check_goal_reaching,
                        check_swap_events)

from .builders import scenario, still, trace

GOALS = [(1.0, 0.0), (1.0, 1.0), (1.0, 2.0)]


def three(goals_over_time=None, events=None, end=None):
    s = scenario([(0, 0, 0), (0, 1, 0), (0, 2, 0)], goals=GOALS)
    poses = np.repeat(s.starts[None], 4, axis=0)
    if end is not None:
        poses[-1, :, :2] = end
    return trace(s, still(3, 3), poses=poses, goals=goals_over_time, events=events)


def test_goal_reaching_margin_is_tolerance_minus_the_farthest_final_distance():
    end = np.array(GOALS) + [[0.0, 0.0], [0.03, 0.0], [0.0, -0.04]]
    v = check_goal_reaching(three(end=end))
    assert v.status is Status.HOLDS and v.margin == pytest.approx(0.05 - 0.04)
    assert v.witness.agents == (2,) and v.witness.step == 3 and v.witness.semantics is Semantics.SAMPLE
    end[0] += [0.0, 0.06]
    v = check_goal_reaching(three(end=end))
    assert v.status is Status.VIOLATED and v.margin == pytest.approx(0.05 - 0.06)
    assert v.witness.agents == (0,) and v.count == 1
    assert check_goal_reaching(three(end=end), Options(goal_tolerance=0.07)).status is Status.HOLDS


def test_goal_reaching_uses_the_current_goal_after_a_swap():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[2:, [0, 1]] = g[2:, [1, 0]]
    end = np.array(GOALS)[[1, 0, 2]]
    assert check_goal_reaching(three(g, end=end)).status is Status.HOLDS
    assert check_goal_reaching(three(end=end)).status is Status.VIOLATED


def test_swapped_goals_are_a_permutation():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[2:, [0, 1]] = g[2:, [1, 0]]
    v = check_goal_permutation(three(g))
    assert v.status is Status.HOLDS and v.margin == 1.0


def test_a_duplicated_goal_is_not_a_permutation():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[1:, 0] = g[1:, 1]
    v = check_goal_permutation(three(g))
    assert v.status is Status.VIOLATED and v.margin == -3.0 and v.count == 3
    assert v.witness.step == 1 and v.witness.agents == (0, 1)


def test_a_foreign_goal_is_not_a_permutation():
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[3, 2] += [0.0, 1e-6]
    v = check_goal_permutation(three(g))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 3 and v.witness.agents == (2,) and v.witness.value == pytest.approx(1e-6)


def _swapped(step=2):
    g = np.repeat(np.array(GOALS)[None], 4, axis=0)
    g[step:, [0, 1]] = g[step:, [1, 0]]
    return g


def test_swap_events_announce_every_goal_change():
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1], "goals": [list(GOALS[1]), list(GOALS[0])]}]
    v = check_swap_events(three(_swapped(), events=ev))
    assert v.status is Status.HOLDS and v.details["swaps"] == 1


def test_unannounced_goal_change():
    v = check_swap_events(three(_swapped(), events=[]))
    assert v.status is Status.VIOLATED and v.margin == -1.0
    assert v.witness.step == 2 and v.witness.agents == (0, 1) and "without a goal.swap" in v.message


def test_swap_event_with_the_wrong_goals_or_step():
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1], "goals": [list(GOALS[0]), list(GOALS[1])]}]
    v = check_swap_events(three(_swapped(), events=ev))
    assert v.status is Status.VIOLATED and v.count == 2 and "says agent 0's goal" in v.message
    late = [{"step": 3, "kind": "goal.swap", "agents": [0, 1]}]
    v = check_swap_events(three(_swapped(), events=late))
    assert v.status is Status.VIOLATED and v.witness.step == 2  # unannounced at 2, then announced but not made at 3


def test_malformed_swap_event_and_no_events_file():
    v = check_swap_events(three(events=[{"step": 1, "kind": "goal.swap", "agents": [0]}]))
    assert v.status is Status.VIOLATED and "malformed" in v.message
    assert check_swap_events(three()).status is Status.NOT_APPLICABLE


# -- away from the origin, exact boundaries, every field of the verdicts ----------------------------
# 0.625 = |(0.375, 0.5)| exactly in binary floating point


def far_team(goals_over_time=None, events=None, end=None, origin=(2000.0, -1500.0), k=3):
    """Three agents near ``origin`` resting for k periods of 0.5 s; ``end`` moves their last poses."""
    ox, oy = origin
    goals = [(ox + 4.0, oy), (ox + 4.0, oy + 1.5), (ox + 4.0, oy + 3.0)]
    s = scenario([(ox, oy, 0), (ox, oy + 1.5, 0), (ox, oy + 3.0, 0)], goals=goals, dt=0.5)
    poses = np.repeat(s.starts[None], k + 1, axis=0)
    if end is not None:
        poses[-1, :, :2] = end
    return trace(s, still(k, 3), poses=poses, goals=goals_over_time, events=events), np.array(goals)


def test_goal_reaching_reports_every_field_and_counts_the_exact_tolerance_as_reached():
    tr0, goals = far_team()
    # the goals in force at the end are not those of the step before: agents 1 and 2 swap at step 3
    g = np.repeat(goals[None], 4, axis=0)
    g[3, [1, 2]] = goals[[2, 1]]
    end = goals[[0, 2, 1]] + [[0.375, 0.5], [0.0, 0.25], [0.0, -1.0]]  # 0.625, 0.25 and 1.0 m off
    tr, _ = far_team(g, end=end)
    v = check_goal_reaching(tr, Options(goal_tolerance=0.625))
    assert v.status is Status.VIOLATED and v.count == 1 and v.units == "m" and v.property_id == "goal-reaching"
    assert v.margin == pytest.approx(0.625 - 1.0)
    w = v.witness
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (3, 1.5, (2,), pytest.approx(1.0), Semantics.SAMPLE)
    assert "agent 2" in w.note and v.worst == w
    assert v.details == {"tolerance_m": 0.625, "agents_at_goal": 2, "agents": 3, "away": [2]}
    assert "1 of 3 agents" in v.message and "t=1.5 s" in v.message
    end[2] = goals[1] + [0.0, -0.5]
    h = check_goal_reaching(far_team(g, end=end)[0], Options(goal_tolerance=0.625))
    assert h.status is Status.HOLDS and h.count == 0 and h.units == "m" and h.property_id == "goal-reaching"
    assert h.margin == 0.0 and h.witness.agents == (0,) and h.worst == h.witness and h.witness.t == 1.5
    assert h.details["agents_at_goal"] == 3 and h.details["away"] == [] and "all 3 agents" in h.message


def test_permutation_matching_tolerance_is_inclusive_and_read_from_the_options():
    _, goals = far_team()
    g = np.repeat(goals[None], 4, axis=0)
    g[2, 0] += [0.375, 0.5]  # 0.625 m from its original goal at step 2 only
    tr, _ = far_team(g)
    loose = check_goal_permutation(tr, Options(goal_match_tolerance=0.625))
    assert loose.status is Status.HOLDS and loose.details == {"checked": 4, "max_match_error_m": 0.625}
    strict = check_goal_permutation(tr)
    assert strict.status is Status.VIOLATED and strict.count == 1
    w = strict.witness
    assert (w.step, w.t, w.agents, w.value) == (2, 1.0, (0,), pytest.approx(0.625))
    assert "agent 0's goal" in w.note and "none of the original goals" in w.note
    # a goal exactly at the tolerance from goal 1 while agent 1 holds goal 1: goal 1 is held twice
    g = np.repeat(goals[None], 4, axis=0)
    g[1:, 0] = goals[1] + [0.375, 0.5]
    v = check_goal_permutation(far_team(g)[0], Options(goal_match_tolerance=0.625))
    assert v.status is Status.VIOLATED and v.count == 3
    w = v.witness
    assert (w.step, w.t, w.agents, w.value) == (1, 0.5, (0, 1), 0.0) and "agents 0,1 share original goal 1" in w.note


def test_swap_events_compare_goals_absolutely_far_from_the_origin():
    _, goals = far_team()
    g = np.repeat(goals[None], 4, axis=0)
    g[2:, [0, 1]] = goals[[1, 0]]
    off = goals[0] + [1e-3, 0.0]  # 1e-3 m off at x = 2004 m (a relative error of 5e-7)
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1], "goals": [list(goals[1]), list(off)]}]
    v = check_swap_events(far_team(g, events=ev)[0])
    assert v.status is Status.VIOLATED and v.count == 1 and v.units == "count"
    w = v.witness
    assert (w.step, w.t, w.agents) == (2, 1.0, (1,)) and "says agent 1's goal" in w.note
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1], "goals": [list(goals[1] + [2e-9, 0]), list(goals[0])]}]
    assert check_swap_events(far_team(g, events=ev)[0]).count == 1  # agreement is to 1e-9 m
    # the states themselves, 1e-3 m off the swapped goals
    g[2:, 1] += [1e-3, 0.0]
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1]}]
    v = check_swap_events(far_team(g, events=ev)[0])
    assert v.status is Status.VIOLATED and v.count == 1
    assert (v.witness.step, v.witness.t, v.witness.agents) == (2, 1.0, (1,))
    assert "differ from the announced swaps" in v.message
    g[2, 1] += [1e-6, 0.0]
    assert check_swap_events(far_team(g, events=[])[0]).witness.t == 1.0


def test_swap_events_count_what_they_checked():
    _, goals = far_team()
    g = np.repeat(goals[None], 4, axis=0)
    g[1:, [0, 2]] = goals[[2, 0]]
    g[3:, [0, 1]] = g[3:, [1, 0]]
    ev = [{"step": 1, "kind": "goal.swap", "agents": [0, 2]}, {"step": 3, "kind": "goal.swap", "agents": [0, 1]}]
    v = check_swap_events(far_team(g, events=ev)[0])
    assert v.status is Status.HOLDS and v.details == {"checked": 4, "swaps": 2} and "2 swaps" in v.message
    missing = check_swap_events(far_team(events=[])[0])
    assert missing.status is Status.HOLDS and missing.details["checked"] == 4
    absent = check_swap_events(far_team()[0])
    assert absent.status is Status.NOT_APPLICABLE and absent.units == "count"
    bad = check_swap_events(far_team(events=[{"step": 2, "kind": "goal.swap", "agents": [0]}])[0])
    assert bad.status is Status.VIOLATED and bad.witness.step == 2
