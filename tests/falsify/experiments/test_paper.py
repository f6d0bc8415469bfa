"""``falsify paper``: outcome definitions, run supervision, configurations and
the files the command writes (on a tiny configuration)."""

from __future__ import annotations

import argparse
import csv
import json
import subprocess
import sys

import numpy as np
import pytest

import reference
from falsify.commands import paper as paper_command
from falsify.experiments.outcomes import Margins, Outcome, classify, margins, stalled_steps
from falsify.experiments.paper import METHODS, RESULT_COLUMNS, TABLE_I, Budget, Method, quick_config, run_one
from reports.paper_text import TABLE_COLUMNS

FALSIFY = [sys.executable, "-m", "falsify"]


def two_agents(max_steps: int = 50) -> reference.Scenario:
    return reference.Scenario(
        "pair", reference.Params(max_steps=max_steps),
        (reference.Agent((0.0, 0.0, 0.0), (1.0, 0.0)), reference.Agent((0.0, 0.5, 0.0), (1.0, 0.5))),
        (reference.Box((0.3, 1.0), (0.6, 1.2)),),
    )


def make_trace(s: reference.Scenario, positions: np.ndarray, speeds: np.ndarray) -> reference.Trace:
    """A trace with the given positions (K + 1, N, 2) and linear speeds (K, N)."""
    k1, n = positions.shape[:2]
    poses = np.concatenate((positions, np.zeros((k1, n, 1))), axis=2)
    controls = np.stack((speeds, np.zeros_like(speeds)), axis=-1)
    return reference.Trace(scenario=s, t=np.arange(k1) * s.params.dt, poses=poses, controls=controls,
                           goals=np.repeat(s.goals[None], k1, axis=0))


def line(s: reference.Scenario, k: int, end: np.ndarray) -> np.ndarray:
    a = s.starts[:, :2]
    return a[None] + np.linspace(0, 1, k + 1)[:, None, None] * (end - a)[None]


# -- outcomes -------------------------------------------------------------------


def test_outcomes_follow_their_definitions_and_precedence() -> None:
    s = two_agents()
    window = 10
    done = make_trace(s, line(s, 20, s.goals), np.full((20, 2), 0.3))
    assert classify(done, margins(done), window=window, capped=False) is Outcome.COMPLETED
    stuck_pos = np.concatenate((line(s, 10, s.starts[:, :2] + 0.2), np.repeat((s.starts[:, :2] + 0.2)[None], 20, 0)))
    speeds = np.concatenate((np.full((10, 2), 0.3), np.zeros((20, 2))))
    stuck = make_trace(s, stuck_pos, speeds)
    assert stalled_steps(stuck) == 20
    assert classify(stuck, margins(stuck), window=window, capped=False) is Outcome.DEADLOCKED
    assert classify(stuck, margins(stuck), window=25, capped=True) is Outcome.CAPPED
    assert classify(stuck, margins(stuck), window=25, capped=False) is Outcome.TIMED_OUT
    crash = make_trace(s, line(s, 20, np.array([[1.0, 0.2], [1.0, 0.25]])), np.full((20, 2), 0.3))
    m = margins(crash)
    assert m.agents == pytest.approx(0.05 - 0.2)
    assert classify(crash, m, window=window, capped=False) is Outcome.COLLIDED
    wall = make_trace(s, line(s, 20, np.array([[1.0, 0.0], [0.45, 1.05]])), np.full((20, 2), 0.3))
    assert margins(wall).obstacles == pytest.approx(-0.1)
    assert classify(wall, margins(wall), window=window, capped=False) is Outcome.COLLIDED
    apart = make_trace(s, line(s, 20, np.array([[1.0, -1.0], [1.0, 1.0]])), np.full((20, 2), 0.3))
    found = margins(apart)
    assert found.connectivity == pytest.approx(1.7 - 2.0)
    assert classify(apart, found, window=window, capped=False) is Outcome.DISCONNECTED
    assert classify(apart, Margins(None, None, None), window=window, capped=False) is Outcome.TIMED_OUT
    # sliding along a barrier 1e-10 m inside it (QP solver accuracy) is not a collision; 1e-8 m is
    assert classify(apart, Margins(-1e-10, -1e-10, None), window=window, capped=False) is Outcome.TIMED_OUT
    assert classify(apart, Margins(-1e-8, None, None), window=window, capped=False) is Outcome.COLLIDED


# -- supervision of one run --------------------------------------------------------


class _Still:
    """A controller that never moves."""

    def __init__(self, scenario, **_options):
        self.n = scenario.n_agents

    def step(self, state):
        return reference.Decision(controls=np.zeros((self.n, 2)))


class _Raises:
    def __init__(self, scenario, **_options):
        pass

    def step(self, state):
        raise RuntimeError("boom")


@pytest.fixture
def test_controllers():
    with reference.registered_controller("test-still", _Still, uses_solver=False), \
            reference.registered_controller("test-raises", _Raises, uses_solver=False):
        yield


def test_a_stalled_run_is_stopped_after_the_window_and_reported_deadlocked(test_controllers) -> None:
    s = two_agents(max_steps=500)
    r = run_one(s, Method("still", "Still", "test-still"), Budget(), window=12)
    assert r.outcome is Outcome.DEADLOCKED and r.stop_reason == "deadlock"
    assert r.steps == 12 and r.trace.n_steps == 12 and r.trace.poses.shape[0] == 13
    assert r.trace.summary["steps"] == 12 and np.allclose(r.trace.goals[-1], s.goals)
    assert r.cpu_s_per_agent_step is not None and r.completion_time is None


