"""One campaign shard: an engine on a family with its own seed, checkpointed
per run, stoppable at a run boundary.

:class:`ShardRunner` is the evaluator the engines call.  It simulates each
distinct scenario of the shard once, appends the run to the shard's log
(``falsify.search.checkpoint``) before answering, and answers a repeated scenario
-- a hypothesis shrink pass replaying its generation, or a shard resumed
after a kill replaying the runs of its log -- from memory.  Because the
engines are deterministic given the answers, a resumed shard takes exactly
the path of an uninterrupted one and records the same runs.

The failures found, each shrunk, become counterexamples, and each is
confirmed by the reference (``falsify.search.counterexample.confirm``):
here, one after the other, in one process or on Dask; by the caller on a
local process pool, where the shard returns them unconfirmed
(``defer_confirmations``) and their parts run as tasks of their own
(``falsify.search.confirmations``).  A confirmation is a run of the log
like the others either way, and a resumed shard does not redo one the log holds.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Mapping

import properties
import reference

from ..evaluate import FAULT, Evaluation, evaluate, verdict_json
from ..horizon import bounded_violations, cut_short
from ..threads import default_one_blas_thread
from .campaign_config import CampaignConfig, ShardSpec
from .checkpoint import RunLog, log_path
from .counterexample import Counterexample, confirm, needs_reference
from .engines.result import Failure, RunPhase, RunRecord, SearchResult, scenario_key

__all__ = ["StopRequested", "ShardRunner", "draw_example", "family_example", "run_shard", "confirmation_run",
           "confirmation_entry", "UNCONFIRMED"]


class StopRequested(BaseException):
    """The campaign's deadline (``--max-time``) has passed: stop before the next run.

    A BaseException, so that neither hypothesis nor SciPy takes it for a failure of the run.
    """


def confirmation_run(family: str, confirmed: Counterexample, wall_time: float) -> RunRecord:
    """The record of the confirmation run of ``confirmed`` (found in a shard of ``family``)."""
    ref = confirmed.reference or {}
    return RunRecord(family, RunPhase.CONFIRM, confirmed.key, confirmed.scenario.n_agents,
                     len(confirmed.scenario.obstacles), {}, (confirmed.property,) if ref.get("violated") else (),
                     wall_time=wall_time, error=ref.get("error"))


def confirmation_entry(confirmed: Counterexample) -> dict[str, Any]:
    """What a shard's log keeps of a confirmation beside its run: the confirmed counterexample."""
    return {"counterexample": confirmed.to_json()}


