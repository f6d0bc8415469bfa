"""The ``falsify scenarios`` and ``falsify simulate`` commands, through the
console script as a user runs them (exit codes, messages, files)."""

from __future__ import annotations

import json
import subprocess
import sys

import pandas as pd
import pytest

import reference

FALSIFY = [sys.executable, "-m", "falsify"]


def run(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([*FALSIFY, *args], capture_output=True, text=True, cwd=cwd, timeout=600)


def test_scenarios_lists_builtins_and_show_prints_loadable_json(tmp_path) -> None:
    listing = run("scenarios")
    assert listing.returncode == 0
    for name in reference.builtin_names():
        assert name in listing.stdout
    shown = run("scenarios", "--show", "narrow")
    assert shown.returncode == 0
    (tmp_path / "n.json").write_text(shown.stdout)
    assert reference.load_scenario(tmp_path / "n.json").n_agents == 24


def test_nominal_on_apartment_writes_the_trace_and_reports_a_safety_violation(tmp_path) -> None:
    out = tmp_path / "apt"
    result = run("simulate", "apartment", "--controller", "nominal", "--out", str(out))
    assert result.returncode == 1, result.stderr
    assert "safety.obstacles" in result.stdout
    frame = pd.read_csv(out / "states.csv")
    assert list(frame.columns[:10]) == list(reference.STATE_COLUMNS)
    summary = json.loads((out / "summary.json").read_text())
    for key in ("scenario", "controller", "solver", "steps", "agents", "agents_at_goal", "min_agent_distance",
                "min_obstacle_distance", "min_lambda2", "ms_per_agent_step"):
        assert key in summary
    assert summary["controller"] == "nominal" and summary["agents"] == 5
    assert summary["min_obstacle_distance"] < reference.builtin_scenario("apartment").params.safety_distance
    trace = reference.read_trace(out)
    assert trace.n_steps == summary["steps"]


def test_refuses_to_overwrite_without_force(tmp_path) -> None:
    out = tmp_path / "t"
    assert run("simulate", "apartment", "--controller", "nominal", "--out", str(out), "--steps", "3").returncode != 2
    before = (out / "states.csv").read_text()
    again = run("simulate", "apartment", "--controller", "nominal", "--out", str(out), "--steps", "5")
    assert again.returncode == 2
    assert "already holds a trace; pass --force" in again.stderr
    assert (out / "states.csv").read_text() == before
    forced = run("simulate", "apartment", "--controller", "nominal", "--out", str(out), "--steps", "5", "--force")
    assert forced.returncode != 2
    assert json.loads((out / "summary.json").read_text())["steps"] == 5


@pytest.mark.parametrize("content,message", [
    ("{", "not JSON"),
    ('{"schema": "scenario/1", "name": "x", "agents": [{"start": [0, 0], "goal": [1, 1]}]}', "agents[0].start: expected [x, y, theta]"),
    ('{"schema": "scenario/1", "name": "x", "agents": [{"start": [0, 0, 0], "goal": [1, 1]},'
     ' {"start": [0.05, 0, 0], "goal": [2, 2]}]}', "agents[1].start: 0.05 m from agents[0]"),
])
def test_bad_scenario_file_exit_2_one_message_no_traceback_no_output(tmp_path, content, message) -> None:
    file = tmp_path / "bad.json"
    file.write_text(content)
    out = tmp_path / "out"
    result = run("simulate", str(file), "--controller", "nominal", "--out", str(out))
    assert result.returncode == 2
    assert message in result.stderr and str(file) in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]


@pytest.mark.parametrize("args,message", [
    (["simulate", "nowhere", "--controller", "nominal", "--out", "x"], "neither a built-in scenario"),
    (["simulate", "apartment", "--controller", "teleport", "--out", "x"], "unknown controller 'teleport'"),
    (["simulate", "apartment", "--controller", "nominal", "--out", "x", "--steps", "0"], "--steps: expected a positive integer"),
    (["simulate", "apartment", "--controller", "nominal", "--solver", "osqp", "--out", "x"], "solves no QP"),
    (["scenarios", "--show", "flat"], "unknown built-in scenario 'flat'"),
])
def test_bad_usage_exit_2(tmp_path, args, message) -> None:
    result = run(*args, cwd=tmp_path)
    assert result.returncode == 2
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "x").exists()


def test_help_lists_every_command() -> None:
    result = run("--help")
    assert result.returncode == 0
    for command in ("scenarios", "simulate"):
        assert command in result.stdout
    sim = run("simulate", "--help")
    assert "--controller" in sim.stdout and "--force" in sim.stdout
