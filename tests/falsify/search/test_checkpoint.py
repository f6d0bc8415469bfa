"""Per-run checkpoints: records survive, a torn or foreign tail is cut off,
leftovers of interrupted atomic writes are removed."""

from __future__ import annotations

import json

from falsify.search.checkpoint import LOG_SCHEMA, RunLog, log_path, remove_leftovers, result_path

SHARD = {"index": 3, "engine": "hypothesis", "family": "head-on", "seed": 1, "examples": 2, "target": None}


def _log(tmp_path) -> RunLog:
    (tmp_path / "shards").mkdir(exist_ok=True)
    return RunLog(log_path(tmp_path, 3), SHARD)


def test_records_come_back_in_order_after_a_header(tmp_path) -> None:
    log = _log(tmp_path)
    log.append({"run": 1})
    log.append({"run": 2})
    lines = log.path.read_text().splitlines()
    assert json.loads(lines[0]) == {"schema": LOG_SCHEMA, "shard": SHARD}
    assert RunLog(log.path, SHARD).read() == [{"run": 1}, {"run": 2}]


def test_a_torn_last_line_is_not_a_record_and_is_cut_off(tmp_path) -> None:
    log = _log(tmp_path)
    log.append({"run": 1})
    good = log.path.stat().st_size
    with open(log.path, "a") as f:
        f.write('{"run": 2, "phas')  # the writer died inside write()
    assert log.read(repair=False) == [{"run": 1}] and log.path.stat().st_size > good
    assert log.read() == [{"run": 1}] and log.path.stat().st_size == good
    log.append({"run": 3})
    assert log.read() == [{"run": 1}, {"run": 3}]


def test_a_log_of_another_shard_is_discarded(tmp_path) -> None:
    log = _log(tmp_path)
    log.append({"run": 1})
    other = RunLog(log.path, {**SHARD, "seed": 2})
    assert other.read() == [] and log.path.stat().st_size == 0
    other.append({"run": 9})
    assert other.read() == [{"run": 9}]


def test_leftovers_of_interrupted_writes_are_removed(tmp_path) -> None:
    log = _log(tmp_path)
    log.append({"run": 1})
    done = result_path(tmp_path, 3)
    done.write_text("{}")  # the result was written, the kill came before the log was removed
    (tmp_path / "counterexamples" / ".x-1.abc.tmp").mkdir(parents=True)  # a trace directory being written
    leftovers = [tmp_path / "shards" / ".00001.json.abc.tmp", tmp_path / ".summary.json.q.tmp"]
    for path in leftovers:
        path.write_text("{")
    keep = log_path(tmp_path, 4)
    keep.write_text("")
    removed = remove_leftovers(tmp_path, {3})
    assert sorted(removed) == sorted([*leftovers, tmp_path / "counterexamples" / ".x-1.abc.tmp", log.path])
    assert done.exists() and keep.exists()
