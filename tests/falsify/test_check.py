"""``falsify check`` and the property gate of ``falsify simulate``: exit codes 0 / 1 / 2."""

import json
import math

import numpy as np
import pytest

import reference
from falsify.cli import main
from tests.properties.builders import scenario, still, trace


def _write(tr, path):
    reference.write_trace(tr, path)
    return path


@pytest.fixture()
def safe_dir(tmp_path):
    s = scenario([(0, 0, 0), (0.5, 0, 0)], goals=[(0, 0), (0.5, 0)])
    return _write(trace(s, still(3, 2)), tmp_path / "safe")


@pytest.fixture()
def crossing_dir(tmp_path):
    # agents pass through each other between samples (every sample is safe)
    s = scenario([(-0.3, 0.0, 0.0), (0.3, 0.0, math.pi)], goals=[(5, 0), (-5, 0)], v_max=50.0)
    return _write(trace(s, np.array([[[6.0, 0.0], [6.0, 0.0]]])), tmp_path / "crossing")


def _summary(path):
    return json.loads((path / "summary.json").read_text())


def test_exit_0_when_nothing_is_violated(safe_dir, capsys):
    assert main(["check", str(safe_dir), "--out", str(safe_dir)]) == 0
    out = capsys.readouterr().out
    assert "safety.agents" in out and "HOLDS" in out and "NOT APPLICABLE" in out
    props = _summary(safe_dir)["properties"]
    assert props["safety.agents"]["verdict"] == "holds" and props["safety.agents"]["margin"] == pytest.approx(0.3)
    assert props["no-deadlock"]["verdict"] == "not_applicable" and props["no-deadlock"]["margin"] is None
    assert _summary(safe_dir)["violations"] == []


def test_exit_1_with_the_between_samples_witness_recorded(crossing_dir, capsys):
    assert main(["check", str(crossing_dir), "--out", str(crossing_dir)]) == 1
    out = capsys.readouterr().out
    assert "VIOLATED" in out and "between samples" in out
    s = _summary(crossing_dir)
    entry = s["properties"]["safety.agents"]
    assert entry["verdict"] == "violated" and entry["margin"] == pytest.approx(-0.2)
    assert entry["step"] == 0 and entry["agents"] == [0, 1] and entry["semantics"] == "between_samples"
    assert any(v.startswith("safety.agents:") for v in s["violations"])


def test_selected_properties_merge_into_the_summary(crossing_dir):
    here = ["--out", str(crossing_dir), "--no-report"]
    assert main(["check", str(crossing_dir), *here]) == 1
    # goal-reaching is violated, but outside the default --fail-on (safety, connectivity)
    assert main(["check", str(crossing_dir), "--properties", "goal-reaching,input-bounds", *here]) == 0
    s = _summary(crossing_dir)
    assert s["properties"]["safety.agents"]["verdict"] == "violated"  # kept from the first run
    assert s["properties"]["goal-reaching"]["verdict"] == "violated"
    assert main(["check", str(crossing_dir), "--properties", "input-bounds,connectivity", *here]) == 0
    assert main(["check", str(crossing_dir), "--properties", "safety", "--option", "between_samples=false", *here]) == 0
    assert _summary(crossing_dir)["properties"]["safety.agents"]["verdict"] == "holds"


def test_without_out_nothing_is_written_into_the_trace_directory(crossing_dir):
    before = {p.name: p.read_bytes() for p in crossing_dir.iterdir()}
    assert main(["check", str(crossing_dir)]) == 1
    assert {p.name: p.read_bytes() for p in crossing_dir.iterdir()} == before


def test_out_writes_a_copy_with_the_verdicts_and_the_report(crossing_dir, tmp_path, capsys):
    before = {p.name: p.read_bytes() for p in crossing_dir.iterdir()}
    out = tmp_path / "checked"
    assert main(["check", str(crossing_dir), "--out", str(out)]) == 1
    assert {p.name: p.read_bytes() for p in crossing_dir.iterdir()} == before
    assert (out / "states.csv").read_bytes() == before["states.csv"]
    assert _summary(out)["properties"]["safety.agents"]["verdict"] == "violated"
    assert (out / "report.html").is_file()
    assert main(["check", str(crossing_dir), "--out", str(out)]) == 2  # not twice into the same copy
    assert "pass --force" in capsys.readouterr().err
    assert main(["check", str(crossing_dir), "--out", str(out), "--force"]) == 1