def test_step_cap_unavailable_and_raising_controllers_are_reported_not_raised(test_controllers) -> None:
    s = two_agents(max_steps=500)
    capped = run_one(s, Method("still", "Still", "test-still"), Budget(steps=5), window=12)
    assert capped.outcome is Outcome.CAPPED and capped.stop_reason == "step cap" and capped.step_cap == 5
    missing = run_one(s, Method("x", "X", "no-such-controller"), Budget(), window=12)
    assert missing.outcome is Outcome.UNAVAILABLE and "no-such-controller" in missing.note
    no_solver = run_one(s, Method("y", "Y", "test-still", "no-such-solver"), Budget(), window=12)
    assert no_solver.outcome is Outcome.UNAVAILABLE and "no-such-solver" in no_solver.note
    raised = run_one(s, Method("z", "Z", "test-raises"), Budget(), window=12)
    assert raised.outcome is Outcome.ERROR and raised.note.startswith("RuntimeError: boom (at test_paper.py:")


def test_mpc_completes_the_pair_scenario_with_its_time_to_completion() -> None:
    s = two_agents(max_steps=100)
    r = run_one(s, Method("mpc10", "MPC (T = 10)", "mpc", None, {"horizon": 10}), Budget(), window=20)
    assert r.outcome is Outcome.COMPLETED
    assert r.completion_time == pytest.approx(r.steps * s.params.dt)
    assert r.margin_agents >= 0 and r.margin_obstacles >= 0 and r.margin_connectivity >= 0
    assert r.solver_failures == 0


# -- configurations ------------------------------------------------------------------


def test_quick_config_has_all_four_methods_on_apartment_and_crossing_and_bounded_caps() -> None:
    config = quick_config()
    for scenario in ("apartment", "crossing"):
        assert all(config.budget(scenario, m.key) is not None for m in METHODS)
    assert config.budget("narrow", "mpc20") is None and config.budget("narrow", "mpc10") is None
    runs = [config.budget(s, m) for s in config.scenarios for m in config.methods]
    walls = [b.wall for b in runs if b is not None]
    assert all(w is not None for w in walls) and sum(walls) < 9 * 60
    assert set(TABLE_I) == {(s, m.key) for s in reference.PAPER_SCENARIOS for m in METHODS}


def _args(**changes) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    paper_command.add_arguments(parser)
    args = parser.parse_args([])
    for k, v in changes.items():
        setattr(args, k, v)
    return args


def test_build_config_restricts_and_recaps_and_rejects_unknown_names() -> None:
    config = paper_command.build_config(_args(quick=True, scenarios="narrow", methods="mpc10,cbfqp", mpc_steps=7))
    assert config.budget("narrow", "mpc10").steps == 7  # asked for explicitly: run despite --quick
    assert config.budget("narrow", "cbfqp").steps == 600
    quick = paper_command.build_config(_args(quick=True, scenarios="narrow"))
    assert quick.budget("narrow", "mpc20") is None
    from falsify.errors import UsageError

    with pytest.raises(UsageError, match="unknown name 'bogus'"):
        paper_command.build_config(_args(methods="mpc10,bogus"))
    with pytest.raises(UsageError, match="--steps"):
        paper_command.build_config(_args(steps=0))


def test_full_config_runs_the_papers_three_scenarios_and_variants_on_request() -> None:
    assert paper_command.build_config(_args()).scenarios == ("apartment", "crossing", "narrow")
    variant = paper_command.build_config(_args(scenarios="apartment-sealed", methods="cbfqp"))
    assert variant.scenarios == ("apartment-sealed",) and variant.budget("apartment-sealed", "cbfqp") is not None


# -- the command -----------------------------------------------------------------------


def test_paper_command_on_a_tiny_configuration_writes_table_json_csv_and_figure(tmp_path, capsys) -> None:
    from falsify.cli import main

    out = tmp_path / "paper"
    code = main(["paper", "--scenarios", "apartment", "--methods", "proposed,mpc10", "--steps", "4", "--out", str(out),
                 "--quiet"])
    printed = capsys.readouterr()
    assert code == 0, printed.out + printed.err
    assert "| " + " | ".join(TABLE_COLUMNS) + " |" in printed.out
    md = (out / "paper.md").read_text()
    assert "| " + " | ".join(TABLE_COLUMNS) + " |" in md
    with open(out / "paper.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0]) == list(RESULT_COLUMNS)
    assert [r["method"] for r in rows] == ["proposed", "mpc10"]
    mpc = rows[1]
    assert mpc["outcome"] == "capped" and mpc["steps"] == "4" and mpc["paper_s_per_agent_step"] == "0.1"
    assert rows[0]["outcome"] in {o.value for o in Outcome}
    document = json.loads((out / "paper.json").read_text())
    assert document["schema"] == "paper-results/1" and len(document["runs"]) == 2
    assert (out / "paper_apartment.png").stat().st_size > 10_000
    assert main(["paper", "--scenarios", "apartment", "--out", str(out), "--quiet"]) == 2
    assert "--force" in capsys.readouterr().err


@pytest.mark.slow
def test_paper_console_script_exit_codes(tmp_path) -> None:
    out = tmp_path / "paper"
    ok = subprocess.run([*FALSIFY, "paper", "--scenarios", "crossing", "--methods", "mpc20", "--steps", "2",
                         "--no-figures", "--out", str(out), "--quiet"], capture_output=True, text=True, timeout=600)
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert not list(out.glob("*.png")) and (out / "paper.csv").exists()
    bad = subprocess.run([*FALSIFY, "paper", "--methods", "mpc30", "--out", str(tmp_path / "x")],
                         capture_output=True, text=True, timeout=600)
    assert bad.returncode == 2 and "unknown name 'mpc30'" in bad.stderr
