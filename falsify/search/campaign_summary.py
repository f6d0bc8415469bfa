"""``summary.json`` of a campaign, and its counterexample files, from the shard
results and the checkpoints of unfinished shards.

What the summary counts (``campaign-summary/1``):

* ``scenarios_generated``, ``shrink_runs``, ``confirmation_runs``: the runs of
  each :class:`~falsify.search.engines.RunPhase`; they add up to ``runs``;
* ``cells``: each family x engine with its planned share of the budget, its
  shards and runs, and its status (``done``, ``partial``, ``not run``,
  ``not reachable``);
* ``table``: property x family over the *generated* scenarios of the
  families that ran (shrink runs are biased toward the failure they
  shrink), with ``status`` ``violated``, ``holds`` or ``not applicable``
  (the property applied to none of them);
* ``counterexamples``: one entry per file, near-duplicates merged into the
  first (``falsify.search.duplicates``), each with the premises of the paper its
  scenario breaks (``falsify.premises``).
"""

from __future__ import annotations

import json
import shutil
from collections import Counter
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import reference
from reference import schemas
from reference.atomic import write_json_atomic
from reference.json_numbers import json_finite

from ..errors import FalsifyError
from ..premises import broken_premises
from .campaign_config import CampaignConfig
from .checkpoint import RunLog, log_path
from .counterexample import Counterexample
from .duplicates import near_duplicates
from .engines.result import RunPhase, decode_margin

__all__ = ["SUMMARY_SCHEMA", "Status", "read_results", "unfinished_runs", "phase_counts", "aggregate"]

SUMMARY_SCHEMA = schemas.CAMPAIGN_SUMMARY


class Status:
    """Values of the summary's ``status``."""

    COMPLETE = "complete"
    STOPPED = "stopped"  # by --max-time
    INTERRUPTED = "interrupted"  # by Ctrl-C
    INCOMPLETE = "incomplete"  # shards missing, for another reason (an earlier kill)


def read_results(out: Path) -> dict[int, dict[str, Any]]:
    """The finished shard results, by shard index."""
    results = {}
    for path in sorted((out / "shards").glob("[0-9]*.json")):
        try:
            data = json.loads(path.read_text())
            results[int(data["shard"]["index"])] = data
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise FalsifyError(f"{path}: unreadable shard result ({exc}); delete it to rerun that shard") from None
    return results


def unfinished_runs(out: Path, config: CampaignConfig, finished: Iterable[int]) -> dict[int, list[dict[str, Any]]]:
    """The checkpointed runs of the shards not finished, by shard index."""
    done = set(finished)
    runs = {}
    for shard in config.shards():
        if shard.index not in done and log_path(out, shard.index).exists():
            records = RunLog(log_path(out, shard.index), shard.to_json()).read(repair=False)
            runs[shard.index] = [r["run"] for r in records]
    return runs


def phase_counts(runs: Iterable[Mapping[str, Any]]) -> dict[str, int]:
    """``scenarios_generated``, ``shrink_runs``, ``confirmation_runs`` and ``runs`` of some run records."""
    phases = Counter(run["phase"] for run in runs)
    counts = {"scenarios_generated": phases[RunPhase.GENERATE.value], "shrink_runs": phases[RunPhase.SHRINK.value],
              "confirmation_runs": phases[RunPhase.CONFIRM.value]}
    return {**counts, "runs": sum(counts.values())}


def _cells(config: CampaignConfig, runs_by_shard: Mapping[int, Sequence[Mapping[str, Any]]],
           finished: set[int]) -> list[dict[str, Any]]:
    plan = config.shards()
    cells = []
    for cell in config.cells():
        mine = [s.index for s in plan if (s.family, s.engine) == (cell.family, cell.engine)]
        runs = [r for i in mine for r in runs_by_shard.get(i, ())]
        done = sum(i in finished for i in mine)
        status = ("not reachable" if not mine else "done" if done == len(mine) else "partial" if runs or done
                  else "not run")
        cells.append({"family": cell.family, "engine": cell.engine, "scenarios_planned": cell.scenarios,
                      "shards": len(mine), "shards_done": done, **phase_counts(runs), "status": status})
    return cells


def _table(config: CampaignConfig, runs: Sequence[Mapping[str, Any]],
           labels: Mapping[tuple[str, str], set[str]]) -> list[dict[str, Any]]:
    generated = [r for r in runs if r["phase"] == RunPhase.GENERATE.value]
    families = sorted({r["family"] for r in generated})
    pids = list(dict.fromkeys([*config.properties, *(p for r in runs for p in r["margins"])]))
    rows = []
    for family in families:
        mine = [r for r in generated if r["family"] == family]
        for pid in pids:
            applicable = [r for r in mine if pid in r["margins"]]
            if not applicable and pid not in config.properties:
                continue
            violations = sum(pid in r["violated"] for r in applicable)
            margins = [decode_margin(r["margins"][pid]) for r in applicable]
            rows.append({"property": pid, "family": family, "runs": len(applicable), "violations": violations,
                         "bounded": sum(pid in r.get("bounded", ()) for r in applicable),
                         "min_margin": json_finite(min(margins)) if margins else None,
                         "status": "violated" if violations else "holds" if applicable else "not applicable",
                         "counterexamples": sorted(labels.get((pid, family), ()))})
    return sorted(rows, key=lambda r: (r["property"], r["family"]))


