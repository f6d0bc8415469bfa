"""Readings of the paper selected where a controller is named: ControllerSpec
(JSON, label), counterexample files, trace summaries, replay, and the shared
``--reading`` / ``--readings`` options (exit 2 for unknown ones)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import reference
from falsify.cli import main
from falsify.controllers import ControllerSpec
from falsify.errors import FalsifyError
from falsify.evaluate import simulate_spec
from falsify.reading_args import parse_pairs
from falsify.search.counterexample import Counterexample

CORPUS = Path(__file__).resolve().parents[2] / "falsify" / "corpus" / "counterexamples"
TWO_AGENTS = CORPUS / "goal-reaching-259237d44b46.json"


def test_spec_json_round_trip_with_readings():
    spec = ControllerSpec("hierarchical", "osqp", readings={"heading_scope": "radius", "theta_thr": "pi/12"})
    assert spec.readings == {"heading_scope": "radius", "heading_radius": 0.5, "theta_thr": pytest.approx(0.2617993877991494)}
    data = json.loads(json.dumps(spec.to_json()))
    assert data["readings"]["heading_radius"] == 0.5
    back = ControllerSpec.from_json(data)
    assert back.readings == spec.readings and back.label == spec.label
    assert spec.label == "hierarchical[osqp] {heading_scope=radius, heading_radius=0.5, theta_thr=pi/12}"
    assert spec.with_solver("cvxpy").readings == spec.readings
    assert "readings" not in ControllerSpec("hierarchical").to_json()   # nothing selected: the old format
    assert ControllerSpec("cbfqp", readings={"neighbour_velocity": "previous", "heading_scope": "all",
                                             "theta_thr": 0.5235987755982988, "alpha_bounds": "free",
                                             "connect_radius": "rs"}).label == "cbfqp[osqp] {literal}"


@pytest.mark.parametrize("data, message", [
    ({"kind": "cbfqp", "readings": {"probe": "turned"}}, "does not concern controller 'cbfqp'"),
    ({"kind": "hierarchical", "readings": {"heading_scope": "everything"}}, "unknown value 'everything'"),
    ({"kind": "hierarchical", "readings": ["probe"]}, "readings: expected an object"),
])
def test_bad_readings_in_a_file_are_input_errors(data, message):
    with pytest.raises(FalsifyError, match=message):
        ControllerSpec.from_json(data)


def test_corpus_files_keep_their_hashes():
    for path in CORPUS.glob("*.json"):
        cex = Counterexample.load(path)
        assert cex.filename == path.name


def test_counterexample_files_keep_the_readings_and_replay_applies_them(tmp_path, capsys):
    cex = Counterexample.load(TWO_AGENTS)
    spec = ControllerSpec(cex.controller.kind, cex.controller.solver, readings={"goal_tolerance": "0.5",
                                                                                "heading_scope": "cone"})
    saved = Counterexample(property=cex.property, margin=cex.margin, witness=cex.witness, scenario=cex.scenario,
                           controller=spec, steps=cex.steps).save(tmp_path)
    assert saved.name != TWO_AGENTS.name   # the readings are part of what determines the run
    again = Counterexample.load(saved)
    assert again.controller.readings == {"goal_tolerance": 0.5, "heading_scope": "cone", "heading_cone": 1.5707963267948966}
    main(["replay", str(saved), "--out", str(tmp_path / "replay")])
    out = capsys.readouterr().out
    assert "{heading_scope=cone, heading_cone=pi/2, goal_tolerance=0.5}" in out
    summary = json.loads((tmp_path / "replay" / "summary.json").read_text())
    assert summary["reading_selection"] == again.controller.readings
    assert summary["readings"]["heading_scope"] == "cone" and summary["readings"]["goal_tolerance"] == 0.5
    scenario = json.loads((tmp_path / "replay" / "scenario.json").read_text())
    assert scenario["params"]["goal_tolerance"] == 0.5     # the trace holds the scenario as it was run


def test_trace_summaries_record_the_readings_in_force(tmp_path):
    scenario = reference.builtin_scenario("crossing")
    spec = ControllerSpec("cbfqp", readings={"alpha_bounds": "class_k", "theta_thr": 0.3})
    trace = simulate_spec(scenario, spec, steps=2)
    reference.write_trace(trace, tmp_path / "t")
    back = reference.read_trace(tmp_path / "t")
    assert back.summary["reading_selection"] == {"theta_thr": 0.3, "alpha_bounds": "class_k"}
    assert back.summary["readings"] == {"heading_scope": "radius", "heading_radius": 0.5, "theta_thr": 0.3, "alpha_bounds": "class_k",
                                        "connect_radius": "rs", "neighbour_velocity": "zero", "u_min": 0.02,
                                        "goal_tolerance": 0.05}
    assert back.scenario.params.gains == {"alpha_min": 0.0, "theta_threshold": 0.3}


def test_simulate_records_and_rejects_readings(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "crossing", "--controller", "hierarchical", "--steps", "2", "--out", str(out),
                 "--quiet", "--no-report", "--readings", "literal", "--reading", "probe=free"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["reading_selection"]["probe"] == "free" and summary["reading_selection"]["mode_end"] == "never"
    assert "readings            " in capsys.readouterr().out


@pytest.mark.parametrize("command", [
    ["simulate", "crossing", "--controller", "cbfqp", "--out", "{out}", "--steps", "1"],
    ["search", "--out", "{out}", "--budget", "1"],
    ["gate", "--solver", "daqp", "--out", "{out}"],
    ["paper", "--out", "{out}", "--quick"],
    ["bench", "--quick", "--scaling", "0"],
    ["readings", "--out", "{out}", "--list"],
])
@pytest.mark.parametrize("flag, message", [
    (["--reading", "nonsense=1"], "unknown reading 'nonsense' (known: heading_scope, heading_radius"),
    (["--reading", "heading_scope=everywhere"], "unknown value 'everywhere' (known: all, radius, cone)"),
    (["--reading", "heading_scope"], "expected NAME=VALUE"),
    (["--readings", "generous"], "unknown reading set 'generous' (known: default, literal, charitable, runner-up, former-default)"),
])
def test_unknown_readings_are_exit_2_with_the_known_ones(tmp_path, capsys, command, flag, message):
    args = [a.replace("{out}", str(tmp_path / "o")) for a in command]
    assert main(args + flag) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_parse_pairs():
    assert parse_pairs(["a=1", " b = pi/2 "]) == {"a": "1", "b": "pi/2"}
    with pytest.raises(FalsifyError, match="given twice"):
        parse_pairs(["a=1", "a=2"])
