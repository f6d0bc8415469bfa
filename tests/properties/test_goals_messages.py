"""goals.permutation and goals.swap-events: the exact messages and witnesses, the 1e-9 m
agreement of a goal with the swaps, and goals reported as floats whatever the array's dtype."""

from __future__ import annotations

import dataclasses

import numpy as np

from properties import Semantics, Status, check_goal_permutation, check_swap_events

from .builders import scenario, still, trace

ORIGIN = (2000.0, -1500.0)
GOALS = np.array([(2004.0, -1500.0), (2004.0, -1498.5), (2004.0, -1497.0)])


def far_team(goals_over_time=None, events=None, k=3):
    """Three agents resting near (2000, -1500) m for k periods of 1.25 s, goals 4 m ahead."""
    ox, oy = ORIGIN
    s = scenario([(ox, oy, 0), (ox, oy + 1.5, 0), (ox, oy + 3.0, 0)], goals=GOALS, dt=1.25)
    poses = np.repeat(s.starts[None], k + 1, axis=0)
    return trace(s, still(k, 3), poses=poses, goals=goals_over_time, events=events)


def goals_over_time(k=3):
    return np.repeat(GOALS[None], k + 1, axis=0)


def test_a_permutation_at_every_step_says_how_many_steps_it_checked():
    g = goals_over_time(4)
    g[2:, [0, 2]] = GOALS[[2, 0]]
    v = check_goal_permutation(far_team(g, k=4))
    assert v.status is Status.HOLDS and v.margin == 1.0 and v.units == "count"
    assert v.message == "the goals in force are a permutation of the original goals at all 5 steps"
    assert v.details == {"checked": 5, "max_match_error_m": 0.0}


def test_swap_events_without_an_events_file_say_so():
    v = check_swap_events(far_team())
    assert v.status is Status.NOT_APPLICABLE and v.units == "count" and v.property_id == "goals.swap-events"
    assert v.message == "the trace has no events.jsonl (goal swaps not recorded)"


def test_an_unannounced_exchange_names_both_agents():
    """Agents 0 and 2 exchange goals at step 2 (t = 2.5 s) with no event; step 3 keeps them: one defect."""
    g = goals_over_time()
    g[2:, [0, 2]] = GOALS[[2, 0]]
    v = check_swap_events(far_team(g, events=[]))
    assert v.status is Status.VIOLATED and v.count == 1 and v.margin == -1.0
    assert v.message == "step 2: goals of agents 0,2 change without a goal.swap event"
    w = v.witness
    assert (w.step, w.t, w.agents, w.semantics) == (2, 2.5, (0, 2), Semantics.RECORD)
    assert w.note == "goals of agents 0,2 change without a goal.swap event" and v.worst == w


def test_goals_that_are_not_the_announced_swap_are_named_in_the_message():
    """Step 2 announces 0<->1 but the states show 0<->2: all three goals differ from the expected ones."""
    g = goals_over_time()
    g[2:, [0, 2]] = GOALS[[2, 0]]
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1]}]
    v = check_swap_events(far_team(g, events=ev))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.message == "step 2: goals of agents 0,1,2 differ from the announced swaps"
    assert (v.witness.step, v.witness.t, v.witness.agents) == (2, 2.5, (0, 1, 2))


def test_a_goal_moving_by_more_than_1e_9_m_is_a_change():
    """2**-27 m (7.5e-9 m) at x = 2004 m is exact in binary and above the 1e-9 m agreement."""
    g = goals_over_time()
    g[3, 1, 0] += 2.0 ** -27
    v = check_swap_events(far_team(g, events=[]))
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.message == "step 3: goals of agents 1 change without a goal.swap event"
    assert (v.witness.step, v.witness.t, v.witness.agents) == (3, 3.75, (1,))


def test_a_goal_moving_by_less_than_1e_9_m_is_no_change():
    g = goals_over_time()
    g[3, 1, 0] += 2.0 ** -31
    v = check_swap_events(far_team(g, events=[]))
    assert v.status is Status.HOLDS and v.margin == 1.0


def test_the_recorded_goals_are_reported_as_floats_even_from_an_integer_array():
    """Integer goals (m): agents 0 and 1 swap at step 2, the event gives agent 1 the goal (2004, -1501)."""
    s = scenario([(2000, -1500, 0), (2000, -1499, 0)], goals=[(2004, -1500), (2004, -1499)], dt=1.25)
    g = np.repeat(np.array([[2004, -1500], [2004, -1499]], dtype=np.int64)[None], 4, axis=0)
    g[2:, [0, 1]] = g[2:, [1, 0]]
    ev = [{"step": 2, "kind": "goal.swap", "agents": [0, 1], "goals": [[2004, -1499], [2004, -1501]]}]
    tr = trace(s, still(3, 2), events=ev)
    tr = dataclasses.replace(tr, goals=g)
    v = check_swap_events(tr)
    assert v.status is Status.VIOLATED and v.count == 1
    assert v.message == ("step 2: goal.swap of agents 0,1 says agent 1's goal is [2004.0, -1501.0], "
                         "states.csv has [2004.0, -1500.0]")
    assert (v.witness.step, v.witness.t, v.witness.agents) == (2, 2.5, (1,))
