"""readings.md (reports.reading_text) from a hand-made sweep table."""

from __future__ import annotations

from types import SimpleNamespace as NS

from reports.reading_text import sweep_markdown


def _claims(completes, stalls=True, claimed=True):
    return NS(completes=completes, baseline_stalls=stalls, safe=True, connected=True, baseline_claimed=claimed)


def _row(index, varied, outcome, *, at_goal=None, figures=()):
    return NS(index=index, varied=varied, outcomes={("crossing", "hierarchical"): outcome, ("crossing", "cbfqp"): "deadlocked"},
              claims={"crossing": _claims(outcome == "completed")}, at_goal=at_goal or {}, score=3 + (outcome == "completed"),
              possible=4, figures=figures, paper_figures=len(figures), goal_share=0.7, literal_readings=1)


def test_the_table_the_figures_and_the_charitable_combination():
    best = _row(3, {"probe": "step"}, "completed", at_goal={"crossing": (10, 10)}, figures=("Fig. 4",))
    other = _row(0, {"probe": "free"}, "capped", at_goal={"crossing": (7, 10)})
    config = NS(name="tiny", vary=("probe",), base_set="default", fixed={}, steps=300, wall=0, solver="exact",
                deadlock_window=50, scenarios=("crossing",))
    view = NS(config=config, rows=(best, other), charitable=best,
              figures=(NS(group="crossing", figure="Fig. 4", scenarios=("crossing",), reproduced_by=(best,)),))
    text = sweep_markdown(view)
    lines = text.splitlines()
    assert lines[0] == "# Readings of the paper: sweep (tiny)"
    assert lines[2].startswith("2 combinations of probe on top of the `default` set; runs capped at 300 steps, QP solver `exact`")
    table = [line for line in lines if line.startswith("| ")]
    assert table == ["| # | probe | crossing (H / C) | claims | figures |", "| 3 | step | done 10/10 / dead | 4/4 | Fig. 4 |",
                     "| 0 | free | cap 7/10 / dead | 3/4 | - |"]
    assert "- Fig. 4 (crossing): 1 of 2: probe=step" in lines
    assert ("#3: probe=step -- reproduces 1 of Figs. 3-5 (Fig. 4), holds 4 of 4 claims, brings 70% of the agents of "
            "the paper's scenarios to their goals, 1 of 1 varied readings at their literal value") in text
    assert "- crossing: H completes 1, C does not 2, H safe 2, H connected 2 (of 2)" in lines
    view.charitable = None
    assert "## The charitable combination" not in sweep_markdown(view)