def draw_example(strategy, seed_value: int) -> reference.Scenario:
    """The example hypothesis draws from ``strategy`` for the seed ``seed_value``.

    That is its second example: the first is the strategy's simplest one
    whatever the seed (hypothesis tries it first), so it would make every
    seed draw the same scenario.  The draw depends on the seed only, not on
    what the process has imported (:func:`falsify.search.seeded.without_local_constants`).
    """
    from hypothesis import HealthCheck, Phase, given, seed, settings

    from .seeded import without_local_constants

    drawn: list[reference.Scenario] = []

    @settings(max_examples=2, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @seed(seed_value)
    @given(strategy)
    def grab(scenario: reference.Scenario) -> None:
        drawn.append(scenario)

    with without_local_constants():
        grab()
    return drawn[-1]  # a strategy with a single example gives that one


def family_example(family: str, seed_value: int) -> reference.Scenario:
    """The example the search family ``family`` draws for ``seed_value``
    (``falsify scenarios --show FAMILY --seed S``, a sweep's ``FAMILY@SEED``)."""
    from .strategies import FAMILIES

    return draw_example(FAMILIES[family](), seed_value)


class ShardRunner:
    """The evaluator of one shard (module docstring).

    Parameters
    ----------
    config : CampaignConfig
    shard : ShardSpec
    log : RunLog or None
        The checkpoint; its records are replayed first.  None keeps the runs in memory only.
    deadline : float or None
        ``time.time()`` after which no new run starts.
    on_run : callable(RunRecord), optional
        Called after each new run is recorded.
    """

    def __init__(self, config: CampaignConfig, shard: ShardSpec, log: RunLog | None = None, *,
                 deadline: float | None = None, on_run: Callable[[RunRecord], None] | None = None) -> None:
        self.config, self.shard, self.log = config, shard, log
        self.deadline, self.on_run = deadline, on_run
        self.records: list[RunRecord] = []
        self._answers: dict[str, Evaluation] = {}
        self._kept: dict[str, Evaluation] = {}  # with trace and every verdict, for the counterexamples' traces
        self._confirmed: dict[str, dict[str, Any]] = {}
        for entry in log.read() if log is not None else ():
            self._restore(entry)

    def _restore(self, entry: Mapping[str, Any]) -> None:
        run = RunRecord.from_json(entry["run"])
        self.records.append(run)
        if run.phase is RunPhase.CONFIRM:
            self._confirmed[run.key] = dict(entry["counterexample"])
        else:
            verdicts = tuple(properties.Verdict.from_json(v) for v in entry["verdicts"])
            self._answers[run.key] = Evaluation(margins=dict(run.margins), violated=run.violated, verdicts=verdicts,
                                                steps=run.steps, wall_time=run.wall_time, error=run.error,
                                                robustness=dict(run.robustness))

    def _record(self, run: RunRecord, **extra: Any) -> None:
        if self.log is not None:
            self.log.append({"run": run.to_json(), **extra})
        self.records.append(run)
        if self.on_run is not None:
            self.on_run(run)

    def _before_run(self) -> None:
        if self.deadline is not None and time.time() >= self.deadline:
            raise StopRequested

    def _evaluate(self, scenario: reference.Scenario, *, keep_trace: bool) -> Evaluation:
        return evaluate(scenario, self.config.controller, property_ids=self.config.properties,
                        steps=self.config.steps, seed=self.shard.seed, keep_trace=keep_trace)

    def __call__(self, scenario: reference.Scenario, phase: RunPhase) -> Evaluation:
        key = scenario_key(scenario)
        if key in self._answers:
            return self._answers[key]
        self._before_run()
        full = self._evaluate(scenario, keep_trace=True)
        short = full.trace is not None and not self.config.count_bounded and cut_short(full.trace, self.config.steps)
        bounded = bounded_violations(full.violated, short)
        counted = tuple(p for p in full.violated if p not in bounded)
        verdicts = tuple(v for v in full.verdicts if v.property_id in counted + bounded)
        # What a replay from the log can give back: margins, counted violations, their verdicts.
        answer = replace(full, violated=counted, verdicts=verdicts, trace=None)
        run = RunRecord(self.shard.family, phase, key, scenario.n_agents, len(scenario.obstacles), answer.margins,
                        counted, bounded, answer.steps, answer.wall_time, answer.error, answer.robustness)
        self._record(run, verdicts=[verdict_json(v) for v in verdicts])
        self._answers[key] = answer
        if counted:
            self._kept[key] = full
        return answer

    def awaits_reference(self, cex: Counterexample) -> bool:
        """Whether confirming ``cex`` has a run still to make (not checkpointed, not a plug-in)."""
        return cex.key not in self._confirmed and needs_reference(cex)

    def confirm(self, cex: Counterexample) -> Counterexample:
        """``cex`` re-run with the cvxpy reference, or its checkpointed confirmation."""
        if cex.key in self._confirmed:
            return Counterexample.from_json(self._confirmed[cex.key], "checkpoint")
        if not needs_reference(cex):
            return confirm(cex)  # unchecked, without a run
        self._before_run()
        began = time.perf_counter()
        confirmed = confirm(cex)
        run = confirmation_run(self.shard.family, confirmed, time.perf_counter() - began)
        self._record(run, **confirmation_entry(confirmed))
        self._confirmed[cex.key] = confirmed.to_json()
        return confirmed

    def trace_files(self, failure: Failure) -> dict[str, str] | None:
        """The trace directory of ``failure``'s run as texts (None if the controller faulted).

        A run answered from the log has no trace in memory: it is repeated
        (deterministically) for its trace, and not recorded again.
        """
        full = self._kept.get(scenario_key(failure.scenario)) or self._evaluate(failure.scenario, keep_trace=True)
        trace = full.trace_with_verdicts()
        return None if trace is None else reference.trace_files(trace)


def _search(config: CampaignConfig, shard: ShardSpec, runner: ShardRunner) -> SearchResult:
    from .engines import hypothesis_search, optimizer_search
    from .strategies import FAMILIES

    strategy = FAMILIES[shard.family](**({} if config.steps is None else {"max_steps": config.steps}))
    watched = [*config.properties, FAULT]
    if shard.engine == "hypothesis":
        return hypothesis_search(strategy, runner, max_examples=shard.examples, seed_value=shard.seed,
                                 property_ids=watched, shrink=config.shrink)
    base = draw_example(strategy, shard.seed)
    return optimizer_search(base, runner, property_id=shard.target or config.properties[0], budget=shard.examples,
                            seed_value=shard.seed, optimizer=config.optimizer, stop_property_ids=watched)


def _shrunk(result: SearchResult, runner: ShardRunner, shrink: bool) -> list[Failure]:
    """The failures, each shrunk by deletion (fewest agents, then obstacles) when ``shrink``."""
    from .engines.shrink import shrink_by_deletion

    return [shrink_by_deletion(f, runner).failure if shrink else f for f in result.failures]


UNCONFIRMED = "unconfirmed"
"""The key of a shard result that lists the counterexamples left to confirm (``defer_confirmations``)."""


def run_shard(shard_json: Mapping[str, Any], config_json: Mapping[str, Any], out: str | None = None,
              deadline: float | None = None, on_run: Callable[[RunRecord], None] | None = None, *,
              defer_confirmations: bool = False) -> dict[str, Any]:
    """Run (or resume) one shard and return its JSON result.

    A top-level function of plain data, so that process pools and Dask
    workers can call it.  With ``out`` (a campaign directory on this
    machine) every run is checkpointed in ``out/shards/NNNNN.log.jsonl``.
    A result with ``"stopped": true`` holds the runs made before the
    deadline; the shard is not finished (its log is its state).

    With ``defer_confirmations`` the counterexamples whose confirmation has
    a run still to make are returned unconfirmed, their positions in the
    result's ``"unconfirmed"`` list: the caller confirms them and checkpoints
    each in the shard's log (``falsify.search.confirmations``) before the
    shard is finished.  Without it they are confirmed here, one after the other.
    """
    default_one_blas_thread()
    shard = ShardSpec.from_json(shard_json)
    config = CampaignConfig.from_json(config_json)
    if config.requirements:
        from properties.stl import register_requirements

        register_requirements(config.stl_requirements())  # a worker process checks them too
    log = RunLog(log_path(Path(out), shard.index), shard.to_json()) if out is not None else None
    runner = ShardRunner(config, shard, log, deadline=deadline, on_run=on_run)
    try:
        result = _search(config, shard, runner)
        counterexamples, unconfirmed = [], []
        for failure in _shrunk(result, runner, config.shrink):
            cex = Counterexample.from_evaluation(failure.property, failure.scenario, config.controller,
                                                 failure.evaluation, steps=config.steps, seed=shard.seed,
                                                 family=shard.family, engine=shard.engine)
            if config.confirm and defer_confirmations and runner.awaits_reference(cex):
                unconfirmed.append(len(counterexamples))
            elif config.confirm:
                cex = runner.confirm(cex)
            counterexamples.append({**cex.to_json(), "trace_files": runner.trace_files(failure)})
    except StopRequested:
        return {"shard": shard.to_json(), "stopped": True, "runs": [r.to_json() for r in runner.records]}
    found = {
        "shard": shard.to_json(),
        "runs": [r.to_json() for r in runner.records],
        "counterexamples": counterexamples,
        "note": result.note,
        "wall_time": sum(r.wall_time for r in runner.records),
    }
    return {**found, UNCONFIRMED: unconfirmed} if defer_confirmations else found
