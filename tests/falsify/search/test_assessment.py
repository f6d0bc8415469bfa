"""What a counterexample refutes (falsify.search.assessment): sturdiness, sampling
artifacts, theorem premises, bounded horizons, and the standing they give."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import reference
from falsify.search.assessment import (Perturbation, Qualifier, Sturdiness, SturdinessLabel, horizon_check,
                                perturbed_scenarios, qualifiers_of, sampling_check, sturdiness, theorem_premises)
from falsify.cli import main
from falsify.controllers import ControllerSpec
from falsify.search.counterexample import Counterexample, Label

CORPUS = Path(__file__).resolve().parents[3] / "falsify" / "corpus" / "counterexamples"


def _two_agents_head_on(gap: float = 1.0) -> reference.Scenario:
    return reference.scenario_from_json({
        "schema": "scenario/1", "name": "head-on", "params": {"max_steps": 60},
        "agents": [{"start": [0, 0, 0], "goal": [gap + 0.5, 0], "group": 0},
                   {"start": [gap, 0, math.pi], "goal": [-0.5, 0], "group": 0}],
        "obstacles": []})


def _cex(scenario: reference.Scenario, prop: str, kind: str = "nominal", steps: int = 60, **witness) -> Counterexample:
    return Counterexample(property=prop, margin=-1.0, witness=witness, scenario=scenario,
                          controller=ControllerSpec(kind), steps=steps, label=Label.CONFIRMED)


def test_perturbations_stay_within_their_half_widths_and_are_reproducible():
    s = _two_agents_head_on()
    p = Perturbation(start=0.01, heading=math.radians(1), goal=0.02)
    a = perturbed_scenarios(s, 8, np.random.default_rng(3), p)
    b = perturbed_scenarios(s, 8, np.random.default_rng(3), p)
    assert len(a) == 8 and all(x.to_json() == y.to_json() for x, y in zip(a, b))
    for x in a:
        assert np.all(np.abs(x.starts[:, :2] - s.starts[:, :2]) <= 0.01)
        assert np.all(np.abs(x.starts[:, 2] - s.starts[:, 2]) <= math.radians(1) + 1e-15)
        assert np.all(np.abs(x.goals - s.goals) <= 0.02)
        assert not np.allclose(x.starts, s.starts)


def test_perturbations_that_break_the_preconditions_are_drawn_again():
    # agents 0.201 m apart: a +-1 cm move often puts them closer than 2 d_m = 0.2
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "tight", "params": {},
        "agents": [{"start": [0, 0, 0], "goal": [1, 0], "group": 0},
                   {"start": [0.201, 0, 0], "goal": [1, 1], "group": 0}], "obstacles": []})
    out = perturbed_scenarios(s, 10, np.random.default_rng(0))
    assert len(out) == 10
    assert all(np.linalg.norm(x.starts[0, :2] - x.starts[1, :2]) >= 0.2 for x in out)


def test_a_head_on_collision_of_the_nominal_controller_is_sturdy():
    cex = _cex(_two_agents_head_on(), "safety.agents", step=10)
    result = sturdiness(cex, trials=4, seed=1)
    assert result.trials == 4 and result.persisted == 4
    assert result.label is SturdinessLabel.STURDY and result.worst_margin < -0.1


def test_the_share_decides_the_label():
    p = Perturbation()
    assert Sturdiness(20, 10, 0.5, p, 0, -1.0).label is SturdinessLabel.STURDY
    assert Sturdiness(20, 9, 0.5, p, 0, -1.0).label is SturdinessLabel.KNIFE_EDGE
    back = Sturdiness.from_json(Sturdiness(20, 9, 0.5, p, 7, -0.25).to_json())
    assert back.persisted == 9 and back.seed == 7 and back.perturbation == p and back.share == 0.45


def test_a_collision_at_full_speed_is_not_a_sampling_artifact():
    check = sampling_check(_cex(_two_agents_head_on(), "safety.agents", step=10), factor=4)
    assert check is not None and check.violated and not check.artifact and check.margin < -0.1


def test_the_faster_sampled_run_keeps_the_readings_and_scales_every_counted_duration():
    """Regression: the dt / 10 re-run dropped the counterexample's readings
    and ran under the default set."""
    from falsify.search.assessment.sampling import _same_durations

    spec = ControllerSpec("hierarchical", "osqp", {"neighbour_velocity": "previous"},
                          readings={"heading_scope": "all", "mode_end": "reached", "leader_max_steps": 100})
    scenario, finer = _same_durations(spec, _two_agents_head_on(), 10)
    assert finer.options["leader_max_steps"] == 1000 and finer.options["trigger_window"] == 200
    assert finer.options["neighbour_velocity"] == "previous" and finer.options["heading_scope"] == "all"
    in_force = finer.prepare(scenario)
    assert in_force.readings["heading_scope"] == "all" and in_force.readings["mode_end"] == "reached"
    assert in_force.readings["leader_max_steps"] == 1000
    cbf = ControllerSpec("cbfqp", readings={"heading_scope": "all"})
    assert _same_durations(cbf, scenario, 10) == (scenario, cbf)


def test_sampling_does_not_apply_to_window_properties():
    assert sampling_check(_cex(_two_agents_head_on(), "no-deadlock")) is None


def test_a_run_cut_short_is_a_bounded_horizon():
    # one agent 2 m from its goal, 10 steps at most 0.3 m/s: 0.3 m travelled, goal missed
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "far", "params": {"v_max": 0.3},
        "agents": [{"start": [0, 0, 0], "goal": [2, 0], "group": 0}], "obstacles": []})
    check = horizon_check(_cex(s, "goal-reaching", steps=10), factor=10)
    assert check is not None and check.steps == 100 and check.bounded
    longer = horizon_check(_cex(s, "goal-reaching", steps=10), factor=2)
    assert longer is not None and not longer.bounded  # 20 steps: 0.6 m, still short


def test_continuity_at_a_box_corner_is_outside_theorem_1s_premises():
    cex = Counterexample.load(CORPUS / "continuity-2211c2331cdf.json")
    check = theorem_premises(cex)
    assert check is not None and not check.inside and "vertex" in check.reason
    turn = Counterexample.load(CORPUS / "continuity-fa0e19d2e0f9.json")  # no obstacle at all
    assert theorem_premises(turn).inside
    assert theorem_premises(_cex(_two_agents_head_on(), "safety.agents")) is None


def test_qualifiers_name_every_reason_and_none_makes_a_refutation():
    p = Perturbation()
    knife = Sturdiness(10, 2, 0.5, p, 0, -1.0)
    sturdy = Sturdiness(10, 9, 0.5, p, 0, -1.0)
    assert qualifiers_of(Label.CONFIRMED, sturdy, None, None, None, None) == ()
    assert qualifiers_of(Label.DIVERGENCE, knife, None, None, None, {"robust": False}) == (
        Qualifier.UNCONFIRMED, Qualifier.KNIFE_EDGE, Qualifier.READING_DEPENDENT)


def test_the_command_writes_the_assessment_and_exits_one_for_a_refutation(tmp_path, capsys):
    cex = _cex(_two_agents_head_on(), "safety.agents", step=10)
    path = cex.save(tmp_path)
    code = main(["assess", str(path), "--trials", "3", "--factor", "3", "--write"])
    out = capsys.readouterr().out
    assert code == 1 and "refutation" in out and "sturdy: violated in 3 of 3" in out
    data = json.loads(path.read_text())
    assert data["assessment"]["standing"] == "refutation" and data["assessment"]["sturdiness"]["persisted"] == 3
    assert Counterexample.load(path).assessment["sampling"]["violated"] is True


def test_a_bad_file_is_bad_input(tmp_path, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text("{}")
    assert main(["assess", str(bad)]) == 2
    assert "schema" in capsys.readouterr().err


def test_goals_closer_than_two_d_m_plus_room_put_a_deadlock_outside_the_premises():
    s = reference.scenario_from_json({
        "schema": "scenario/1", "name": "tight-goals", "params": {"goal_tolerance": 0.05},
        "agents": [{"start": [0, 0, 0], "goal": [0, 0], "group": 0},
                   {"start": [0.3, 0, 0], "goal": [0, 0.2], "group": 0}], "obstacles": []})
    check = theorem_premises(_cex(s, "no-deadlock"))
    assert check is not None and not check.inside and "goals-too-close" in check.reason
    roomy = reference.scenario_from_json({**s.to_json(), "agents": [
        {"start": [0, 0, 0], "goal": [0, 0], "group": 0}, {"start": [0.3, 0, 0], "goal": [0, 0.3], "group": 0}]})
    assert theorem_premises(_cex(roomy, "goal-reaching")).inside


def test_no_reading_concerns_the_nominal_controller():
    from falsify.search.assessment import readings_check

    assert readings_check(_cex(_two_agents_head_on(), "safety.agents")) is None


def test_each_reading_set_runs_once_per_distinct_selection_and_names_where_the_property_holds(monkeypatch):
    from falsify.evaluate import Evaluation
    from falsify.search.assessment import readings as module

    asked = []

    def fake(scenario, spec, *, property_ids, steps, seed):
        asked.append(dict(spec.readings))
        violated = spec.readings.get("temp_goal_set") != "disc"  # only the disc reading keeps the property
        return Evaluation(margins={"no-deadlock": -1.0 if violated else 0.5}, violated=("no-deadlock",) * violated,
                          verdicts=(), steps=1, wall_time=0.0)

    monkeypatch.setattr(module, "evaluate", fake)
    cex = _cex(_two_agents_head_on(), "no-deadlock", kind="hierarchical")
    sets = {**module.CHARITABLE_SETS, "default-again": ("default", {})}
    check = module.readings_check(cex, sets)
    assert len(asked) == 3  # default-again resolves to default's selection
    assert [o.label for o in check.outcomes] == ["default", "runner-up", "literal", "default-again"]
    assert not check.robust and check.holding_under == ("runner-up",)
    assert asked[0]["heading_scope"] == "radius" and asked[1]["temp_goal_set"] == "disc"
    assert asked[2]["neighbour_velocity"] == "previous"
    data = check.to_json()
    assert data["robust"] is False and data["outcomes"][1]["margin"] == 0.5 and data["outcomes"][2]["margin"] == -1.0
    # planner readings do not concern the CBF-QP: its runner-up is its default, run once
    asked.clear()
    cbf = module.readings_check(_cex(_two_agents_head_on(), "no-deadlock", kind="cbfqp"))
    assert len(asked) == 2 and cbf.outcomes[0].readings == cbf.outcomes[1].readings
    assert qualifiers_of(Label.CONFIRMED, None, None, None, None, data) == (Qualifier.READING_DEPENDENT,)


def test_each_outcome_is_the_run_under_its_own_selection():
    from falsify.evaluate import evaluate
    from falsify.search.assessment import readings_check
    from reference.reading_apply import select

    cex = _cex(_two_agents_head_on(), "no-deadlock", kind="cbfqp", steps=120)
    check = readings_check(cex)
    assert [o.label for o in check.outcomes] == ["default", "runner-up", "literal"]
    for outcome, (name, extra) in zip(check.outcomes, [("default", {}), ("runner-up", {}),
                                                        ("literal", {})]):
        assert outcome.readings == select(name, extra, "cbfqp")
        run = evaluate(cex.scenario, ControllerSpec("cbfqp", readings=outcome.readings), property_ids=["no-deadlock"],
                       steps=120)
        assert outcome.violated == ("no-deadlock" in run.violated) and outcome.margin == run.margins["no-deadlock"]
    assert check.robust == all(o.violated for o in check.outcomes)