def test_fail_on_decides_the_exit_code(crossing_dir):
    assert main(["check", str(crossing_dir), "--fail-on", "input-bounds"]) == 0
    assert main(["check", str(crossing_dir), "--fail-on", "safety.agents"]) == 1
    assert main(["check", str(crossing_dir), "--fail-on", "nope"]) == 2


def test_goal_reaching_of_a_cut_short_trace_is_a_bounded_horizon(crossing_dir, capsys):
    # one step of a scenario whose max_steps is larger, away from the goals
    assert main(["check", str(crossing_dir), "--properties", "goal-reaching", "--fail-on", "all"]) == 0
    assert "bounded horizon" in capsys.readouterr().out
    assert main(["check", str(crossing_dir), "--properties", "goal-reaching", "--fail-on", "all",
                 "--count-bounded"]) == 1


@pytest.mark.parametrize("argv, needle", [
    (["--properties", "safety.agent"], "unknown property 'safety.agent'"),
    (["--option", "deadlock_window=-3"], "deadlock_window"),
    (["--option", "nonsense=1"], "unknown option 'nonsense'"),
    (["--solver", "no-such-solver"], "unknown solver 'no-such-solver'"),
])
def test_exit_2_for_bad_usage(safe_dir, capsys, argv, needle):
    assert main(["check", str(safe_dir), *argv]) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_exit_2_for_an_unreadable_trace(tmp_path, safe_dir, capsys):
    assert main(["check", str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err
    (safe_dir / "states.csv").write_text("step,t,agent,x\n0,0,0,1\n")
    assert main(["check", str(safe_dir)]) == 2
    err = capsys.readouterr().err
    assert "missing column(s)" in err and "Traceback" not in err


# -- simulate's gate ---------------------------------------------------------------


def _scenario_file(tmp_path, agents, name):
    data = {"schema": "scenario/1", "name": name, "params": {"max_steps": 200}, "agents": agents, "obstacles": []}
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(data))
    return path


def test_simulate_exits_1_when_safety_is_violated(tmp_path, capsys):
    f = _scenario_file(tmp_path, [{"start": [0, 0, 0], "goal": [1.6, 0]},
                                  {"start": [1.6, 0.1, math.pi], "goal": [0, 0.1]}], "collide")
    assert main(["simulate", str(f), "--controller", "nominal", "--out", str(tmp_path / "c"), "--quiet"]) == 1
    out = capsys.readouterr().out
    assert "run fails: safety.agents" in out
    s = _summary(tmp_path / "c")
    assert s["properties"]["safety.agents"]["verdict"] == "violated" and "safety.agents" in s["gate"]


def test_simulate_gate_is_selectable(tmp_path, capsys):
    f = _scenario_file(tmp_path, [{"start": [0, 0, 0], "goal": [1, 0]}, {"start": [0, 0.5, 0], "goal": [1, 0.5]}],
                       "parallel")
    out = tmp_path / "p"
    assert main(["simulate", str(f), "--controller", "nominal", "--out", str(out), "--quiet"]) == 0
    assert _summary(out)["properties"]["goal-reaching"]["verdict"] == "holds"
    # one step cannot reach the goals: passes the default gate; a goal-reaching gate counts it only when
    # asked to, the run being cut short by --steps (a bounded horizon)
    assert main(["simulate", str(f), "--controller", "nominal", "--out", str(out), "--force", "--quiet", "--steps", "1"]) == 0
    assert main(["simulate", str(f), "--controller", "nominal", "--out", str(out), "--force", "--quiet", "--steps", "1",
                 "--fail-on", "goal-reaching"]) == 0
    assert "bounded horizon" in capsys.readouterr().out
    assert _summary(out)["bounded_horizon"] == ["goal-reaching"]
    assert main(["simulate", str(f), "--controller", "nominal", "--out", str(out), "--force", "--quiet", "--steps", "1",
                 "--fail-on", "goal-reaching", "--count-bounded"]) == 1
    assert main(["simulate", str(f), "--controller", "nominal", "--out", str(out), "--force", "--quiet",
                 "--fail-on", "nope"]) == 2
    assert "--fail-on" in capsys.readouterr().err
