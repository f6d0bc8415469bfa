"""no-deadlock and no-livelock: a window counts when at every one of its samples *some* agent
(not necessarily every one) is away from its goal, and not when the team is at its goals at
any one of its samples (periods of 1.25 s, 10 s windows of 8 periods)."""

from __future__ import annotations

import numpy as np

from properties import Options, Semantics, Status, check_no_deadlock, check_no_livelock

from .builders import scenario, trace

FAR = [(40.0, 10.0, 0.0), (40.0, 11.5, 0.0)]
DT = 1.25
WINDOW = Options(deadlock_window=10.0, livelock_window=10.0)


def pair(v0, v1, goals):
    """Two agents heading +x from FAR at the speed profiles v0, v1 (K,), periods of 1.25 s."""
    u = np.zeros((len(v0), 2, 2))
    u[:, 0, 0], u[:, 1, 0] = v0, v1
    return trace(scenario(FAR, goals=goals, dt=DT), u)


def test_a_stop_with_one_agent_at_its_goal_and_one_away_is_a_deadlock():
    """Agent 0 sits on its goal, agent 1 is 20 m from its own; stopped 12 periods: windows 0..4 all dead."""
    d = check_no_deadlock(pair(np.zeros(12), np.zeros(12), goals=((40.0, 10.0), (60.0, 11.5))), WINDOW)
    assert d.status is Status.VIOLATED and d.count == 5 and d.margin == -1e-3
    w = d.witness
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (0, 0.0, (1,), 0.0, Semantics.WINDOW)
    assert w.note == "stopped for 15 s (peak mean speed 0 m/s)"
    assert d.details["first_deadlock_steps"] == [0, 11]
    assert d.message == ("deadlock: mean speed below 0.001 m/s from step 0 (t=0 s) to step 11 "
                         "while 1 agent(s) are away from their goals")


def test_one_agent_shuttling_while_the_other_sits_on_its_goal_is_a_livelock():
    """Agent 1 drives 8 periods at 0.25 m/s (0.3125 m each), then shuttles 4 forward, 4 back, twice.

    The mean distance falls by (8 - j) * 0.15625 m over window j <= 7 and not at all over j = 8..16.
    """
    shuttle = np.r_[np.full(8, 0.25), np.tile(np.r_[np.full(4, 0.25), np.full(4, -0.25)], 2)]
    tr = pair(np.zeros(24), shuttle, goals=((40.0, 10.0), (60.0, 11.5)))
    lv = check_no_livelock(tr, WINDOW)
    assert lv.status is Status.VIOLATED and lv.count == 9 and lv.margin == -0.05
    w = lv.witness
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (8, 10.0, (1,), 0.0, Semantics.WINDOW)
    assert lv.worst.step == 8


def test_a_livelock_window_starting_with_the_team_at_its_goals_does_not_count():
    """Both agents start on their goals and drive away at 0.125 m/s: every window loses 1.25 m,
    but window 0 begins at a sample where nobody is away, so only windows 1..4 are livelocks."""
    v = np.full(12, 0.125)
    lv = check_no_livelock(pair(v, v, goals=((40.0, 10.0), (40.0, 11.5))), WINDOW)
    assert lv.status is Status.VIOLATED and lv.count == 4 and lv.margin == -1.25 - 0.05
    w = lv.witness
    assert (w.step, w.t, w.agents, w.value) == (1, 1.25, (0, 1), -1.25)
