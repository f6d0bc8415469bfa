"""no-livelock at its exact progress threshold (a window making exactly livelock_progress is
no livelock) with periods of 1.25 s, and the exact message of a no-deadlock with no qualifying window."""

from __future__ import annotations

import math

import numpy as np

from properties import Options, Semantics, Status, check_no_deadlock, check_no_livelock

from .builders import scenario, trace

FAR = [(40.0, 10.0, 0.0), (40.0, 11.5, 0.0)]
DT = 1.25
STEP = 0.125 * DT  # 0.15625 m per period at 0.125 m/s, exact in binary


def team(v, goals=((60.0, 10.0), (60.0, 11.5))):
    """Two agents heading +x from FAR at the speed profile v (K,), periods of 1.25 s."""
    v = np.asarray(v, float)
    u = np.zeros((len(v), 2, 2))
    u[:, :, 0] = v[:, None]
    return trace(scenario(FAR, goals=goals, dt=DT), u)


def back_and_forth():
    """8 periods forward, then two cycles of 4 forward and 4 back (0.125 m/s)."""
    return np.r_[np.full(8, 0.125), np.tile(np.r_[np.full(4, 0.125), np.full(4, -0.125)], 2)]


def test_a_window_making_exactly_the_required_progress_is_no_livelock():
    """10 s windows are 8 periods; window j <= 7 progresses (8 - j) * 0.15625 m, j = 8..16 none.

    With livelock_progress = 0.15625 m, window 7 makes exactly that: only j = 8..16 are livelocks.
    """
    lv = check_no_livelock(team(back_and_forth()), Options(livelock_window=10.0, livelock_progress=STEP))
    assert lv.status is Status.VIOLATED and lv.count == 9 and lv.margin == -STEP
    assert lv.details["livelocked_windows"] == 9 and lv.details["window_steps"] == 8
    w = lv.witness
    assert (w.step, w.t, w.agents, w.value, w.semantics) == (8, 10.0, (0, 1), 0.0, Semantics.WINDOW)


def test_steady_progress_exactly_at_the_threshold_holds_with_margin_zero():
    """Straight at 0.125 m/s: every 8-period window brings both agents 1.25 m closer."""
    h = check_no_livelock(team(np.full(16, 0.125)), Options(livelock_window=10.0, livelock_progress=1.25))
    assert h.status is Status.HOLDS and h.count == 0 and h.margin == 0.0
    assert h.details["livelocked_windows"] == 0
    assert (h.witness.step, h.witness.t, h.witness.value) == (0, 0.0, 1.25)
    assert h.message == "no livelock: every moving 10 s window makes >= 1.25 m progress"


def test_a_team_at_its_goals_throughout_cannot_be_deadlocked():
    goals = tuple(p[:2] for p in FAR)
    d = check_no_deadlock(team(np.zeros(12), goals=goals), Options(deadlock_window=10.0))
    assert d.status is Status.HOLDS and d.margin == math.inf and d.units == "m/s"
    assert d.message == "no window with an agent away from its goal throughout: nothing can be deadlocked"
    assert d.details == {"window_steps": 8, "speed_threshold": 1e-3, "speed_source": "controls",
                         "min_mean_speed": 0.0}
