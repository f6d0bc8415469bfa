"""Campaigns: a search split into deterministic shards, run in parallel on a
local process pool or a Dask cluster, written as they finish, resumable.

A campaign directory holds::

    campaign.json            the configuration (a restart must match it)
    shards/NNNNN.json        one result per finished shard (atomic writes)
    counterexamples/*.json   counterexample files, confirmed by the reference
    summary.json             aggregate figures, rewritten at the end

Each shard has its own seed derived from the campaign seed, so the set of
shards -- and therefore the set of counterexamples -- depends only on the
configuration, not on how many workers run them or on interruptions: a
campaign killed at any point and restarted with the same command runs the
missing shards only, losing and duplicating nothing.
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path
import json
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from hypothesis import HealthCheck, Phase, given, seed, settings

import reference
from reference.atomic import write_json_atomic

from .controllers import ControllerSpec
from .counterexample import Counterexample, confirm
from .engines import RunRecord, hypothesis_search, optimizer_search
from .errors import FalsifyError
from .evaluate import DEFAULT_PROPERTIES, FAULT, evaluate
from .strategies import FAMILIES

__all__ = ["CampaignConfig", "ShardSpec", "run_shard", "run_campaign", "aggregate", "ENGINES", "OPTIMIZER_TARGETS"]

ENGINES = ("hypothesis", "optimizer")
CONFIG_SCHEMA = "campaign/1"
# Margins the optimizer engine minimises, one per shard in turn.
OPTIMIZER_TARGETS = ("safety.agents", "safety.obstacles", "connectivity.proximity", "no-deadlock", "goal-reaching")
_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


@dataclass(frozen=True)
class ShardSpec:
    """One unit of work: an engine on a family with its own seed."""

    index: int
    engine: str
    family: str
    seed: int
    examples: int
    target: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "engine": self.engine, "family": self.family, "seed": self.seed,
                "examples": self.examples, "target": self.target}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "ShardSpec":
        return cls(int(data["index"]), data["engine"], data["family"], int(data["seed"]), int(data["examples"]),
                   data.get("target"))


@dataclass(frozen=True)
class CampaignConfig:
    """What to search, with what, and how much.

    Attributes
    ----------
    families : tuple of str
        Scenario families (``falsify.strategies.FAMILIES``).
    controller : ControllerSpec
    properties : tuple of str
        Property ids that count as violations.
    budget : int
        Scenarios to generate in total (shrinking runs come on top).
    seed : int
    shard_size : int
        Scenarios per shard.
    engines : tuple of str
        ``hypothesis`` and/or ``optimizer``, alternating over shards.
    steps : int or None
        Override of each scenario's ``max_steps``.
    confirm : bool
        Re-run every counterexample with the cvxpy reference.
    shrink : bool
    """

    families: tuple[str, ...]
    controller: ControllerSpec
    properties: tuple[str, ...] = DEFAULT_PROPERTIES
    budget: int = 100
    seed: int = 0
    shard_size: int = 10
    engines: tuple[str, ...] = ENGINES
    steps: int | None = None
    confirm: bool = True
    shrink: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "families", tuple(self.families))
        object.__setattr__(self, "properties", tuple(self.properties))
        object.__setattr__(self, "engines", tuple(self.engines))
        unknown = [f for f in self.families if f not in FAMILIES]
        if unknown or not self.families:
            raise FalsifyError(f"--family: unknown family {unknown[0] if unknown else ''!r} (known: {', '.join(FAMILIES)})")
        bad = [e for e in self.engines if e not in ENGINES]
        if bad or not self.engines:
            raise FalsifyError(f"--engine: unknown engine {bad[0] if bad else ''!r} (known: {', '.join(ENGINES)})")
        if self.budget < 1:
            raise FalsifyError(f"--budget: expected a positive integer, got {self.budget}")
        if self.shard_size < 1:
            raise FalsifyError(f"--shard-size: expected a positive integer, got {self.shard_size}")
        if self.steps is not None and self.steps < 1:
            raise FalsifyError(f"--steps: expected a positive integer, got {self.steps}")

    def shards(self) -> list[ShardSpec]:
        """The deterministic shard plan: families and engines round-robin."""
        count = math.ceil(self.budget / self.shard_size)
        seeds = np.random.SeedSequence(self.seed).generate_state(count, dtype=np.uint32)
        plan = []
        remaining = self.budget
        for k in range(count):
            engine = self.engines[(k // len(self.families)) % len(self.engines)]
            family = self.families[k % len(self.families)]
            target = OPTIMIZER_TARGETS[(k // (len(self.families) * len(self.engines))) % len(OPTIMIZER_TARGETS)] \
                if engine == "optimizer" else None
            plan.append(ShardSpec(k, engine, family, int(seeds[k]), min(self.shard_size, remaining), target))
            remaining -= self.shard_size
        return plan

    def to_json(self) -> dict[str, Any]:
        return {"schema": CONFIG_SCHEMA, "families": list(self.families), "controller": self.controller.to_json(),
                "properties": list(self.properties), "budget": self.budget, "seed": self.seed,
                "shard_size": self.shard_size, "engines": list(self.engines), "steps": self.steps,
                "confirm": self.confirm, "shrink": self.shrink}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "CampaignConfig":
        return cls(families=tuple(data["families"]), controller=ControllerSpec.from_json(data["controller"]),
                   properties=tuple(data["properties"]), budget=int(data["budget"]), seed=int(data["seed"]),
                   shard_size=int(data["shard_size"]), engines=tuple(data["engines"]), steps=data.get("steps"),
                   confirm=bool(data["confirm"]), shrink=bool(data["shrink"]))


def draw_example(strategy, seed_value: int) -> reference.Scenario:
    """One deterministic draw from ``strategy`` (a base for the optimizer)."""
    drawn: list[reference.Scenario] = []

    @settings(max_examples=1, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @seed(seed_value)
    @given(strategy)
    def grab(scenario: reference.Scenario) -> None:
        drawn.append(scenario)

    grab()
    return drawn[0]


def run_shard(shard_json: Mapping[str, Any], config_json: Mapping[str, Any]) -> dict[str, Any]:
    """Run one shard and return its JSON result (a top-level function, so that
    process pools and Dask workers can call it with plain data)."""
    for name in _THREAD_VARIABLES:
        os.environ.setdefault(name, "1")
    shard = ShardSpec.from_json(shard_json)
    config = CampaignConfig.from_json(config_json)
    began = time.perf_counter()
    strategy = FAMILIES[shard.family](**({} if config.steps is None else {"max_steps": config.steps}))
    watched = [*config.properties, FAULT]

    def evaluator(scenario: reference.Scenario):
        return evaluate(scenario, config.controller, property_ids=config.properties, steps=config.steps)

    if shard.engine == "hypothesis":
        result = hypothesis_search(strategy, evaluator, family=shard.family, max_examples=shard.examples,
                                   seed_value=shard.seed, property_ids=watched, shrink=config.shrink)
    else:
        base = draw_example(strategy, shard.seed)
        target = shard.target if shard.target in config.properties else config.properties[0]
        result = optimizer_search(base, evaluator, family=shard.family, property_id=target, budget=shard.examples,
                                  seed_value=shard.seed, stop_property_ids=watched)
    counterexamples = []
    for failure in result.failures:
        cex = Counterexample.from_evaluation(failure.property, failure.scenario, config.controller, failure.evaluation,
                                             steps=config.steps, seed=shard.seed, family=shard.family,
                                             engine=shard.engine)
        if config.confirm:
            cex = confirm(cex)
        counterexamples.append({**cex.to_json(), "trace_files": counterexample_trace_files(cex, config.properties)})
    return {
        "shard": shard.to_json(),
        "runs": [r.to_json() for r in result.runs],
        "counterexamples": counterexamples,
        "note": result.note,
        "wall_time": time.perf_counter() - began,
    }


def counterexample_trace_files(cex: Counterexample, property_ids: Sequence[str]) -> dict[str, str] | None:
    """The trace directory of ``cex``'s run as texts (None if the controller faulted).

    The run is repeated (it is deterministic) with the trace kept, and the
    verdicts go into its ``summary.json`` so that reports can read them.
    """
    run = evaluate(cex.scenario, cex.controller, property_ids=property_ids, steps=cex.steps, seed=cex.seed,
                   keep_trace=True)
    trace = run.trace_with_verdicts()
    return None if trace is None else reference.trace_files(trace)


def _shard_path(out: Path, index: int) -> Path:
    return out / "shards" / f"{index:05d}.json"


def _check_directory(out: Path, config: CampaignConfig) -> None:
    cfg_path = out / "campaign.json"
    if cfg_path.exists():
        try:
            existing = json.loads(cfg_path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise FalsifyError(f"{cfg_path}: unreadable ({exc}); remove it or use another --out") from None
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
    on_shard: Callable[[dict[str, Any], int, int], None] | None = None,
) -> dict[str, Any]:
    """Run (or resume) a campaign into ``out`` and return its summary.

    Parameters
    ----------
    workers : int
        Local worker processes (1 runs in this process).
    dask_address : str, optional
        A Dask scheduler address (``tcp://host:port``); overrides ``workers``.
    on_shard : callable(result, done, total), optional
        Called after each shard result is written.
    """
    out = Path(out)
    _check_directory(out, config)
    plan = config.shards()
    pending = [s for s in plan if not _shard_path(out, s.index).exists()]
    done = len(plan) - len(pending)
    began = time.perf_counter()
    config_json = config.to_json()

    generated_now = 0

    def finish(result: dict[str, Any]) -> None:
        nonlocal done, generated_now
        write_json_atomic(_shard_path(out, result["shard"]["index"]), result)
        done += 1
        generated_now += result["shard"]["examples"]
        if on_shard is not None:
            on_shard(result, done, len(plan))

    if dask_address:
        _run_dask(pending, config_json, dask_address, finish)
    elif workers <= 1:
        for shard in pending:
            finish(run_shard(shard.to_json(), config_json))
    else:
        _run_pool(pending, config_json, workers, finish)
    elapsed = time.perf_counter() - began
    return aggregate(out, throughput=(60.0 * generated_now / elapsed) if generated_now else None, elapsed=elapsed)


def _run_pool(pending: Sequence[ShardSpec], config_json: Mapping[str, Any], workers: int,
              finish: Callable[[dict[str, Any]], None]) -> None:
    saved = {name: os.environ.get(name) for name in _THREAD_VARIABLES}
    os.environ.update({name: "1" for name in _THREAD_VARIABLES})
    try:
        with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
            queue = list(pending)
            running: set[Future] = set()
            while queue or running:
                while queue and len(running) < 2 * workers:
                    running.add(pool.submit(run_shard, queue.pop(0).to_json(), config_json))
                finished, running = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    finish(future.result())
    finally:
        for name, value in saved.items():
            if value is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = value


def _run_dask(pending: Sequence[ShardSpec], config_json: Mapping[str, Any], address: str,
              finish: Callable[[dict[str, Any]], None]) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise FalsifyError("--dask needs the 'distributed' package (pip install 'cbf-deadlock-falsify[dask]')") from None
    try:
        client = Client(address, timeout=10)
    except (OSError, TimeoutError) as exc:
        raise FalsifyError(f"--dask {address}: cannot reach the scheduler ({exc})") from None
    try:
        futures = client.map(run_shard, [s.to_json() for s in pending], config_json=config_json, pure=False)
        for future in as_completed(futures):
            finish(future.result())
    finally:
        client.close()


def _read_shards(out: Path) -> list[dict[str, Any]]:
    results = []
    for path in sorted((out / "shards").glob("*.json")):
        try:
            results.append(json.loads(path.read_text()))
        except (OSError, json.JSONDecodeError) as exc:
            raise FalsifyError(f"{path}: unreadable shard result ({exc}); delete it to rerun that shard") from None
    return results


def aggregate(out: str | Path, *, throughput: float | None = None, elapsed: float | None = None) -> dict[str, Any]:
    """Write the counterexample files and ``summary.json`` from the shard results.

    ``throughput`` (scenarios per minute) and ``elapsed`` (s) describe the
    invocation that just ran, which may have resumed an earlier one.
    """
    out = Path(out)
    config = CampaignConfig.from_json(json.loads((out / "campaign.json").read_text()))
    shards = _read_shards(out)
    cex_dir = out / "counterexamples"
    files: dict[str, dict[str, Any]] = {}
    for result in shards:
        for data in result["counterexamples"]:
            cex = Counterexample.from_json(data, "shard result")
            if cex.filename not in files:
                cex.save(cex_dir)
                trace_dir = cex_dir / cex.filename.removesuffix(".json")
                if data.get("trace_files") and not trace_dir.exists():
                    reference.write_files(data["trace_files"], trace_dir)
                files[cex.filename] = {"file": f"counterexamples/{cex.filename}", "property": cex.property,
                                       "margin": data["margin"], "label": cex.label.value, "family": cex.family,
                                       "engine": cex.engine, "agents": cex.scenario.n_agents,
                                       "obstacles": len(cex.scenario.obstacles), "step": data.get("step"),
                                       "trace": f"counterexamples/{cex.filename.removesuffix('.json')}"
                                       if data.get("trace_files") else None,
                                       "semantics": cex.semantics}
    table: dict[tuple[str, str], dict[str, Any]] = {}
    runs = violating = generated = 0
    wall = 0.0
    for result in shards:
        generated += result["shard"]["examples"]
        wall += result["wall_time"]
        for run in result["runs"]:
            runs += 1
            violating += bool(run["violated"])
            for pid, margin in run["margins"].items():
                row = table.setdefault((pid, run["family"]), {"property": pid, "family": run["family"], "runs": 0,
                                                              "violations": 0, "min_margin": math.inf})
                row["runs"] += 1
                row["violations"] += pid in run["violated"]
                m = float(margin)
                row["min_margin"] = min(row["min_margin"], m)
    rows = []
    for (pid, fam), row in sorted(table.items()):
        labels = sorted({f["label"] for f in files.values() if f["property"] == pid and f["family"] == fam})
        rows.append({**row, "min_margin": row["min_margin"] if math.isfinite(row["min_margin"]) else None,
                     "counterexamples": labels})
    summary = {
        "schema": "campaign-summary/1",
        "config": config.to_json(),
        "shards": {"total": len(config.shards()), "done": len(shards)},
        "scenarios_generated": generated,
        "runs": runs,
        "violating_runs": violating,
        "worker_seconds": wall,
        "elapsed_s": elapsed,
        "scenarios_per_minute": throughput,
        "table": rows,
        "counterexamples": sorted(files.values(), key=lambda f: (f["property"], f["file"])),
    }
    write_json_atomic(out / "summary.json", summary)
    return summary
