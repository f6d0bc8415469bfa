"""Campaigns: the budget over families x engines, counts that add up,
per-run checkpoints, a deterministic SIGKILL and exact resumption, the time
limit, Dask, and the ``search`` / ``replay`` commands."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

import pytest

from falsify.controllers import ControllerSpec
from falsify.search.campaign import CampaignConfig, run_campaign
from falsify.search.campaign_summary import Status
from falsify.search.checkpoint import LOG_SCHEMA, RunLog, log_path
from falsify.search.counterexample import Counterexample, Label
from falsify.search.shard import StopRequested, run_shard

ROOT = Path(__file__).resolve().parents[3]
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


def _counts(summary: dict) -> dict:
    keys = ("scenarios_generated", "shrink_runs", "confirmation_runs", "runs", "violating_scenarios", "shards")
    return {k: summary[k] for k in (*keys, "cells")}


# -- the plan -----------------------------------------------------------------------


def test_shard_plan_is_deterministic_and_covers_the_budget() -> None:
    a, b = _config().shards(), _config().shards()
    assert a == b
    assert sum(s.examples for s in a) == 12
    assert {(s.family, s.engine) for s in a} == {(f, e) for f in ("head-on", "facing-obstacle")
                                                for e in ("hypothesis", "optimizer")}
    assert _config(seed=8).shards() != a


def test_optimizer_shards_hold_enough_scenarios_to_climb_whatever_the_shard_size() -> None:
    from falsify.search.campaign_config import OPTIMIZER_MIN_SHARD

    shards = _config(budget=4 * 100, shard_size=10).shards()  # 100 scenarios per cell
    sizes = {(s.family, s.engine): [] for s in shards}
    for shard in shards:
        sizes[(shard.family, shard.engine)].append(shard.examples)
    for (family, engine), cell in sizes.items():
        expected = [10] * 10 if engine == "hypothesis" else [OPTIMIZER_MIN_SHARD] * 2 + [100 - 2 * OPTIMIZER_MIN_SHARD]
        assert cell == expected, (family, engine)
    assert _config(budget=4 * 100, shard_size=60).shards()[-1].examples == 40  # a larger shard size is kept


def test_the_budget_is_dealt_round_robin_over_the_cells_families_first() -> None:
    config = _config(budget=6, shard_size=10)
    # 6 = 2 + 2 + 1 + 1 over (head-on, hyp), (facing, hyp), (head-on, opt), (facing, opt)
    assert [(c.family, c.engine, c.scenarios) for c in config.cells()] == [
        ("head-on", "hypothesis", 2), ("facing-obstacle", "hypothesis", 2),
        ("head-on", "optimizer", 1), ("facing-obstacle", "optimizer", 1)]
    assert [(s.family, s.engine, s.examples) for s in config.shards()] == [
        (c.family, c.engine, c.scenarios) for c in config.cells()]
    assert not config.unreachable()
    small = _config(budget=3)
    assert [c.name for c in small.unreachable()] == ["facing-obstacle x optimizer"]


def test_shards_of_all_cells_are_interleaved() -> None:
    # 4 cells x 4 scenarios: 2 shards of each hypothesis cell, 1 of each optimizer cell (OPTIMIZER_MIN_SHARD)
    plan = _config(budget=16, shard_size=2).shards()
    cells = [(s.family, s.engine) for s in plan]
    assert len(set(cells[:4])) == 4 and cells[4:] == [c for c in cells[:4] if c[1] == "hypothesis"]


def test_optimizer_targets_skip_bounded_properties_under_steps() -> None:
    props = ("safety.agents", "no-deadlock", "goal-reaching")
    assert _config(properties=props).optimizer_targets() == ("safety.agents",)
    assert _config(properties=props, steps=None).optimizer_targets() == props
    assert _config(properties=props, count_bounded=True).optimizer_targets() == props


# -- what a campaign says ---------------------------------------------------------------


def test_every_cell_runs_and_the_counts_add_up(tmp_path) -> None:
    summary = run_campaign(_config(budget=6, shard_size=10), tmp_path / "c")
    assert summary["status"] == Status.COMPLETE
    assert [c["status"] for c in summary["cells"]] == ["done"] * 4
    assert [c["scenarios_generated"] for c in summary["cells"]] == [2, 2, 1, 1]
    assert summary["scenarios_generated"] == 6
    assert summary["runs"] == summary["scenarios_generated"] + summary["shrink_runs"] + summary["confirmation_runs"]
    for cell in summary["cells"]:
        assert cell["runs"] == cell["scenarios_generated"] + cell["shrink_runs"] + cell["confirmation_runs"]
    # nominal is its own reference: one confirmation run per counterexample file, duplicates included
    files = summary["counterexamples"]
    assert summary["confirmation_runs"] == len(files) + sum(len(c["duplicates"]) for c in files)
    # the table counts generated scenarios only, on the two families
    assert {r["family"] for r in summary["table"]} == {"head-on", "facing-obstacle"}
    head_on = next(r for r in summary["table"] if (r["property"], r["family"]) == ("safety.agents", "head-on"))
    assert head_on["runs"] == 3 and head_on["violations"] <= 3


def test_the_report_lists_only_the_cells_that_ran(tmp_path) -> None:
    import reports

    out = tmp_path / "c"
    run_campaign(_config(budget=1, families=("head-on", "facing-obstacle")), out)
    report = reports.load_directory(out)
    assert {r.family for r in report.rows} == {"head-on"}
    assert report.fact("families").text == "head-on" and report.fact("engines").text == "hypothesis"
    note = next(n for n in report.notes if n.startswith("not run"))
    assert "facing-obstacle x hypothesis (not reachable)" in note and "head-on x optimizer" in note
    junit = (out / "junit.xml")
    reports.render_directory(out)
    assert 'name="facing-obstacle"' not in junit.read_text()


def test_no_shrink_has_no_shrink_runs_and_says_nothing_of_shrinking(tmp_path, capsys) -> None:
    from falsify.cli import main

    out = tmp_path / "c"
    code = main(["search", "--controller", "nominal", "--family", "head-on", "--properties", "safety", "--budget", "2",
                 "--steps", "60", "--engine", "hypothesis", "--no-shrink", "--workers", "1", "--out", str(out),
                 "--quiet"])
    printed = capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert code == 1 and summary["shrink_runs"] == 0
    assert "shrink" not in printed.split("counterexamples:")[0]
    assert "2 scenarios generated + " in printed and "with shrinking" not in printed


def test_nominal_controller_is_caught_and_shrunk_to_two_agents(tmp_path) -> None:
    summary = run_campaign(_config(engines=("hypothesis",), families=("head-on",), budget=6), tmp_path / "c")
    files = summary["counterexamples"]
    assert any(f["property"] == "safety.agents" for f in files)
    cex = Counterexample.load(tmp_path / "c" / next(f["file"] for f in files if f["property"] == "safety.agents"))
    assert cex.scenario.n_agents == 2
    assert cex.margin < 0
    assert cex.label is Label.CONFIRMED
    assert cex.witness["agents"] == [0, 1]


def _finished_shards_at_idle(out: Path) -> tuple[list[int], Callable[[], None]]:
    """A callback for ``on_idle`` that notes how many shards had finished when it was called."""
    seen: list[int] = []
    return seen, lambda: seen.append(len(list((out / "shards").glob("*.json"))))


def test_one_and_two_workers_find_the_same_counterexamples(tmp_path) -> None:
    idle_one, on_idle_one = _finished_shards_at_idle(tmp_path / "one")
    idle_two, on_idle_two = _finished_shards_at_idle(tmp_path / "two")
    one = run_campaign(_config(), tmp_path / "one", workers=1, on_idle=on_idle_one)
    two = run_campaign(_config(), tmp_path / "two", workers=2, on_idle=on_idle_two)
    assert _cex_set(tmp_path / "one") and _cex_set(tmp_path / "one") == _cex_set(tmp_path / "two")
    assert _counts(one) == _counts(two)
    assert two["confirmation_runs"] > 0  # confirmations ran as tasks of the pool
    # on_idle: never in-process; once with a pool, when no shard was left to start and a worker had
    # nothing to do, so at most one shard (the other worker's) was still running
    assert idle_one == []
    assert len(idle_two) == 1 and len(_config().shards()) - 1 <= idle_two[0] < len(_config().shards())


def test_restart_with_other_options_is_refused(tmp_path) -> None:
    from falsify.errors import FalsifyError

    run_campaign(_config(budget=3), tmp_path / "c")
    with pytest.raises(FalsifyError, match="different configuration"):
        run_campaign(_config(budget=6), tmp_path / "c")


# -- checkpoints, stops and resumption ----------------------------------------------------


def _stop_after(n: int):
    seen = []

    def on_run(run) -> None:
        seen.append(run)
        if len(seen) == n:
            raise StopRequested

    return on_run


def test_a_shard_stopped_at_a_run_boundary_resumes_exactly(tmp_path) -> None:
    config = _config(families=("head-on",), engines=("hypothesis",), budget=4, shard_size=4)
    shard = config.shards()[0].to_json()
    for out in (tmp_path / "whole", tmp_path / "cut"):
        (out / "shards").mkdir(parents=True, exist_ok=True)
    whole = run_shard(shard, config.to_json(), str(tmp_path / "whole"))
    assert len(whole["runs"]) > 3
    stopped = run_shard(shard, config.to_json(), str(tmp_path / "cut"), on_run=_stop_after(3))
    assert stopped["stopped"] and len(stopped["runs"]) == 3
    log = log_path(tmp_path / "cut", 0).read_text().splitlines()
    assert len(log) == 1 + 3  # the header and the three finished runs
    resumed = run_shard(shard, config.to_json(), str(tmp_path / "cut"))
    strip = lambda r: {**r, "wall_time": None}  # noqa: E731
    assert [strip(r) for r in resumed["runs"]] == [strip(r) for r in whole["runs"]]
    def drop(cexs):  # what depends on the clock: tool versions aside, the trace summary's timings
        return [{**{k: v for k, v in c.items() if k not in ("versions", "trace_files")},
                 "trace": {k: v for k, v in c["trace_files"].items() if k != "summary.json"}} for c in cexs]

    assert drop(resumed["counterexamples"]) == drop(whole["counterexamples"])


def test_max_time_stops_before_any_new_run_with_a_valid_summary(tmp_path) -> None:
    import reports

    out = tmp_path / "c"
    summary = run_campaign(_config(budget=4), out, max_time=0.0)
    assert summary["status"] == Status.STOPPED and "--max-time" in summary["stop_reason"]
    assert summary["runs"] == 0 and summary["shards"]["done"] == 0
    report = reports.load_directory(out)
    assert any("incomplete" in n and "--max-time" in n for n in report.notes)
    resumed = run_campaign(_config(budget=4), out)
    assert resumed["status"] == Status.COMPLETE
    whole = run_campaign(_config(budget=4), tmp_path / "whole")
    assert _cex_set(out) == _cex_set(tmp_path / "whole") and _counts(resumed) == _counts(whole)


def test_a_campaign_cut_between_a_shard_search_and_its_confirmations_resumes_exactly(tmp_path) -> None:
    out = tmp_path / "cut"
    run_campaign(_config(), out, max_time=0.0)  # the campaign directory, nothing run
    shard = _config().shards()[0]
    searched = run_shard(shard.to_json(), _config().to_json(), str(out), defer_confirmations=True)
    # what a kill leaves once the shard's task has returned, before any part of its confirmations
    assert searched["unconfirmed"] and not (out / "shards" / "00000.json").exists()
    assert {r["run"]["phase"] for r in RunLog(log_path(out, 0), shard.to_json()).read()} <= {"generate", "shrink"}
    progress = []
    resumed = run_campaign(_config(), out, workers=2, on_progress=progress.append)
    whole = run_campaign(_config(), tmp_path / "whole", workers=1)
    assert _cex_set(out) and _cex_set(out) == _cex_set(tmp_path / "whole")
    assert _counts(resumed) == _counts(whole) and resumed["confirmation_runs"] > 0
    assert progress[-1].confirmation_runs == whole["confirmation_runs"]


class _Clock:
    """The campaign's clock, set an hour ahead by ``jump`` (a pool's workers keep theirs)."""

    def __init__(self) -> None:
        self.ahead = 0.0

    def time(self) -> float:
        return time.time() + self.ahead

    def perf_counter(self) -> float:
        return time.perf_counter()

    def jump(self) -> None:
        self.ahead = 3600.0


def test_the_deadline_stops_a_pool_before_any_part_of_a_confirmation_starts(tmp_path, monkeypatch) -> None:
    import falsify.search.campaign as campaign

    config = _config(families=("head-on",), engines=("hypothesis",), budget=3)  # one shard
    clock = _Clock()
    monkeypatch.setattr(campaign, "time", clock)

    def on_progress(p) -> None:
        if p.scenarios_generated == config.budget:  # the search is done: its confirmations are next
            clock.jump()

    out = tmp_path / "c"
    stopped = run_campaign(config, out, workers=2, max_time=1800.0, on_progress=on_progress)
    assert stopped["status"] == Status.STOPPED and stopped["shards"]["done"] == 0
    assert stopped["scenarios_generated"] == 3 and stopped["confirmation_runs"] == 0
    assert stopped["unshrunk_violations"] > 0 and not _cex_set(out)
    logged = RunLog(log_path(out, 0), config.shards()[0].to_json()).read()
    assert logged and all(r["run"]["phase"] != "confirm" for r in logged)
    monkeypatch.undo()
    resumed = run_campaign(config, out, workers=2)
    whole = run_campaign(config, tmp_path / "whole")
    assert resumed["status"] == Status.COMPLETE and resumed["confirmation_runs"] > 0
    assert _cex_set(out) and _cex_set(out) == _cex_set(tmp_path / "whole") and _counts(resumed) == _counts(whole)


def test_progress_lines_go_to_a_non_terminal_stderr(tmp_path, capsys, monkeypatch) -> None:
    import falsify.progress
    from falsify.cli import main

    monkeypatch.setattr(falsify.progress, "LINE_INTERVAL_S", 0.0)  # every update, instead of every 10 s
    main(["search", "--controller", "nominal", "--family", "head-on", "--properties", "safety", "--budget", "3",
          "--steps", "60", "--engine", "hypothesis", "--workers", "1", "--out", str(tmp_path / "c")])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("search: ")]
    assert lines and "\r" not in "".join(lines)
    counts = list(dict.fromkeys(line.split(" scenarios")[0] for line in lines))
    assert counts == ["search: 0/3", "search: 1/3", "search: 2/3", "search: 3/3"]
    assert all("scenarios/" in line and "ETA" in line for line in lines)
    assert lines[-1].startswith("search: 3/3 scenarios (100 %)")


def test_quiet_prints_no_progress(tmp_path, capsys, monkeypatch) -> None:
    import falsify.progress
    from falsify.cli import main

    monkeypatch.setattr(falsify.progress, "LINE_INTERVAL_S", 0.0)
    main(["search", "--controller", "nominal", "--family", "head-on", "--properties", "safety", "--budget", "1",
          "--steps", "60", "--engine", "hypothesis", "--workers", "1", "--out", str(tmp_path / "c"), "--quiet"])
    assert "search: " not in capsys.readouterr().err


def _search_args(out: Path, controller: str = "tests.falsify.search.kill_switch:nominal") -> list[str]:
    return [*FALSIFY, "search", "--controller", controller, "--family", "head-on", "--family",
            "facing-obstacle", "--properties", ",".join(SAFETY), "--budget", "12", "--shard-size", "2", "--seed", "11",
            "--steps", "120", "--workers", "2", "--out", str(out), "--quiet"]


def _env(**extra: str) -> dict[str, str]:
    path = os.pathsep.join(p for p in (str(ROOT), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path, **extra}


def _wait_for_pause(fifo: Path, victim: subprocess.Popen, timeout: float = 600.0) -> None:
    """Block until the child says every worker is paused (it writes a line into ``fifo``)."""
    fd = os.open(fifo, os.O_RDWR)  # read-write: never an end of file while we wait
    try:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            ready, _, _ = select.select([fd], [], [], 1.0)
            if ready:
                assert os.read(fd, 64) == b"paused\n"
                return
            assert victim.poll() is None, "the campaign ended before the kill switch paused it"
        raise AssertionError("the kill switch did not pause the campaign")
    finally:
        os.close(fd)


def _kill_at_the_switch(args: list[str], switch: Path, kill_at: int) -> None:
    """Run ``args`` with the kill switch armed at ticket ``kill_at`` on two workers, and SIGKILL
    its process group once both are paused."""
    switch.mkdir()
    os.mkfifo(switch / "fifo")
    victim = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True,
                              cwd=ROOT, env=_env(KILL_SWITCH_DIR=str(switch), KILL_SWITCH_AT=str(kill_at),
                                                 KILL_SWITCH_WORKERS="2"))
    try:
        _wait_for_pause(switch / "fifo", victim)
    finally:
        os.killpg(victim.pid, signal.SIGKILL)
        victim.wait()


def _checkpointed_runs(out: Path) -> int:
    shards = out / "shards"
    logged = sum(len(p.read_text().splitlines()) - 1 for p in shards.glob("*.log.jsonl"))
    return logged + sum(len(json.loads(p.read_text())["runs"]) for p in shards.glob("[0-9]*.json"))


@pytest.mark.slow
def test_sigkill_mid_campaign_then_restart_gives_the_same_counterexamples(tmp_path) -> None:
    whole = subprocess.run(_search_args(tmp_path / "whole"), capture_output=True, text=True, timeout=900, cwd=ROOT,
                           env=_env())
    assert whole.returncode == 1, whole.stderr
    kill_at = 5
    _kill_at_the_switch(_search_args(tmp_path / "killed"), tmp_path / "switch", kill_at)
    shards = tmp_path / "killed" / "shards"
    # every run before the switch is checkpointed, the two in flight are lost
    assert _checkpointed_runs(tmp_path / "killed") == kill_at
    # what a writer killed mid-write leaves behind, and a torn last line, must never be read
    plan = CampaignConfig.from_json(json.loads((tmp_path / "whole" / "campaign.json").read_text())).shards()
    assert len(plan) == 6  # 4 cells x 3 scenarios: the hypothesis cells in shards of 2 and 1, the optimizers' in one
    unfinished = min(i for i in range(len(plan)) if not (shards / f"{i:05d}.json").exists())
    log = log_path(tmp_path / "killed", unfinished)
    if not log.exists():  # the kill came before its first run: a log holding its header only
        shard = json.loads((tmp_path / "whole" / "shards" / f"{unfinished:05d}.json").read_text())["shard"]
        log.write_text(json.dumps({"schema": LOG_SCHEMA, "shard": shard}) + "\n")
    with open(log, "a") as f:
        f.write('{"run": {"family": "head-on", "phase": "gen')
    bogus = json.loads((tmp_path / "whole" / "shards" / "00000.json").read_text())
    bogus["counterexamples"] = [{"schema": "bogus"}]  # would fail the resume if it were read
    planted = shards / ".00003.json.k1ll3d.tmp"
    planted.write_text(json.dumps(bogus))
    resumed = subprocess.run(_search_args(tmp_path / "killed"), capture_output=True, text=True, timeout=900,
                             cwd=ROOT, env=_env())
    assert resumed.returncode == 1, resumed.stderr
    assert not planted.exists() and not list(shards.glob("*.log.jsonl")) and not list(shards.glob(".*"))
    assert _cex_set(tmp_path / "killed") == _cex_set(tmp_path / "whole")
    summary = json.loads((tmp_path / "killed" / "summary.json").read_text())
    assert summary["shards"] == {"total": len(plan), "done": len(plan)}
    assert _counts(summary) == _counts(json.loads((tmp_path / "whole" / "summary.json").read_text()))


def _confirm_switch_args(out: Path) -> list[str]:
    """One shard of the nominal controller that finds two counterexamples, on a pool of two workers."""
    return [sys.executable, "-m", "tests.falsify.search.confirm_switch", "search", "--controller", "nominal",
            "--family", "open-field", "--properties", "safety.agents,connectivity.proximity", "--budget", "3",
            "--shard-size", "3", "--seed", "8", "--steps", "120", "--engine", "hypothesis", "--workers", "2",
            "--out", str(out), "--quiet"]


@pytest.mark.slow
def test_sigkill_between_a_shard_search_and_its_confirmations_then_restart(tmp_path) -> None:
    whole = subprocess.run(_confirm_switch_args(tmp_path / "whole"), capture_output=True, text=True, timeout=900,
                           cwd=ROOT, env=_env())
    assert whole.returncode == 1, whole.stderr
    expected = json.loads((tmp_path / "whole" / "summary.json").read_text())
    assert expected["confirmation_runs"] == len(expected["counterexamples"]) == 2
    # the two parts of the first confirmation block, one on each worker: nothing of it is in yet
    _kill_at_the_switch(_confirm_switch_args(tmp_path / "killed"), tmp_path / "switch", 0)
    shards = tmp_path / "killed" / "shards"
    assert not (shards / "00000.json").exists()
    phases = [json.loads(line)["run"]["phase"] for line in log_path(tmp_path / "killed", 0).read_text().splitlines()[1:]]
    assert len(phases) == expected["scenarios_generated"] + expected["shrink_runs"] and "confirm" not in phases
    resumed = subprocess.run(_confirm_switch_args(tmp_path / "killed"), capture_output=True, text=True, timeout=900,
                             cwd=ROOT, env=_env())
    assert resumed.returncode == 1, resumed.stderr
    assert _cex_set(tmp_path / "killed") == _cex_set(tmp_path / "whole")
    assert _counts(json.loads((tmp_path / "killed" / "summary.json").read_text())) == _counts(expected)


@pytest.mark.slow
def test_dask_local_cluster_runs_the_same_campaign(tmp_path) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        idle, on_idle = _finished_shards_at_idle(tmp_path / "dask")
        run_campaign(_config(), tmp_path / "dask", dask_address=cluster.scheduler_address, on_idle=on_idle)
    run_campaign(_config(), tmp_path / "local")
    assert _cex_set(tmp_path / "dask") == _cex_set(tmp_path / "local")
    assert idle == [0]  # the cluster's workers are elsewhere: this process is idle from the start


# -- the commands --------------------------------------------------------------------------


def test_replay_reproduces_and_writes_the_trace_and_its_report(tmp_path) -> None:
    run_campaign(_config(engines=("hypothesis",), families=("head-on",), budget=3), tmp_path / "c")
    file = next((tmp_path / "c" / "counterexamples").glob("safety.agents-*.json"))
    result = subprocess.run([*FALSIFY, "replay", str(file), "--out", str(tmp_path / "r")], capture_output=True,
                            text=True)
    assert result.returncode == 1, result.stderr
    assert "REPRODUCED" in result.stdout and "exactly" in result.stdout
    assert (tmp_path / "r" / "states.csv").exists() and (tmp_path / "r" / "report.html").exists()


def test_replay_twice_without_out_does_not_collide(tmp_path) -> None:
    run_campaign(_config(engines=("hypothesis",), families=("head-on",), budget=1), tmp_path / "c")
    file = next((tmp_path / "c" / "counterexamples").glob("safety.agents-*.json"))
    work = tmp_path / "work"
    work.mkdir()
    for _ in range(2):
        result = subprocess.run([*FALSIFY, "replay", str(file), "--no-report"], capture_output=True, text=True,
                                cwd=work)
        assert result.returncode == 1, result.stderr
    assert sorted(p.name for p in work.iterdir()) == [f"replay-{file.stem}", f"replay-{file.stem}-2"]


def test_replay_of_a_run_that_no_longer_violates_exits_0(tmp_path) -> None:
    run_campaign(_config(engines=("hypothesis",), families=("head-on",), budget=3), tmp_path / "c")
    file = next((tmp_path / "c" / "counterexamples").glob("safety.agents-*.json"))
    data = json.loads(file.read_text())
    data["steps"] = 1  # too short to collide
    fixed = tmp_path / "short.json"
    fixed.write_text(json.dumps(data))
    result = subprocess.run([*FALSIFY, "replay", str(fixed), "--out", str(tmp_path / "r"), "--no-report"],
                            capture_output=True, text=True)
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
    (["--dask", "localhost"], "--dask localhost: expected a scheduler address with a port"),
    (["--max-time", "5x"], "--max-time: expected a duration such as 30s"),
])
def test_search_bad_usage_exits_2(tmp_path, args, message) -> None:
    result = subprocess.run([*FALSIFY, "search", "--out", str(tmp_path / "o"), *args], capture_output=True, text=True)
    assert result.returncode == 2
    assert message in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "o").exists()


def test_search_properties_accept_families(tmp_path) -> None:
    from falsify.commands.search import parse_properties

    assert parse_properties("safety,connectivity.proximity") == ("safety.agents", "safety.obstacles",
                                                                 "connectivity.proximity")
