"""``falsify readings``: the grid, the shared CBF-QP runs, the claims, and a
tiny sweep that writes its table and resumes without running anything twice."""

from __future__ import annotations

import json

import pytest

import falsify.experiments.reading_sweep as sweep_module
from falsify.cli import main
from falsify.errors import FalsifyError
import reference
from reports.reading_text import sweep_markdown
from falsify.experiments.reading_report import Row, charitable, claims, figure_of, literalness, rows, sweep_table
from falsify.experiments.reading_sweep import (SweepConfig, family_of, full_config, grid, plan, quick_config, run_sweep, sample,
                                   sweep_scenario)
from reports.reading_figure import outcome_grid_png


def test_grid_sizes():
    assert len(grid(full_config())) == 216
    assert len(grid(quick_config())) == 8
    # a dependent reading is expanded only where its requirement holds: all, cone, radius x 3 radii
    config = SweepConfig(vary=("heading_scope", "heading_radius"))
    combos = grid(config)
    assert len(combos) == 5
    assert [c for c in combos if c["heading_scope"] != "radius"] == [{"heading_scope": "all"}, {"heading_scope": "cone"}]
    assert sorted(c["heading_radius"] for c in combos if "heading_radius" in c) == [0.3, 0.5, 1.0]


def test_combinations_that_differ_only_in_planner_readings_share_their_baseline_runs():
    combos = plan(SweepConfig(vary=("heading_scope", "probe"), scenarios=("crossing",)))
    by = {(c.varied["heading_scope"], c.varied["probe"]): c for c in combos}
    base = lambda c: c.runs[("crossing", "cbfqp")].key  # noqa: E731
    hier = lambda c: c.runs[("crossing", "hierarchical")].key  # noqa: E731
    assert base(by[("all", "step")]) == base(by[("all", "free")]) != base(by[("radius", "step")])
    assert hier(by[("all", "step")]) != hier(by[("all", "free")])
    assert "probe" not in by[("all", "free")].runs[("crossing", "cbfqp")].readings


@pytest.mark.parametrize("kwargs, message", [
    ({"base_set": "generous"}, "unknown reading set 'generous'"),
    ({"scenarios": ("maze",)}, "unknown scenario 'maze'"),
    ({"vary": ("nonsense",)}, "unknown reading 'nonsense'"),
    ({"vary": ("probe",), "fixed": {"probe": "step"}}, "both varied and fixed"),
    ({"fixed": {"tie_break": "coin"}}, "unknown value 'coin'"),
])
def test_bad_configurations(kwargs, message):
    with pytest.raises(FalsifyError, match=message):
        SweepConfig(**kwargs)


def _record(outcome, connectivity=1.0):
    return {"outcome": outcome, "margin_connectivity": connectivity}


def test_claims():
    c = claims(_record("completed"), _record("deadlocked"))
    assert (c.completes, c.baseline_stalls, c.safe, c.connected, c.reproduces) == (True, True, True, True, True)
    c = claims(_record("completed"), _record("completed"))
    assert not c.baseline_stalls and c.held == 3
    c = claims(_record("collided", -0.2), _record("capped"))
    assert (c.completes, c.baseline_stalls, c.safe, c.connected) == (False, True, False, False)
    c = claims(_record("error", None), _record("error", None))
    assert c.held == 0
    c = claims(None, None)
    assert c.held == 0 and c.completes is None


def test_sample_is_seeded_and_in_grid_order():
    combos = plan(full_config())
    a, b = sample(combos, 20, 3), sample(combos, 20, 3)
    assert [c.key for c in a] == [c.key for c in b] and len(a) == 20
    index = [combos.index(c) for c in a]
    assert index == sorted(index) and len(set(index)) == 20


def test_a_tiny_sweep_writes_its_table_and_resumes(tmp_path, monkeypatch):
    config = SweepConfig(vary=("heading_scope",), values={"heading_scope": ("all", "radius")}, scenarios=("crossing",),
                         steps=3, deadlock_window=50, name="tiny")
    out = tmp_path / "s"
    done = []
    run_sweep(config, out, workers=1, on_run=lambda record, n, total: done.append((record["run"]["controller"], total)))
    assert sorted(done) == [("cbfqp", 4), ("cbfqp", 4), ("hierarchical", 4), ("hierarchical", 4)]
    assert len(list((out / "runs").glob("*.json"))) == 4
    assert len(list((out / "combinations").glob("*.json"))) == 2
    table = rows(out, config, plan(config))
    assert [r.outcomes[("crossing", "hierarchical")] for r in table] == ["capped", "capped"]
    assert all(r.claims["crossing"].held == 3 for r in table)   # safe, connected, C does not complete; H neither
    text = sweep_markdown(sweep_table(table, config))
    assert "| 0 | all | cap 0/10 / cap | 3/4 | - |" in text and "- Fig. 4 (crossing): 0 of 2" in text

    calls = []
    monkeypatch.setattr(sweep_module, "run_job", lambda job: calls.append(job) or {})
    run_sweep(config, out, workers=1)
    assert calls == []                                         # everything was on disk
    (out / "runs" / next((out / "runs").glob("*.json")).name).write_text("{broken")
    monkeypatch.undo()
    again = []
    run_sweep(config, out, workers=1, on_run=lambda record, n, total: again.append(n))
    assert again == [4]                                        # only the damaged run, once


