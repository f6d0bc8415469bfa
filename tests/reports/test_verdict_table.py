"""The verdict table of ``falsify simulate`` and ``falsify check`` (reports.verdict_table)."""

from __future__ import annotations

import math

import properties
from falsify.verdicts import Verdicts
from reports.verdict_table import render_run, render_table

HOLDS = properties.Verdict("safety.agents", properties.Status.HOLDS, 0.25, "kept apart", units="m")
FREE = properties.Verdict("safety.obstacles", properties.Status.HOLDS, math.inf, "no obstacle", units="m")
BAD = properties.Verdict("goal-reaching", properties.Status.VIOLATED, -1.5, "agent 0 away from its goal", units="m")
NA = properties.Verdict("no-deadlock", properties.Status.NOT_APPLICABLE, math.nan, "too short", units="m/s")


def test_columns_aligned_gated_ids_starred_violations_listed():
    lines = render_table((HOLDS, FREE, BAD, NA), gate=("safety.agents",)).splitlines()
    assert lines[0].split() == ["property", "verdict", "margin", "units", "where"]
    assert lines[1].split() == ["safety.agents", "*", "HOLDS", "0.25", "m"]
    assert lines[2].split() == ["safety.obstacles", "HOLDS", "+inf", "m"]
    assert lines[4].split() == ["no-deadlock", "NOT", "APPLICABLE", "-", "m/s", "too", "short"]
    assert len({line.index(" m") for line in lines[1:4]}) == 1     # the units column lines up
    assert lines[-3:] == ["", "goal-reaching: agent 0 away from its goal", "(* decides the exit code)"]


def test_no_gate_no_footnote():
    assert render_table((HOLDS,)).splitlines()[-1].split() == ["safety.agents", "HOLDS", "0.25", "m"]


SUMMARY = {"scenario": "pair", "agents": 2, "steps": 40, "duration_s": 4.0, "controller": "cbfqp", "solver": "osqp",
           "reading_selection": {"probe": "step", "u_min": 0.025}, "agents_at_goal": 1, "min_agent_distance": 0.5,
           "min_obstacle_distance": None, "min_lambda2": 1.0, "ms_per_agent_step": 0.123456}


def test_the_run_says_what_ran_and_whether_it_passes_its_gate():
    text = render_run(Verdicts((HOLDS, BAD), ("safety.agents",)), SUMMARY)
    lines = text.splitlines()
    assert lines[0] == "scenario            pair  (2 agents, 40 steps, 4 s)"
    assert lines[1] == "controller          cbfqp  solver osqp"
    assert lines[2] == "readings            probe=step, u_min=0.025"
    assert "min obstacle dist.  n/a m (at the samples)" in lines and "ms per agent-step   0.1235" in lines
    assert render_table((HOLDS, BAD), gate=("safety.agents",)) in text
    assert lines[-1] == "run passes: no violation of safety.agents"
    failing = render_run(Verdicts((HOLDS, BAD), ("goal-reaching",)), {**SUMMARY, "reading_selection": {}})
    assert "readings            default set (none selected)" in failing
    assert failing.splitlines()[-1] == "run fails: goal-reaching violated"
