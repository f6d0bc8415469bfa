"""Campaigns: a search split into deterministic shards, run in parallel on a
local process pool or a Dask cluster, checkpointed per run, resumable.

A campaign directory holds::

    campaign.json             the configuration (a restart must match it)
    shards/NNNNN.log.jsonl    the runs of a shard in progress, one per line
    shards/NNNNN.json         the result of a finished shard (atomic write)
    counterexamples/*.json    counterexample files, confirmed by the reference
    summary.json              aggregate figures, rewritten at the end

Each shard has its own seed derived from the campaign seed, so the set of
shards -- and therefore the set of counterexamples -- depends only on the
configuration, not on how many workers run them or on interruptions: a
campaign killed at any point (or stopped by ``max_time``) and restarted
with the same command replays the checkpointed runs of its unfinished
shards from their logs and runs only what is missing.  On a Dask cluster
the workers need not share this directory: there a shard is checkpointed
when it finishes.

On a local process pool of two workers or more, a shard's task ends with
its search and shrinking, and the confirmations of its counterexamples
(a third of a campaign's time) run as tasks of their own, each split into
its two independent parts, the step-wise conformance check and the
reference's closed loop (``falsify.search.confirmations``).  The parts
start ahead of the shards still waiting, and no more tasks are submitted
than there are workers, so that the pool cannot start a waiting shard
first: the confirmations of a shard that finds its counterexamples late
are shared by both workers instead of keeping one busy while the other
has nothing left to do.  This process appends each confirmation whose
parts are both in to the shard's log (the shard's task has returned: one
writer per log) and finishes the shard with its last; after the deadline
no part starts and a shard with confirmations left stays unfinished.  In
this process (one worker) and on Dask a shard confirms its counterexamples
itself, one after the other, with the same two parts: the files are the
same either way.
"""

from __future__ import annotations

import json
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from reference.atomic import write_json_atomic

from ..errors import FalsifyError
from ..threads import one_blas_thread
from .campaign_config import CONFIG_SCHEMA, ENGINES, OPTIMIZER_TARGETS, CampaignConfig, Cell, ShardSpec
from .campaign_summary import Status, aggregate, phase_counts, read_results, unfinished_runs
from .checkpoint import RunLog, log_path, remove_leftovers, result_path
from .engines.result import RunPhase, RunRecord
from .confirmations import AwaitingShard, PartTask, run_part
from .shard import UNCONFIRMED, draw_example, run_shard

__all__ = ["CampaignConfig", "Cell", "ShardSpec", "CampaignProgress", "run_shard", "run_campaign", "aggregate",
           "draw_example", "ENGINES", "OPTIMIZER_TARGETS"]

_POLL_S = 1.0


@dataclass(frozen=True)
class CampaignProgress:
    """Where a running campaign stands (all invocations together).

    Attributes
    ----------
    scenarios_planned : int
    scenarios_generated, shrink_runs, confirmation_runs : int
    violating_scenarios : int
    shards_done, shards_total : int
    """

    scenarios_planned: int
    scenarios_generated: int
    shrink_runs: int
    confirmation_runs: int
    violating_scenarios: int
    shards_done: int
    shards_total: int


class _Tally:
    """Runs per shard, turned into a :class:`CampaignProgress` for a callback."""

    def __init__(self, config: CampaignConfig, notify: Callable[[CampaignProgress], None] | None) -> None:
        self.config, self.notify = config, notify
        self.runs: dict[int, list[Mapping[str, Any]]] = {}
        self.done: set[int] = set()
        self.generated_at_start = 0

    def set(self, index: int, runs: Sequence[Mapping[str, Any]], *, done: bool = False) -> None:
        self.runs[index] = list(runs)
        if done:
            self.done.add(index)

    def add(self, index: int, run: RunRecord) -> None:
        self.runs.setdefault(index, []).append(run.to_json())
        self.report()

    def generated(self) -> int:
        return sum(r["phase"] == RunPhase.GENERATE.value for runs in self.runs.values() for r in runs)

    def report(self) -> None:
        if self.notify is None:
            return
        runs = [r for rs in self.runs.values() for r in rs]
        counts = phase_counts(runs)
        self.notify(CampaignProgress(
            self.config.budget, counts["scenarios_generated"], counts["shrink_runs"], counts["confirmation_runs"],
            sum(bool(r["violated"]) for r in runs if r["phase"] == RunPhase.GENERATE.value), len(self.done),
            len(self.config.shards())))