def _entry(cex: Counterexample, data: Mapping[str, Any], shard: int) -> dict[str, Any]:
    stem = cex.filename.removesuffix(".json")
    return {"file": f"counterexamples/{cex.filename}", "property": cex.property, "margin": data["margin"],
            "label": cex.label.value, "family": cex.family, "engine": cex.engine, "shard": shard,
            "agents": cex.scenario.n_agents, "obstacles": len(cex.scenario.obstacles), "step": data.get("step"),
            "trace": f"counterexamples/{stem}" if data.get("trace_files") else None, "semantics": cex.semantics,
            "premises": [b.to_json() for b in broken_premises(cex.scenario)], "duplicates": []}


def _counterexamples(out: Path, results: Mapping[int, Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Write the counterexample files of ``results`` (near-duplicates merged) and
    return their summary entries; files no longer in the set are removed."""
    cex_dir = out / "counterexamples"
    kept: list[tuple[dict[str, Any], dict[str, Any]]] = []  # (counterexample JSON, entry)
    for index in sorted(results):
        for data in results[index]["counterexamples"]:
            cex = Counterexample.from_json(data, f"shard {index}")
            twin = next((entry for first, entry in kept if near_duplicates(first, data)), None)
            if twin is not None:
                twin["duplicates"].append({"shard": index, "family": cex.family, "engine": cex.engine,
                                           "margin": data["margin"], "file": f"counterexamples/{cex.filename}"})
                continue
            cex.save(cex_dir)
            trace_dir = cex_dir / cex.filename.removesuffix(".json")
            if data.get("trace_files") and not trace_dir.exists():
                reference.write_files(data["trace_files"], trace_dir)
            kept.append((dict(data), _entry(cex, data, index)))
    names = {Path(entry["file"]).name for _, entry in kept}
    for path in cex_dir.glob("*.json") if cex_dir.is_dir() else ():
        if path.name not in names:  # merged into a counterexample of an earlier shard since it was written
            path.unlink()
            shutil.rmtree(path.with_suffix(""), ignore_errors=True)
    return sorted((entry for _, entry in kept), key=lambda e: (e["property"], e["file"]))


def aggregate(out: str | Path, *, elapsed: float | None = None, throughput: float | None = None,
              status: str | None = None, stop_reason: str | None = None) -> dict[str, Any]:
    """Write the counterexample files and ``summary.json`` of the campaign in ``out``.

    Parameters
    ----------
    elapsed : float, optional
        Seconds of the invocation that just ran (which may have resumed an earlier one).
    throughput : float, optional
        Scenarios per minute of that invocation.
    status, stop_reason : str, optional
        Why the invocation ended early (``Status``); the status is
        ``complete`` whenever every shard is done.
    """
    out = Path(out)
    config = CampaignConfig.from_json(json.loads((out / "campaign.json").read_text()))
    results = read_results(out)
    runs_by_shard = {i: list(r["runs"]) for i, r in results.items()} | unfinished_runs(out, config, results)
    runs = [r for i in sorted(runs_by_shard) for r in runs_by_shard[i]]
    counterexamples = _counterexamples(out, results)
    labels: dict[tuple[str, str], set[str]] = {}
    for c in counterexamples:
        labels.setdefault((c["property"], c["family"]), set()).add(c["label"])
    total = len(config.shards())
    complete = len(results) == total
    generated = [r for r in runs if r["phase"] == RunPhase.GENERATE.value]
    summary = {
        "schema": SUMMARY_SCHEMA,
        "config": config.to_json(),
        "status": Status.COMPLETE if complete else status or Status.INCOMPLETE,
        "stop_reason": None if complete else stop_reason,
        "shards": {"total": total, "done": len(results)},
        "scenarios_planned": config.budget,
        **phase_counts(runs),
        "violating_scenarios": sum(bool(r["violated"]) for r in generated),
        "bounded_scenarios": sum(bool(r.get("bounded")) for r in generated),
        "unshrunk_violations": sum(bool(r["violated"]) for i, rs in runs_by_shard.items() if i not in results
                                   for r in rs if r["phase"] == RunPhase.GENERATE.value),
        "worker_seconds": sum(float(r.get("wall_time") or 0.0) for r in runs),
        "elapsed_s": elapsed,
        "scenarios_per_minute": throughput,
        "cells": _cells(config, runs_by_shard, set(results)),
        "table": _table(config, runs, labels),
        "counterexamples": counterexamples,
    }
    write_json_atomic(out / "summary.json", summary)
    return summary