def test_the_command_writes_the_report(tmp_path, capsys):
    out = tmp_path / "cli"
    assert main(["readings", "--out", str(out), "--vary", "alpha_bounds", "--scenarios", "crossing", "--steps", "2",
                 "--workers", "1", "--quiet"]) == 0
    text = capsys.readouterr().out
    assert "| alpha_bounds | crossing (H / C) |" in text
    data = json.loads((out / "readings.json").read_text())
    assert [r["varied"] for r in data["rows"]] == [{"alpha_bounds": "free"}, {"alpha_bounds": "class_k"}]
    assert (out / "readings.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_outcome_grid_png():
    png = outcome_grid_png(["0: a", "1: b"], ["x\nH", "x\nC"], [["completed", "deadlocked"], ["weird", "missing"]],
                           title="t")
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 1000


@pytest.mark.parametrize("name", ["disc-ahead@x", "maze@1", "disc-ahead@", "disc-ahead"])
def test_a_drawn_scenario_names_a_family_and_a_seed(name):
    with pytest.raises(FalsifyError, match=f"unknown scenario '{name}'.*FAMILY@SEED"):
        SweepConfig(scenarios=(name,))


def test_a_drawn_scenario_is_the_family_example_for_its_seed():
    from falsify.search.shard import draw_example
    from falsify.search.strategies import FAMILIES

    assert family_of("disc-ahead@12") == ("disc-ahead", 12) and family_of("narrow") is None
    assert sweep_scenario("disc-ahead@3").dumps() == draw_example(FAMILIES["disc-ahead"](), 3).dumps()
    assert sweep_scenario("disc-ahead@3").dumps() != sweep_scenario("disc-ahead@4").dumps()
    assert sweep_scenario("narrow").dumps() == reference.builtin_scenario("narrow").dumps()


def test_off_the_paper_scenarios_the_baseline_is_not_claimed():
    c = claims(_record("completed"), _record("completed"), baseline_claimed=False)
    assert c.reproduces and c.held == 3 and c.baseline_stalls is False
    c = claims(_record("deadlocked"), _record("deadlocked"), baseline_claimed=False)
    assert not c.reproduces and c.held == 2


def _row(index, varied, per, at_goal=None):
    return Row(index, varied, {}, {s: claims(_record(h), _record(b), baseline_claimed=s in reference.PAPER_SCENARIOS)
                                   for s, (h, b) in per.items()}, at_goal or {})


def test_a_family_figure_needs_every_example():
    both = _row(0, {}, {"disc-ahead@0": ("completed", "deadlocked"), "disc-ahead@1": ("completed", "completed")})
    one = _row(1, {}, {"disc-ahead@0": ("completed", "deadlocked"), "disc-ahead@1": ("deadlocked", "deadlocked")})
    assert both.reproduced == ("disc-ahead",) and both.figures == ("Fig. 2",) and both.possible == 6
    assert one.reproduced == () and one.figures == () and one.score == 5
    assert figure_of("disc-ahead@7") == "Fig. 2" and figure_of("crossing") == "Fig. 4"
    assert figure_of("narrow-wide") == "narrow-wide"


def test_the_charitable_combination():
    done, dead = ("completed", "deadlocked"), ("deadlocked", "deadlocked")
    # 0 reproduces one figure; 1 holds more claims but reproduces none; 2 and 3 tie with 0, 3 the more literal
    rows_ = [_row(0, {"probe": "step", "mode_end": "reached"}, {"crossing": done, "narrow": ("timed out", "deadlocked")}),
             _row(1, {"probe": "step", "mode_end": "reached"}, {"crossing": ("completed", "completed"),
                                                               "narrow": ("completed", "completed")}),
             _row(2, {"probe": "free", "mode_end": "reached"}, {"crossing": done, "narrow": ("timed out", "deadlocked")}),
             _row(3, {"probe": "step", "mode_end": "never"}, {"crossing": done, "narrow": ("timed out", "deadlocked")})]
    assert [r.paper_figures for r in rows_] == [1, 0, 1, 1] and [r.score for r in rows_] == [7, 6, 7, 7]
    assert [literalness(r) for r in rows_] == [1, 1, 0, 2]            # literal: probe=step, mode_end=never
    assert charitable(rows_).index == 3
    assert charitable(rows_[:3]).index == 0 and charitable(rows_[1:3]).index == 2 and charitable([]) is None
    # a combination that brings more agents to their goals wins a tie of figures and claims before literalness
    closer = _row(4, {"probe": "free", "mode_end": "reached"}, {"crossing": done, "narrow": ("timed out", "deadlocked")},
                  {"crossing": (10, 10), "narrow": (3, 24)})
    assert closer.goal_share == 13 / 34 and charitable([*rows_, closer]).index == 4
    text = sweep_markdown(sweep_table(rows_, SweepConfig(vary=("probe", "mode_end"), scenarios=("crossing", "narrow"))))
    assert "#3: probe=step, mode_end=never -- reproduces 1 of Figs. 3-5 (Fig. 4), holds 7 of 8 claims, brings 0% of the agents of the paper's scenarios to their goals, 2 of 2" in text


def test_the_sweep_runs_the_exact_solver_unless_told():
    assert full_config().solver == quick_config().solver == "exact"
    with pytest.raises(FalsifyError, match="unknown solver 'gurobi'"):
        SweepConfig(solver="gurobi")
    assert main(["readings", "--out", "unused", "--solver", "gurobi", "--list"]) == 2


def test_the_figures_are_the_papers_scenarios():
    from falsify.experiments.reading_report import FIGURES

    assert tuple(FIGURES) == reference.PAPER_SCENARIOS


def test_a_sweep_of_family_examples_names_no_charitable_combination():
    done = ("completed", "deadlocked")
    rows_ = [_row(0, {"probe": "step"}, {"disc-ahead@0": done}), _row(1, {"probe": "free"}, {"disc-ahead@0": done})]
    text = sweep_markdown(sweep_table(rows_, SweepConfig(vary=("probe",), scenarios=("disc-ahead@0",))))
    assert "## The charitable combination" not in text and "- Fig. 2 (disc-ahead, all of disc-ahead@0): 2 of 2" in text