def _check_directory(out: Path, config: CampaignConfig) -> None:
    cfg_path = out / "campaign.json"
    if cfg_path.exists():
        try:
            existing = json.loads(cfg_path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise FalsifyError(f"{cfg_path}: unreadable ({exc}); remove it or use another --out") from None
        if isinstance(existing, dict) and existing.get("schema") != CONFIG_SCHEMA:
            raise FalsifyError(f"--out {out}: holds a campaign of another version of the suite "
                               f"({existing.get('schema')!r}, not {CONFIG_SCHEMA!r}); use another --out")
        if existing != config.to_json():
            raise FalsifyError(f"--out {out}: holds a campaign with a different configuration; "
                               "rerun with the same options to resume it, or use another --out")
    elif out.exists() and any(out.iterdir()):
        raise FalsifyError(f"--out {out}: exists and is not a campaign directory")
    (out / "shards").mkdir(parents=True, exist_ok=True)
    write_json_atomic(cfg_path, config.to_json())


def run_campaign(
    config: CampaignConfig,
    out: str | Path,
    *,
    workers: int = 1,
    dask_address: str | None = None,
    max_time: float | None = None,
    on_progress: Callable[[CampaignProgress], None] | None = None,
    on_idle: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) a campaign into ``out`` and return its summary.

    Parameters
    ----------
    workers : int
        Local worker processes (1 runs in this process); with 2 or more the
        confirmations are tasks of the pool of their own (module docstring).
    dask_address : str, optional
        A Dask scheduler address (``tcp://host:port``); overrides ``workers``.
    max_time : float, optional
        Seconds after which no new run starts; the runs in flight finish,
        everything found is written and the summary's status is ``stopped``.
    on_progress : callable(CampaignProgress), optional
        Called after each run (in this process), at least every second with
        a process pool while runs finish, and after each shard (Dask).
    on_idle : callable(), optional
        Called once, in this process, when a worker is left without a shard
        or a part of a confirmation to start (at once on Dask, whose workers
        are elsewhere; never with one worker): the moment to prepare what
        follows the campaign on a core that would otherwise wait for the
        last shards.
    """
    out = Path(out)
    _check_directory(out, config)
    plan = config.shards()
    finished = read_results(out)
    remove_leftovers(out, set(finished))
    tally = _Tally(config, on_progress)
    for index, result in finished.items():
        tally.set(index, result["runs"], done=True)
    for index, runs in unfinished_runs(out, config, finished).items():
        tally.set(index, runs)
    tally.generated_at_start = tally.generated()
    tally.report()  # where an earlier invocation left off: the origin of the progress rate
    pending = [s for s in plan if s.index not in finished]
    began = time.perf_counter()
    deadline = None if max_time is None else time.time() + max_time

    def finish(result: dict[str, Any]) -> None:
        index = result["shard"]["index"]
        if not result.get("stopped"):
            write_json_atomic(result_path(out, index), result)
            RunLog(log_path(out, index), result["shard"]).remove()
        tally.set(index, result["runs"], done=not result.get("stopped"))
        tally.report()

    config_json = config.to_json()
    try:
        if dask_address:
            _run_dask(pending, config_json, dask_address, deadline, finish, on_idle)
        elif workers <= 1:
            for shard in pending:
                if _past(deadline):
                    break
                finish(run_shard(shard.to_json(), config_json, str(out), deadline,
                                 lambda run, i=shard.index: tally.add(i, run)))
        else:
            _run_pool(pending, config_json, out, workers, deadline, finish, tally, on_idle)
    except KeyboardInterrupt:
        aggregate(out, elapsed=time.perf_counter() - began, status=Status.INTERRUPTED,
                  stop_reason="interrupted (Ctrl-C); rerun the same command to resume")
        raise
    elapsed = time.perf_counter() - began
    new = tally.generated() - tally.generated_at_start
    reason = None if max_time is None else f"--max-time {max_time:g} s reached; rerun the same command to resume"
    return aggregate(out, elapsed=elapsed, throughput=60.0 * new / elapsed if new else None,
                     status=Status.STOPPED if max_time is not None else None, stop_reason=reason)


def _poll_logs(out: Path, shards: Sequence[ShardSpec], tally: _Tally) -> None:
    for shard in shards:
        path = log_path(out, shard.index)
        if path.exists():
            tally.set(shard.index, [r["run"] for r in RunLog(path, shard.to_json()).read(repair=False)])
    tally.report()


def _past(deadline: float | None) -> bool:
    """Whether the campaign's deadline (``time.time()``, None: none) has passed."""
    return deadline is not None and time.time() >= deadline


class _PoolCampaign:
    """The shards of a campaign and the parts of their confirmations on a process pool (module docstring)."""

    def __init__(self, pool: ProcessPoolExecutor, workers: int, pending: Sequence[ShardSpec],
                 config_json: Mapping[str, Any], out: Path, deadline: float | None,
                 finish: Callable[[dict[str, Any]], None], tally: _Tally) -> None:
        self.pool, self.workers, self.config_json, self.out = pool, workers, config_json, out
        self.deadline, self.finish, self.tally = deadline, finish, tally
        self.queue = list(pending)
        self.parts: list[PartTask] = []  # ready to start, ahead of every shard of the queue
        self.awaiting: dict[int, AwaitingShard] = {}
        self.running: dict[Future, ShardSpec | PartTask] = {}

    def start(self) -> None:
        """Submit what is ready, parts first, while a worker is free and the deadline has not passed."""
        # No more tasks than workers: the pool would start a queued shard before a part submitted after it.
        while len(self.running) < self.workers and (self.parts or self.queue) and not _past(self.deadline):
            if self.parts:
                task = self.parts.pop(0)
                future = self.pool.submit(run_part, task.part.value, dict(task.counterexample), self.deadline)
            else:
                task = self.queue.pop(0)
                future = self.pool.submit(run_shard, task.to_json(), self.config_json, str(self.out), self.deadline,
                                          defer_confirmations=True)
            self.running[future] = task

    def idle(self) -> bool:
        """Whether a worker is left without anything to start."""
        return not self.queue and not self.parts and len(self.running) < self.workers

    def take(self, future: Future) -> None:
        """Take the answer of a finished task: a shard's result, or one part of a confirmation."""
        task = self.running.pop(future)
        if isinstance(task, PartTask):
            self._take_part(task, future.result())
        else:
            self._take_shard(future.result())

    def _take_shard(self, result: dict[str, Any]) -> None:
        if not result.get(UNCONFIRMED):
            self.finish({k: v for k, v in result.items() if k != UNCONFIRMED})
            return
        shard = AwaitingShard(result, self.out)
        self.awaiting[shard.index] = shard
        self.parts.extend(shard.tasks())
        self.tally.set(shard.index, shard.runs())
        self.tally.report()

    def _take_part(self, task: PartTask, answer: dict[str, Any] | None) -> None:
        shard = self.awaiting[task.shard]
        run = shard.settle(task, answer)
        if run is not None:
            self.tally.add(task.shard, run)
        if shard.complete:
            self.finish(self.awaiting.pop(task.shard).result())

    def poll(self) -> None:
        """Count the runs the running shards have checkpointed so far."""
        _poll_logs(self.out, [t for t in self.running.values() if isinstance(t, ShardSpec)], self.tally)

    def stop(self) -> None:
        """Leave the shards whose confirmations the deadline cut short unfinished (their logs are their state)."""
        for shard in self.awaiting.values():
            self.finish(shard.result())
        self.awaiting.clear()


def _run_pool(pending: Sequence[ShardSpec], config_json: Mapping[str, Any], out: Path, workers: int,
              deadline: float | None, finish: Callable[[dict[str, Any]], None], tally: _Tally,
              on_idle: Callable[[], None] | None) -> None:
    with one_blas_thread():  # workers are spawned on submit, so the whole loop runs inside
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"))
        try:
            campaign = _PoolCampaign(pool, workers, pending, config_json, out, deadline, finish, tally)
            while campaign.queue or campaign.parts or campaign.running:
                campaign.start()
                if not campaign.running:
                    break  # the deadline has passed: start nothing more
                if on_idle is not None and campaign.idle():
                    on_idle()
                    on_idle = None
                finished, _ = wait(campaign.running, timeout=_POLL_S, return_when=FIRST_COMPLETED)
                for future in finished:
                    campaign.take(future)
                if not finished:
                    campaign.poll()
            campaign.stop()
            pool.shutdown(wait=False)  # every shard is in: the workers exit while the caller goes on
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise


def _run_dask(pending: Sequence[ShardSpec], config_json: Mapping[str, Any], address: str, deadline: float | None,
              finish: Callable[[dict[str, Any]], None], on_idle: Callable[[], None] | None) -> None:
    """The shards on a Dask cluster, each confirming its counterexamples itself (its workers may not
    share the campaign directory, so no log is written there for a confirmation to be appended to)."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise FalsifyError("--dask needs the 'distributed' package (pip install 'cbf-deadlock-falsify[dask]')") from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError, ValueError) as exc:
        raise FalsifyError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
    try:
        futures = client.map(run_shard, [s.to_json() for s in pending], config_json=config_json, out=None,
                             deadline=deadline, pure=False)
        if on_idle is not None:
            on_idle()
        for future in as_completed(futures):
            finish(future.result())
    finally:
        client.close()
