"""Campaigns: deterministic shards, resumption after SIGKILL, Dask, and the
``search`` / ``replay`` commands."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from falsify.campaign import CampaignConfig, run_campaign
from falsify.controllers import ControllerSpec
from falsify.counterexample import Counterexample, Label

FALSIFY = [sys.executable, "-m", "falsify"]
SAFETY = ("safety.agents", "safety.obstacles")


def _config(**changes) -> CampaignConfig:
    base = dict(families=("head-on", "facing-obstacle"), controller=ControllerSpec("nominal"), properties=SAFETY,
                budget=12, seed=7, shard_size=3, steps=120)
    base.update(changes)
    return CampaignConfig(**base)


def _cex_set(out: Path) -> dict[str, dict]:
    found = {}
    for path in sorted((out / "counterexamples").glob("*.json")):
        data = json.loads(path.read_text())
        data.pop("versions")
        found[path.name] = data
    return found


def test_shard_plan_is_deterministic_and_covers_the_budget() -> None:
    a, b = _config().shards(), _config().shards()
    assert a == b
    assert sum(s.examples for s in a) == 12
    assert {s.family for s in a} == {"head-on", "facing-obstacle"}
    assert {s.engine for s in a} == {"hypothesis", "optimizer"}
    assert _config(seed=8).shards() != a


def test_nominal_controller_is_caught_and_shrunk_to_two_agents(tmp_path) -> None:
    summary = run_campaign(_config(engines=("hypothesis",), families=("head-on",), budget=6), tmp_path / "c")
    files = summary["counterexamples"]
    assert any(f["property"] == "safety.agents" for f in files)
    cex = Counterexample.load(tmp_path / "c" / next(f["file"] for f in files if f["property"] == "safety.agents"))
    assert cex.scenario.n_agents == 2
    assert cex.margin < 0
    assert cex.label is Label.CONFIRMED
    assert cex.witness["agents"] == [0, 1]


def test_one_and_two_workers_find_the_same_counterexamples(tmp_path) -> None:
    run_campaign(_config(), tmp_path / "one", workers=1)
    run_campaign(_config(), tmp_path / "two", workers=2)
    one, two = _cex_set(tmp_path / "one"), _cex_set(tmp_path / "two")
    assert one and one == two


def test_restart_with_other_options_is_refused(tmp_path) -> None:
    from falsify.errors import FalsifyError

    run_campaign(_config(budget=3), tmp_path / "c")
    with pytest.raises(FalsifyError, match="different configuration"):
        run_campaign(_config(budget=6), tmp_path / "c")


def _search_args(out: Path) -> list[str]:
    return [*FALSIFY, "search", "--controller", "nominal", "--family", "head-on", "--family", "facing-obstacle",
            "--properties", ",".join(SAFETY), "--budget", "24", "--shard-size", "2", "--seed", "11", "--steps", "120",
            "--workers", "2", "--out", str(out), "--quiet"]


@pytest.mark.slow
def test_sigkill_mid_campaign_then_restart_gives_the_same_counterexamples(tmp_path) -> None:
    whole = subprocess.run(_search_args(tmp_path / "whole"), capture_output=True, text=True, timeout=900)
    assert whole.returncode == 1, whole.stderr
    victim = subprocess.Popen(_search_args(tmp_path / "killed"), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    shards = tmp_path / "killed" / "shards"
    deadline = time.monotonic() + 600
    while time.monotonic() < deadline and len(list(shards.glob("*.json"))) < 3:
        time.sleep(0.05)
    os.killpg(victim.pid, signal.SIGKILL)
    victim.wait()
    done_before = len(list(shards.glob("*.json")))
    assert 3 <= done_before < 12, "the kill should land mid-campaign"
    assert not list(shards.glob("*.tmp")), "no partial shard file may be visible"
    resumed = subprocess.run(_search_args(tmp_path / "killed"), capture_output=True, text=True, timeout=900)
    assert resumed.returncode == 1, resumed.stderr
    assert _cex_set(tmp_path / "killed") == _cex_set(tmp_path / "whole")
    summary = json.loads((tmp_path / "killed" / "summary.json").read_text())
    assert summary["shards"] == {"total": 12, "done": 12}


@pytest.mark.slow
def test_dask_local_cluster_runs_the_same_campaign(tmp_path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        run_campaign(_config(), tmp_path / "dask", dask_address=cluster.scheduler_address)
    run_campaign(_config(), tmp_path / "local")
    assert _cex_set(tmp_path / "dask") == _cex_set(tmp_path / "local")


def test_replay_reproduces_and_writes_the_trace(tmp_path) -> None:
    run_campaign(_config(engines=("hypothesis",), families=("head-on",), budget=3), tmp_path / "c")
    file = next((tmp_path / "c" / "counterexamples").glob("safety.agents-*.json"))
    result = subprocess.run([*FALSIFY, "replay", str(file), "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert result.returncode == 1, result.stderr
    assert "REPRODUCED" in result.stdout and "exactly" in result.stdout
    assert (tmp_path / "r" / "states.csv").exists()


def test_replay_of_a_run_that_no_longer_violates_exits_0(tmp_path) -> None:
    run_campaign(_config(engines=("hypothesis",), families=("head-on",), budget=3), tmp_path / "c")
    file = next((tmp_path / "c" / "counterexamples").glob("safety.agents-*.json"))
    data = json.loads(file.read_text())
    data["steps"] = 1  # too short to collide
    fixed = tmp_path / "short.json"
    fixed.write_text(json.dumps(data))
    result = subprocess.run([*FALSIFY, "replay", str(fixed), "--out", str(tmp_path / "r")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "NOT REPRODUCED" in result.stdout


@pytest.mark.parametrize("content,message", [
    ("[]", "expected a JSON object"),
    ('{"schema": "counterexample/9"}', "schema: expected 'counterexample/1'"),
    ('{"schema": "counterexample/1", "property": "safety.agents", "margin": -1, "controller": {"kind": "nominal"}}',
     "scenario: missing"),
    ("nope", "not JSON"),
])
def test_replay_of_a_bad_file_exits_2_with_a_message(tmp_path, content, message) -> None:
    file = tmp_path / "bad.json"
    file.write_text(content)
    result = subprocess.run([*FALSIFY, "replay", str(file)], capture_output=True, text=True, cwd=tmp_path)
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr


@pytest.mark.parametrize("args,message", [
    (["--family", "maze"], "invalid choice: 'maze'"),
    (["--budget", "0"], "--budget: expected a positive integer"),
    (["--properties", "safety.everything"], "unknown property 'safety.everything'"),
    (["--controller", "teleport"], "unknown controller 'teleport'"),
    (["--controller", "nowhere_module:make"], "cannot import module 'nowhere_module'"),
])
def test_search_bad_usage_exits_2(tmp_path, args, message) -> None:
    result = subprocess.run([*FALSIFY, "search", "--out", str(tmp_path / "o"), *args], capture_output=True, text=True)
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr
