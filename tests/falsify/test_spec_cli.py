"""``--spec FILE`` on check, search and gate: a requirement written by hand is checked, searched and gated."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rtamt", reason="STL requirements need rtamt (Python < 3.13)")

FALSIFY = [sys.executable, "-m", "falsify"]
# the team's mean speed never exceeds 0.05 m/s: any run that moves violates it
SLOW = "slow := always (speed <= 0.05)\n"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*FALSIFY, *map(str, args)], capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def short_trace(tmp_path_factory) -> Path:
    import reference

    where = tmp_path_factory.mktemp("spec")
    pair = reference.Scenario("pair", reference.Params(max_steps=15), (
        reference.Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0), reference.Agent((0.0, 0.6, 0.0), (2.0, 0.6), 0)))
    reference.save_scenario(pair, where / "pair.json")
    out = where / "trace"
    result = run("simulate", where / "pair.json", "--controller", "hierarchical", "--solver", "osqp",
                 "--out", out, "--quiet", "--no-report")
    assert result.returncode == 0, result.stderr
    return out


def test_check_reports_the_requirement_and_fails_on_its_violation(short_trace, tmp_path) -> None:
    spec = tmp_path / "r.stl"
    spec.write_text("# by hand\n" + SLOW + "apart := always (dmin >= 0.2)\n")
    result = run("check", short_trace, "--spec", spec, "--properties", "safety.agents", "--out", tmp_path / "c",
                 "--no-report")
    assert result.returncode == 1, result.stderr
    assert "stl.slow *" in result.stdout and "stl.apart *" in result.stdout
    verdicts = json.loads((tmp_path / "c" / "summary.json").read_text())["properties"]
    assert verdicts["stl.slow"]["verdict"] == "violated" and verdicts["stl.slow"]["margin"] < 0
    assert verdicts["stl.apart"]["verdict"] == "holds"
    # the requirement's robustness is the same quantity as safety.agents' margin plus 2 d_m - 0.2 = 0
    assert verdicts["stl.apart"]["margin"] == pytest.approx(verdicts["safety.agents"]["margin"], abs=1e-6)


@pytest.mark.parametrize("content, message", [
    ("slow := always (speed <=\n", "--spec: .*line 1: requirement 'slow': .*Syntax ERROR"),
    ("slow := always (velocity <= 1)\n", "'velocity' is no signal"),
    ("just a line\n", "line 1: expected 'name := formula'"),
])
@pytest.mark.parametrize("command", ["check", "search", "gate"])
def test_a_bad_spec_is_exit_2_with_the_parsers_message(short_trace, tmp_path, command, content, message) -> None:
    spec = tmp_path / "bad.stl"
    spec.write_text(content)
    args = {"check": ["check", short_trace], "search": ["search", "--budget", "1", "--out", tmp_path / "s"],
            "gate": ["gate", "--traces", short_trace, "--out", tmp_path / "g"]}[command]
    result = run(*args, "--spec", spec)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert __import__("re").search(message, result.stderr), result.stderr
    assert not (tmp_path / "s").exists() and not (tmp_path / "g").exists()


def test_search_hunts_the_requirement_and_its_counterexample_replays(tmp_path) -> None:
    spec = tmp_path / "r.stl"
    spec.write_text(SLOW)
    out = tmp_path / "campaign"
    result = run("search", "--family", "head-on", "--engine", "optimizer", "--optimizer", "random", "--budget", "2",
                 "--steps", "15", "--workers", "1", "--no-shrink", "--spec", spec, "--out", out, "--quiet")
    assert result.returncode == 1, result.stderr
    config = json.loads((out / "campaign.json").read_text())
    assert config["properties"] == ["stl.slow"] and config["requirements"] == [
        {"name": "slow", "formula": "always (speed <= 0.05)"}]
    (cex,) = sorted((out / "counterexamples").glob("stl.slow-*.json"))
    data = json.loads(cex.read_text())
    assert data["requirement"] == "always (speed <= 0.05)" and data["margin"] < 0
    replay = run("replay", cex, "--out", tmp_path / "replayed")
    assert replay.returncode == 1, replay.stderr  # it violates the requirement again, in a process that never saw --spec
    assert "stl.slow" in replay.stdout


def test_gate_judges_the_requirement_on_a_trace(short_trace, tmp_path) -> None:
    spec = tmp_path / "r.stl"
    spec.write_text("apart := always (dmin >= 0.2)\n" + SLOW)
    result = run("gate", "--traces", short_trace, "--spec", spec, "--out", tmp_path / "g", "--quiet")
    summary = json.loads((tmp_path / "g" / "summary.json").read_text())
    check = next(c for c in summary["checks"] if c["name"] == "properties")
    # the reference moves too: its violation of stl.slow is known, not a finding of the implementation
    assert [f["name"] for f in check["known"]] == ["stl.slow"]
    assert not any(f["name"].startswith("stl.") for f in check["findings"])
    assert result.returncode == (0 if summary["passed"] else 1)
