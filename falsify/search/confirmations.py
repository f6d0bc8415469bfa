"""The confirmations of a campaign's process pool, as tasks of their own.

A shard run there with ``defer_confirmations`` (``falsify.search.shard``)
returns once its search and shrinking are done, its counterexamples still
unconfirmed.  Each one's confirmation splits into its two independent
parts (:class:`~falsify.search.counterexample.ConfirmPart`: the step-wise
conformance check, the reference's closed loop), and each part is a pool
task (:func:`run_part`, :class:`PartTask`), so that both workers share the
confirmations of a shard found late instead of one of them running them
one after the other while the other waits.

:class:`AwaitingShard` keeps such a shard in the caller's process until its
parts are in.  When both parts of a counterexample are, it composes the
confirmation (:func:`~falsify.search.counterexample.with_reference`, as
the in-process path does) and appends it to the shard's log: the shard's
task has returned, so the caller is the log's only writer.  A shard resumed
after a kill replays the confirmations its log holds, like any other run,
and defers only the others; a kill between the two parts of a
counterexample loses that one's answers, which are run again.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..threads import default_one_blas_thread
from .checkpoint import RunLog, log_path
from .counterexample import CONFIRM_PARTS, ConfirmPart, Counterexample, with_reference
from .engines.result import RunPhase, RunRecord
from .shard import UNCONFIRMED, confirmation_entry, confirmation_run

__all__ = ["PartTask", "PartAnswer", "run_part", "AwaitingShard"]


@dataclass(frozen=True)
class PartTask:
    """One part of the confirmation of one counterexample of a shard.

    Attributes
    ----------
    shard : int
        The shard's index.
    item : int
        The counterexample's position in the shard's result.
    part : ConfirmPart
    counterexample : mapping
        Its JSON, unconfirmed (what :func:`run_part` takes).
    """

    shard: int
    item: int
    part: ConfirmPart
    counterexample: Mapping[str, Any]


@dataclass(frozen=True)
class PartAnswer:
    """What one part found (:data:`~falsify.search.counterexample.CONFIRM_PARTS`'s JSON) and its seconds."""

    answer: Mapping[str, Any]
    wall_time: float

    def to_json(self) -> dict[str, Any]:
        return {"answer": dict(self.answer), "wall_time": self.wall_time}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "PartAnswer":
        return cls(dict(data["answer"]), float(data["wall_time"]))


def run_part(part: str, cex_json: Mapping[str, Any], deadline: float | None = None) -> dict[str, Any] | None:
    """Run one part (a :class:`ConfirmPart` value) of the confirmation of ``cex_json``.

    A top-level function of plain data, for a process pool.  Returns a
    :class:`PartAnswer`'s JSON, or None when the deadline (``time.time()``)
    had passed: the part did not start.
    """
    default_one_blas_thread()
    if deadline is not None and time.time() >= deadline:
        return None
    began = time.perf_counter()
    answer = CONFIRM_PARTS[ConfirmPart(part)](cex_json)
    return PartAnswer(answer, time.perf_counter() - began).to_json()


def _unconfirmed(entry: Mapping[str, Any]) -> dict[str, Any]:
    """A result's counterexample entry without its trace: what the parts take."""
    return {k: v for k, v in entry.items() if k != "trace_files"}


class AwaitingShard:
    """A shard whose search is done and whose confirmations run as pool tasks (module docstring).

    Parameters
    ----------
    result : mapping
        What ``run_shard(..., defer_confirmations=True)`` returned (not stopped).
    out : Path
        The campaign directory, where the shard's log is.
    """

    def __init__(self, result: Mapping[str, Any], out: Path) -> None:
        self.index = int(result["shard"]["index"])
        self._result = {k: v for k, v in result.items() if k != UNCONFIRMED}
        self._entries = list(result["counterexamples"])
        self._left = list(result[UNCONFIRMED])
        self._answers: dict[int, dict[ConfirmPart, PartAnswer]] = {}
        self._new_runs: list[dict[str, Any]] = []
        self._log = RunLog(log_path(out, self.index), result["shard"])

    @property
    def complete(self) -> bool:
        """Whether every counterexample of the shard is confirmed."""
        return not self._left

    def tasks(self) -> list[PartTask]:
        """The parts still to run, counterexample by counterexample, the longer part (conformance) first."""
        return [PartTask(self.index, item, part, _unconfirmed(self._entries[item]))
                for item in self._left for part in ConfirmPart if part not in self._answers.get(item, {})]

    def settle(self, task: PartTask, answer: Mapping[str, Any] | None) -> RunRecord | None:
        """Take the answer of ``task`` (None: it did not start); once both parts of its
        counterexample are in, checkpoint the confirmation and return its run."""
        if answer is None or task.item not in self._left:
            return None
        parts = self._answers.setdefault(task.item, {})
        parts[task.part] = PartAnswer.from_json(answer)
        if len(parts) < len(ConfirmPart):
            return None
        entry = self._entries[task.item]
        confirmed = with_reference(Counterexample.from_json(_unconfirmed(entry), f"shard {self.index}"),
                                   parts[ConfirmPart.CONFORMANCE].answer, parts[ConfirmPart.CLOSED_LOOP].answer)
        run = confirmation_run(self._result["shard"]["family"], confirmed, sum(p.wall_time for p in parts.values()))
        self._log.append({"run": run.to_json(), **confirmation_entry(confirmed)})
        self._entries[task.item] = {**confirmed.to_json(), "trace_files": entry.get("trace_files")}
        self._new_runs.append(run.to_json())
        self._left.remove(task.item)
        return run

    def runs(self) -> list[dict[str, Any]]:
        """The shard's runs so far: its search's, then its confirmations in the order of its counterexamples
        (in whatever order they were checkpointed), as the in-process path records them."""
        runs = [*self._result["runs"], *self._new_runs]
        order = {Counterexample.from_json(_unconfirmed(e)).key: i for i, e in enumerate(self._entries)}
        confirmations = sorted((r for r in runs if r["phase"] == RunPhase.CONFIRM.value),
                               key=lambda r: order.get(r["key"], len(order)))
        return [*(r for r in runs if r["phase"] != RunPhase.CONFIRM.value), *confirmations]

    def result(self) -> dict[str, Any]:
        """The shard's result: finished once :attr:`complete`, else stopped (its log is its state)."""
        runs = self.runs()
        if not self.complete:
            return {"shard": self._result["shard"], "stopped": True, "runs": runs}
        return {**self._result, "runs": runs, "counterexamples": list(self._entries),
                "wall_time": sum(r["wall_time"] for r in runs)}
