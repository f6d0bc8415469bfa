"""Confirmations as pool tasks: a shard that defers them, its parts settled
in any order, gives the result of a shard that confirms them itself, with
the confirmations checkpointed once and never redone."""

from __future__ import annotations

import time

import pytest

from falsify.controllers import ControllerSpec
from falsify.search.campaign_config import CampaignConfig
from falsify.search.checkpoint import RunLog, log_path
from falsify.search.confirmations import AwaitingShard, PartTask, run_part
from falsify.search.counterexample import CONFIRM_PARTS, ConfirmPart
from falsify.search.shard import UNCONFIRMED, run_shard

# one shard of the nominal controller that finds two counterexamples (safety.agents, connectivity.proximity)
CONFIG = CampaignConfig(families=("open-field",), controller=ControllerSpec("nominal"),
                        properties=("safety.agents", "connectivity.proximity"), budget=3, seed=8, shard_size=3,
                        steps=120, engines=("hypothesis",))
SHARD = CONFIG.shards()[0]


def _run(out, **options) -> dict:
    (out / "shards").mkdir(parents=True, exist_ok=True)
    return run_shard(SHARD.to_json(), CONFIG.to_json(), str(out), **options)


def _steady(result: dict) -> dict:
    """A result without what depends on the clock (wall times, tool versions, the trace summary's timings)."""
    def cex(c):
        return {**{k: v for k, v in c.items() if k not in ("versions", "trace_files")},
                "trace": {k: v for k, v in (c["trace_files"] or {}).items() if k != "summary.json"}}

    return {**result, "wall_time": None, "runs": [{**r, "wall_time": None} for r in result["runs"]],
            "counterexamples": [cex(c) for c in result["counterexamples"]]}


def _logged(out) -> list[dict]:
    return RunLog(log_path(out, SHARD.index), SHARD.to_json()).read(repair=False)


@pytest.fixture(scope="module")
def inline(tmp_path_factory) -> dict:
    return _run(tmp_path_factory.mktemp("inline"))


def _answers(tasks: list[PartTask]) -> list[tuple[PartTask, dict]]:
    return [(task, run_part(task.part.value, dict(task.counterexample))) for task in tasks]


def test_parts_settled_in_any_order_give_the_inline_result(tmp_path, inline) -> None:
    deferred = _run(tmp_path, defer_confirmations=True)
    assert deferred[UNCONFIRMED] == [0, 1] and len(deferred["counterexamples"]) == 2
    assert not any(r["phase"] == "confirm" for r in deferred["runs"])
    shard = AwaitingShard(deferred, tmp_path)
    tasks = shard.tasks()
    assert [(t.item, t.part) for t in tasks] == [(i, p) for i in (0, 1) for p in ConfirmPart]
    settled = [shard.settle(task, answer) for task, answer in reversed(_answers(tasks))]  # the last counterexample first
    assert [run is not None for run in settled] == [False, True, False, True]
    assert shard.complete and not shard.tasks()
    assert _steady(shard.result()) == _steady(inline)
    # checkpointed in the order they were settled; the result orders them as the in-process path does
    logged = [r["run"]["key"] for r in _logged(tmp_path) if r["run"]["phase"] == "confirm"]
    in_order = [r["key"] for r in inline["runs"] if r["phase"] == "confirm"]
    assert len(in_order) == 2 and logged == in_order[::-1]


def test_a_resumed_shard_does_not_redo_a_checkpointed_confirmation(tmp_path, inline) -> None:
    deferred = _run(tmp_path, defer_confirmations=True)
    shard = AwaitingShard(deferred, tmp_path)
    first = [t for t in shard.tasks() if t.item == 0]
    half = next(t for t in shard.tasks() if t.item == 1)
    for task, answer in _answers([*first, half]):
        shard.settle(task, answer)
    logged = len(_logged(tmp_path))
    # a kill now: the first confirmation is checkpointed, the second had one part of two
    resumed = _run(tmp_path, defer_confirmations=True)
    assert resumed[UNCONFIRMED] == [1] and len(_logged(tmp_path)) == logged
    again = AwaitingShard(resumed, tmp_path)
    assert [(t.item, t.part) for t in again.tasks()] == [(1, p) for p in ConfirmPart]
    for task, answer in _answers(again.tasks()):
        again.settle(task, answer)
    assert _steady(again.result()) == _steady(inline)
    assert _steady(_run(tmp_path)) == _steady(inline)  # the in-process path takes both from the log


def test_a_part_past_the_deadline_does_not_start_and_the_shard_stays_unfinished(tmp_path, monkeypatch) -> None:
    deferred = _run(tmp_path, defer_confirmations=True)
    shard = AwaitingShard(deferred, tmp_path)
    task = shard.tasks()[0]
    for part in ConfirmPart:
        monkeypatch.setitem(CONFIRM_PARTS, part, lambda cex_json: pytest.fail("a part ran after the deadline"))
    assert run_part(task.part.value, dict(task.counterexample), deadline=time.time() - 1.0) is None
    assert shard.settle(task, None) is None and not shard.complete
    stopped = shard.result()
    assert stopped["stopped"] and stopped["runs"] == deferred["runs"]
    assert not any(r["run"]["phase"] == "confirm" for r in _logged(tmp_path))
