"""Counterexample files as regression tests (``falsify.search.regression``), and the
runnable example of docs/api.md."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from falsify.errors import FalsifyError
from falsify.search.regression import Expect, counterexample_files, regression_test, replay

ROOT = Path(__file__).resolve().parents[3]
EXAMPLE = ROOT / "examples" / "pytest_suite"
COLLISION = EXAMPLE / "counterexamples" / "safety.agents-81ec836a0c7c.json"


def test_a_replay_with_the_recorded_controller_reproduces_the_recorded_margin() -> None:
    outcome = replay(COLLISION)
    recorded = json.loads(COLLISION.read_text())
    assert outcome.controller.kind == recorded["controller"]["kind"] == "nominal"
    assert outcome.violated and outcome.error is None
    assert outcome.margin == recorded["margin"]  # the run is deterministic


def test_a_replay_with_another_controller_judges_that_controller() -> None:
    outcome = replay(COLLISION, "cbfqp")
    assert not outcome.violated
    assert outcome.margin > 0  # m: the pair keeps more than 2 d_m
    assert "safety.agents on 'head-on' (2 agents, 80 steps) with cbfqp[osqp]: holds" in outcome.describe()


def test_the_test_function_fails_when_the_expectation_does_not_hold() -> None:
    fixed = regression_test(COLLISION)  # the recorded nominal controller still collides
    assert fixed.__name__ == "test_safety_agents_81ec836a0c7c"
    with pytest.raises(AssertionError, match="expected the property to be holds: safety.agents .* violated"):
        fixed()
    regression_test(COLLISION, expect="violated")()
    regression_test(COLLISION, controller="cbfqp", expect=Expect.HOLDS)()


def test_bad_arguments_are_named() -> None:
    with pytest.raises(ValueError):
        regression_test(COLLISION, expect="fixed")
    with pytest.raises(FalsifyError, match="unknown controller 'nope'"):
        replay(COLLISION, "nope")
    with pytest.raises(FalsifyError, match="cannot read"):
        replay(COLLISION.with_name("missing.json"))


def test_counterexample_files_lists_a_directory(tmp_path) -> None:
    assert counterexample_files(COLLISION.parent) == [COLLISION]
    with pytest.raises(FalsifyError, match="no counterexample files"):
        counterexample_files(tmp_path)


def test_the_api_example_suite_passes(tmp_path) -> None:
    suite = tmp_path / "suite"
    shutil.copytree(EXAMPLE, suite)  # it writes a hypothesis database where it runs
    result = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"], cwd=suite,
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:]
    assert "5 passed" in result.stdout
