"""The text and figures of ``falsify paper`` (reports.paper_text, reports.paper_figure) from run records."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

import reference
from falsify.experiments.outcomes import Outcome
from falsify.experiments.paper import RunResult
from reports.paper_figure import paper_figure_png
from reports.paper_text import TABLE_COLUMNS, markdown_table, paper_markdown

PNG = b"\x89PNG\r\n\x1a\n"


def _runs() -> list[RunResult]:
    done = RunResult("pair", "cbfqp", "CBF-QP", Outcome.COMPLETED, steps=40, completion_time=4.0, agents=2,
                     agents_at_goal=2, margin_agents=0.25, margin_obstacles=0.125, margin_connectivity=0.5,
                     min_lambda2=1.0, s_per_agent_step=0.002, cpu_s_per_agent_step=0.001,
                     paper_s_per_agent_step=0.004, step_cap=100, wall_cap=30.0, stop_reason="")
    missing = RunResult("pair", "mpc10", "MPC (T = 10)", Outcome.UNAVAILABLE, paper_s_per_agent_step=0.1,
                        note="casadi has no IPOPT")
    return [done, missing]


def test_one_row_per_run_and_a_dash_for_every_measure_of_a_run_that_did_not_run():
    lines = markdown_table(_runs()).splitlines()
    assert lines[0] == "| " + " | ".join(TABLE_COLUMNS) + " |" and lines[1] == "|" + "---|" * len(TABLE_COLUMNS)
    done = [c.strip() for c in lines[2].strip("|").split("|")]
    assert done == ["pair", "CBF-QP", "completed", "40", "4", "2/2", "0.2500", "0.1250", "0.5000", "1", "0.002",
                    "0.001", "0.004", "0.5", "0", "cap 100 steps, 30 s wall"]
    missing = [c.strip() for c in lines[3].strip("|").split("|")]
    assert missing[2] == "**unavailable**: casadi has no IPOPT" and missing[3:12] == ["-"] * 9
    assert missing[12:] == ["0.1", "-", "-", "none"]


def test_the_document_names_the_configuration_the_readings_and_what_was_unavailable():
    config = SimpleNamespace(name="tiny", deadlock_window=7, reading_set="literal", reading_overrides={"probe": "step"})
    text = paper_markdown(_runs(), config, wall_time=12.34)
    assert text.startswith("# Paper reproduction (tiny)\n") and text.endswith("\n")
    assert markdown_table(_runs()) in text
    assert "Readings of the paper (docs/formalization.md, Readings): literal, probe=step." in text
    assert "over the last\n7 steps" in text and "Total wall time: 12.3 s." in text
    assert text.rstrip().endswith("- MPC (T = 10): casadi has no IPOPT")


def test_a_figure_per_scenario_with_a_panel_per_run():
    s = reference.Scenario("pair", reference.Params(max_steps=5),
                           (reference.Agent((0.0, 0.0, 0.0), (1.0, 0.0)), reference.Agent((0.0, 0.5, 0.0), (1.0, 0.5))),
                           (reference.Box((0.3, 1.0), (0.6, 1.2)), reference.Circle((2.0, 2.0), 0.1)))
    trace = reference.simulate(s, reference.make_controller("nominal", s), steps=3)
    runs = _runs()
    runs[0] = RunResult(**{**runs[0].__dict__, "trace": trace, "steps": 3})
    png = paper_figure_png(s, runs, dpi=40)
    assert png[:8] == PNG
    assert paper_figure_png(s, runs[:1], dpi=40)[:8] == PNG and np.isfinite(trace.poses).all()
