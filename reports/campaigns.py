"""Loaders of campaign directories and of campaign-like summaries (gate).

A campaign directory (``falsify search``) holds ``campaign.json``,
``shards/NNNNN.json``, ``counterexamples/<property>-<key>.json`` each with
its trace directory beside it, and ``summary.json`` (schema
``campaign-summary/1``) with a ``table`` (property x family: runs,
violations, min_margin, counterexample labels), the ``cells`` (family x
engine) and the list of ``counterexamples``.  Only the families and engines
that ran are shown; the cells that did not run are named in a note, never
listed as "not applicable".  A campaign-like summary is the same with a ``kind``
field (``"gate"``, ...): the table and counterexample list are read the same
way, and whatever configuration it carries is shown.
"""

from __future__ import annotations

import math
import os
import shlex
from collections import defaultdict
from pathlib import Path
from typing import Any, Mapping, Sequence

from reference import schemas

from .catalog import property_info
from .errors import ResultFormatError
from .loading import read_json, read_summary
from .model import Fact, Report, TableRow, Violation
from .text import compact_ints, duration_text, fmt_number, number

__all__ = ["CampaignLoader", "SummaryLoader", "replay_command", "controller_text", "runs_breakdown",
           "campaign_summary_text"]

CAMPAIGN_SUMMARY_SCHEMA = schemas.CAMPAIGN_SUMMARY
COUNTEREXAMPLE_SCHEMA = schemas.COUNTEREXAMPLE


def replay_command(path: Path, directory: Path) -> str:
    """``falsify replay <path>`` for a counterexample file, the path relative to the
    report's ``directory`` (it stays right when the directory is moved or shared),
    quoted for a POSIX shell."""
    return f"falsify replay {shlex.quote(os.path.relpath(path, directory))}"


def controller_text(controller: Mapping[str, Any] | None) -> str:
    """``hierarchical [solver osqp] {options} [readings ...]`` from a controller JSON."""
    if not controller:
        return "n/a"
    text = str(controller.get("kind", "?"))
    if controller.get("solver"):
        text += f" (solver {controller['solver']})"
    options = controller.get("options") or {}
    if options:
        text += " " + ", ".join(f"{k}={v}" for k, v in sorted(options.items()))
    readings = controller.get("readings") or {}
    shown = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in readings.items())
    text += f" (readings: {shown or 'default set'})"
    return text


def reading_flags(readings: Mapping[str, Any] | None) -> list[str]:
    """``--reading NAME=VALUE`` arguments that select ``readings`` again (shell-quoted)."""
    out: list[str] = []
    for name, value in (readings or {}).items():
        text = repr(value) if isinstance(value, float) else str(value)
        out += ["--reading", shlex.quote(f"{name}={text}")]
    return out


def _int(x: Any, default: int = 0) -> int:
    value = number(x)
    return default if value is None or not math.isfinite(value) else int(value)


def _list(data: Mapping[str, Any], key: str, where: Path) -> list[Any]:
    value = data.get(key, [])
    if not isinstance(value, list):
        raise ResultFormatError(f"{where}: {key}: expected a list, got {type(value).__name__}")
    return value


def _read_shards(directory: Path) -> list[dict[str, Any]]:
    shards = []
    for path in sorted((directory / "shards").glob("*.json")):
        data = read_json(path)
        if not isinstance(data, dict) or not isinstance(data.get("shard"), dict):
            raise ResultFormatError(f"{path}: expected a shard result with a 'shard' object")
        shards.append(data)
    return shards


def _violation(directory: Path, entry: Mapping[str, Any], where: Path) -> tuple[Violation, str | None]:
    """The section of one ``summary.json`` counterexample entry (and a note if its file is missing)."""
    rel = entry.get("file")
    if not isinstance(rel, str) or not rel:
        raise ResultFormatError(f"{where}: counterexamples: entry without a 'file': {dict(entry)!r}")
    path = directory / rel
    stem = Path(rel).stem
    pid = str(entry.get("property", stem.split("-")[0]))
    info = property_info(pid)
    trace = entry.get("trace")
    trace = trace if isinstance(trace, str) and (directory / trace).is_dir() else None
    note = None
    data: Mapping[str, Any] = {}
    if path.is_file():
        data = read_json(path)
        if not isinstance(data, dict):
            raise ResultFormatError(f"{path}: expected a JSON object")
        if data.get("schema") != COUNTEREXAMPLE_SCHEMA:
            raise ResultFormatError(f"{path}: schema: expected {COUNTEREXAMPLE_SCHEMA!r}, got {data.get('schema')!r}")
    else:
        note = f"{rel}: counterexample file missing; the section shows the summary entry only"
    witness = data.get("witness") or {}
    scenario = data.get("scenario") or {}
    units = info.units
    if trace is not None:
        stored = read_summary(directory / trace) or {}
        entry_units = ((stored.get("properties") or {}).get(pid) or {}).get("units")
        units = entry_units if isinstance(entry_units, str) else units
    agents = data.get("agents", witness.get("agents", []))
    remarks = [str(witness.get("note") or "")]
    remarks += [f"breaks a premise of the paper: {p.get('detail', p)}" for p in entry.get("premises") or ()
                if isinstance(p, dict)]
    duplicates = entry.get("duplicates") or []
    if duplicates:
        remarks.append(f"found again by {len(duplicates)} other shard(s) as a near-duplicate (merged here)")
    violation = Violation(
        id=stem,
        property=pid,
        title=info.heading,
        margin=number(data.get("margin", entry.get("margin"))),
        units=units,
        step=witness.get("step", data.get("step", entry.get("step"))),
        t=number(witness.get("t")),
        agents=tuple(int(a) for a in agents or ()),
        obstacle=witness.get("obstacle"),
        group=witness.get("group"),
        value=number(witness.get("value")),
        semantics=witness.get("semantics", entry.get("semantics")),
        note="; ".join(r for r in remarks if r),
        label=str(data.get("label", entry.get("label", ""))),
        reference=data.get("reference"),
        family=str(data.get("family", entry.get("family", ""))),
        engine=str(data.get("engine", entry.get("engine", ""))),
        controller=dict(data.get("controller") or {}),
        seed=data.get("seed"),
        steps=data.get("steps"),
        params=dict(scenario.get("params") or {}),
        n_agents=len(scenario.get("agents") or ()) or _int(entry.get("agents")),
        n_obstacles=len(scenario.get("obstacles") or ()) if scenario else _int(entry.get("obstacles")),
        violated=tuple(str(p) for p in data.get("violated") or (pid,)),
        file=rel,
        trace=trace,
        replay=replay_command(path, directory) if path.is_file() else None,
    )
    if note is None and trace is None:
        note = f"{rel}: no trace directory (the controller faulted, or the trace was not kept); no plots"
    return violation, note


def _rows(summary: Mapping[str, Any], violations: Sequence[Violation], families: Sequence[str],
          properties: Sequence[str], where: Path) -> tuple[TableRow, ...]:
    """The summary table over the families that ran (``families``)."""
    by_cell: dict[tuple[str, str], list[Violation]] = defaultdict(list)
    for v in violations:
        by_cell[(v.property, v.family)].append(v)
    rows: dict[tuple[str, str], TableRow] = {}
    for raw in _list(summary, "table", where):
        if not isinstance(raw, dict) or "property" not in raw:
            raise ResultFormatError(f"{where}: table: expected objects with 'property', got {raw!r}")
        pid = str(raw["property"])
        family = str(raw.get("family", raw.get("scenario", "")))
        cells = by_cell.get((pid, family), [])
        violations_count = _int(raw.get("violations"))
        labels = raw.get("counterexamples") or [v.label for v in cells]
        applicable = raw.get("status") != "not applicable" and _int(raw.get("runs")) > 0
        bounded = _int(raw.get("bounded"))
        rows[(pid, family)] = TableRow(
            property=pid, family=family, runs=_int(raw.get("runs")), violations=violations_count,
            min_margin=number(raw.get("min_margin")), units=cells[0].units if cells else property_info(pid).units,
            status="violated" if violations_count else "holds" if applicable else "not_applicable",
            labels=tuple(sorted({str(label) for label in labels})), counterexamples=tuple(v.id for v in cells),
            message=(f"{bounded} violations at a bounded horizon (runs cut short by --steps) not counted"
                     if bounded else "" if applicable else "not applicable on any run of this family"),
        )
    for pid in properties:
        for family in families:
            if (pid, family) not in rows:
                rows[(pid, family)] = TableRow(pid, family, 0, 0, None, property_info(pid).units, "not_applicable",
                                               message="not applicable on any run of this family")
    # violated rows first, then the holding ones, then those never applicable
    order = {"violated": 0, "holds": 1}
    return tuple(sorted(rows.values(), key=lambda r: (order.get(r.status, 2), r.property, r.family)))


def _ran(summary: Mapping[str, Any]) -> tuple[list[Mapping[str, Any]], list[Mapping[str, Any]]]:
    """The cells of ``summary`` that ran, and those that did not (empty without ``cells``)."""
    cells = [c for c in summary.get("cells") or () if isinstance(c, dict)]
    idle = [c for c in cells if c.get("status") in ("not run", "not reachable")]
    return [c for c in cells if c not in idle], idle


def runs_breakdown(summary: Mapping[str, Any]) -> str:
    """``12 scenarios generated + 10 shrink runs + 2 confirmation runs`` (the
    kinds a campaign ran; '' for a summary that does not count them apart)."""
    if "shrink_runs" not in summary:
        return ""
    config = summary.get("config") or {}
    parts = [f"{summary.get('scenarios_generated')} scenarios generated"]
    if config.get("shrink", True):
        parts.append(f"{summary.get('shrink_runs')} shrink runs")
    if config.get("confirm", True):
        parts.append(f"{summary.get('confirmation_runs')} confirmation runs")
    return " + ".join(parts)


def _fact(key: str, label: str, value: Any, text: str | None = None) -> Fact:
    return Fact(key, label, value, str(value) if text is None else text)


def _campaign_facts(summary: Mapping[str, Any], config: Mapping[str, Any], shards: Sequence[Mapping[str, Any]],
                    violations: Sequence[Violation]) -> list[Fact]:
    facts: list[Fact] = []
    controller = config.get("controller") or {}
    facts.append(_fact("controller", "Controller", controller, controller_text(controller)))
    ran, _ = _ran(summary)
    families = list(dict.fromkeys(c["family"] for c in ran)) if ran else list(config.get("families") or [])
    facts.append(_fact("families", "Scenario families", families, ", ".join(families) or "none"))
    engines = list(dict.fromkeys(c["engine"] for c in ran)) if ran else list(config.get("engines") or [])
    facts.append(_fact("engines", "Search engines", engines, ", ".join(engines) or "none"))
    props = list(config.get("properties") or [])
    facts.append(_fact("properties", "Properties checked", props, ", ".join(props) or "n/a"))
    if "budget" in config:
        facts.append(_fact("budget", "Budget", config["budget"], f"{config['budget']} scenarios "
                           f"(shards of {config.get('shard_size', '?')})"))
    if "seed" in config:
        facts.append(_fact("seed", "Campaign seed", config["seed"]))
    seeds = [int(s["shard"]["seed"]) for s in shards if "seed" in s["shard"]]
    if seeds:
        facts.append(_fact("shard_seeds", "Shard seeds", seeds, compact_ints(seeds, 8)))
    steps = config.get("steps")
    if "steps" in config:
        facts.append(_fact("steps", "Steps per run", steps, "the scenario's max_steps" if steps is None
                           else f"{steps} control periods"))
    if "confirm" in config or "shrink" in config:
        facts.append(_fact("confirm", "Reference re-check", bool(config.get("confirm")),
                           "every counterexample re-run with the cvxpy reference" if config.get("confirm") else "off"))
        facts.append(_fact("shrink", "Shrinking", bool(config.get("shrink")), "on" if config.get("shrink") else "off"))
    shard_info = summary.get("shards")
    if isinstance(shard_info, dict):
        facts.append(_fact("shards", "Shards done", shard_info, f"{shard_info.get('done')} of {shard_info.get('total')}"))
    if "runs" in summary:
        kinds = runs_breakdown(summary)
        facts.append(_fact("runs", "Runs", summary["runs"], f"{summary['runs']}" + (f" ({kinds})" if kinds else "")))
    for key, label in (("scenarios_generated", "Scenarios generated"), ("violating_scenarios", "Violating scenarios"),
                       ("violating_runs", "Violating runs"), ("bounded_scenarios", "Bounded-horizon scenarios")):
        if key in summary and (key != "bounded_scenarios" or summary[key]):
            facts.append(_fact(key, label, summary[key]))
    faults = sum(1 for s in shards for r in s.get("runs", []) if r.get("error"))
    if shards:
        facts.append(_fact("faulted_runs", "Runs where the controller faulted", faults))
    worker = number(summary.get("worker_seconds"))
    if worker is not None:
        facts.append(_fact("worker_seconds", "Worker time", worker, f"{worker:.1f} s"))
    elapsed = number(summary.get("elapsed_s"))
    if elapsed is not None:
        facts.append(_fact("elapsed_s", "Wall time (last invocation)", elapsed, f"{elapsed:.1f} s"))
    rate = number(summary.get("scenarios_per_minute"))
    generated = number(summary.get("scenarios_generated"))
    if rate is not None:
        facts.append(_fact("scenarios_per_minute", "Throughput", rate, f"{rate:.1f} scenarios/minute (last invocation)"))
    elif worker and generated:
        rate = 60.0 * generated / worker
        facts.append(_fact("scenarios_per_minute", "Throughput", rate, f"{rate:.1f} scenarios per worker-minute"))
    labels = defaultdict(int)
    for v in violations:
        labels[v.label] += 1
    facts.append(_fact("counterexamples", "Counterexamples", dict(sorted(labels.items())),
                       f"{len(violations)}" + (" (" + ", ".join(f"{n} {k}" for k, n in sorted(labels.items())) + ")"
                                               if violations else "")))
    return facts


def _suites(rows: Sequence[TableRow], shards: Sequence[Mapping[str, Any]]) -> tuple[tuple[str, float], ...]:
    wall: dict[str, float] = defaultdict(float)
    for shard in shards:
        for run in shard.get("runs", []):
            wall[str(run.get("family", shard["shard"].get("family", "")))] += number(run.get("wall_time")) or 0.0
    families = sorted({r.family for r in rows} | set(wall))
    return tuple((f, wall.get(f, 0.0)) for f in families)


def load_campaign_like(directory: Path, summary: Mapping[str, Any], kind: str,
                       config: Mapping[str, Any] | None = None) -> Report:
    """A :class:`Report` from a campaign(-like) ``summary.json`` (see the module docstring)."""
    where = directory / "summary.json"
    config = dict(config if config is not None else summary.get("config") or {})
    shards = _read_shards(directory) if (directory / "shards").is_dir() else []
    notes: list[str] = []
    violations = []
    for entry in _list(summary, "counterexamples", where):
        if not isinstance(entry, dict):
            raise ResultFormatError(f"{where}: counterexamples: expected objects, got {entry!r}")
        violation, note = _violation(directory, entry, where)
        violations.append(violation)
        if note:
            notes.append(note)
    ran, idle = _ran(summary)
    table_families = sorted({str(r.get("family", "")) for r in _list(summary, "table", where) if isinstance(r, dict)})
    families = table_families if summary.get("cells") is not None else list(config.get("families") or table_families)
    rows = _rows(summary, violations, families, list(config.get("properties") or []), where)
    if idle:
        notes.append("not run (hidden from the tables): " + ", ".join(
            f"{c.get('family')} x {c.get('engine')} ({c.get('status')})" for c in idle))
    shard_info = summary.get("shards")
    if isinstance(shard_info, dict) and _int(shard_info.get("done")) < _int(shard_info.get("total")):
        reason = summary.get("stop_reason") or summary.get("status") or "interrupted"
        notes.append(f"the campaign is incomplete ({reason}): {shard_info.get('done')} of {shard_info.get('total')} "
                     "shards done; rerun the same search command to resume it")
    if _int(summary.get("unshrunk_violations")):
        notes.append(f"{summary['unshrunk_violations']} violating scenarios in unfinished shards are not yet shrunk "
                     "nor confirmed (no counterexample file yet)")
    facts = _campaign_facts(summary, config, shards, violations)
    for key, value in summary.items():  # campaign-like summaries: show their own scalar figures too
        if kind != "campaign" and key not in {"schema", "kind", "config", "table", "counterexamples"} \
                and not any(f.key == key for f in facts) and isinstance(value, (str, int, float, bool)):
            facts.append(_fact(key, key.replace("_", " ").capitalize(), value,
                               fmt_number(value) if isinstance(value, float) else None))
    title = {"campaign": "Falsification campaign"}.get(kind, f"{kind.capitalize()} results")
    return Report(kind=kind, directory=directory, title=f"{title}: {controller_text(config.get('controller'))}"
                  if config.get("controller") else title,
                  facts=tuple(facts), rows=rows, violations=tuple(violations), notes=tuple(notes),
                  suites=_suites(rows, shards))


class CampaignLoader:
    """``falsify search`` campaign directories."""

    kind = "campaign"

    def detect(self, directory: Path) -> bool:
        if (directory / "campaign.json").is_file():
            return True
        summary = read_summary(directory)
        return summary is not None and summary.get("schema") == CAMPAIGN_SUMMARY_SCHEMA

    def load(self, directory: Path) -> Report:
        summary = read_summary(directory)
        if summary is None:
            raise ResultFormatError(f"{directory / 'summary.json'}: missing: the campaign has not been aggregated "
                                    "(interrupted?); rerun the same search command to finish it")
        config = summary.get("config")
        if not isinstance(config, dict) and (directory / "campaign.json").is_file():
            config = read_json(directory / "campaign.json")
        if not isinstance(config, dict):
            raise ResultFormatError(f"{directory / 'summary.json'}: config: missing (and no campaign.json)")
        return load_campaign_like(directory, summary, "campaign", config)


class SummaryLoader:
    """Campaign-like directories whose ``summary.json`` names its ``kind`` (e.g. ``gate``)."""

    kind = "campaign-like"

    def detect(self, directory: Path) -> bool:
        summary = read_summary(directory)
        return summary is not None and isinstance(summary.get("kind"), str) and isinstance(summary.get("table"), list)

    def load(self, directory: Path) -> Report:
        summary = read_summary(directory)
        if summary is None:  # pragma: no cover - detect() said so
            raise ResultFormatError(f"{directory / 'summary.json'}: missing")
        kind = summary.get("kind")
        if not isinstance(kind, str) or not kind:
            raise ResultFormatError(f"{directory / 'summary.json'}: kind: expected a non-empty string, got {kind!r}")
        return load_campaign_like(directory, summary, kind)


def campaign_summary_text(summary: Mapping[str, Any]) -> str:
    """The summary ``falsify search`` prints at its end, from its ``summary.json`` (``campaign-summary/1``)."""
    cfg = summary["config"]
    ran = [c for c in summary["cells"] if c["status"] not in ("not run", "not reachable")]
    lines = [
        f"campaign: {cfg['controller']['kind']}"
        + (f"[{cfg['controller']['solver']}]" if cfg["controller"].get("solver") else "")
        + f", seed {cfg['seed']}, {summary['status']}"
        + (f" ({summary['stop_reason']})" if summary.get("stop_reason") else ""),
        "cells: " + "; ".join(f"{c['family']} x {c['engine']} {c['scenarios_generated']}/{c['scenarios_planned']}"
                              + ("" if c["status"] == "done" else f" ({c['status']})") for c in ran),
    ]
    unreachable = [f"{c['family']} x {c['engine']}" for c in summary["cells"] if c["status"] == "not reachable"]
    if unreachable:
        lines.append(f"not reachable with this budget: {', '.join(unreachable)}")
    waiting = sum(c["status"] == "not run" for c in summary["cells"])
    if waiting:
        lines.append(f"not run yet: {waiting} of {len(summary['cells'])} cells")
    lines.append(f"shards {summary['shards']['done']}/{summary['shards']['total']}, "
                 f"{summary['runs']} runs: {runs_breakdown(summary)}; violating scenarios {summary['violating_scenarios']}"
                 + (f", bounded horizon {summary['bounded_scenarios']}" if summary.get("bounded_scenarios") else ""))
    if summary.get("unshrunk_violations"):
        lines.append(f"{summary['unshrunk_violations']} violating scenarios in unfinished shards: rerun the same "
                     "command to shrink and confirm them")
    if summary.get("scenarios_per_minute"):
        lines.append(f"throughput {summary['scenarios_per_minute']:.1f} scenarios/minute "
                     f"({duration_text(summary['elapsed_s'])} this invocation)")
    violated = [r for r in summary["table"] if r["violations"]]
    if violated:
        lines.append(f"{'property':<26} {'family':<18} {'scen.':>5} {'viol.':>5} {'min margin':>11}  counterexamples")
        for r in violated:
            margin = "n/a" if r["min_margin"] is None else f"{r['min_margin']:.4g}"
            lines.append(f"{r['property']:<26} {r['family']:<18} {r['runs']:>5} {r['violations']:>5} {margin:>11}  "
                         f"{', '.join(r['counterexamples']) or '-'}")
    if summary["counterexamples"]:
        lines.append("counterexamples:")
        for c in summary["counterexamples"]:
            premises = [p["detail"] for p in c.get("premises", ())]
            note = f"; breaks premises of the paper: {'; '.join(premises)}" if premises else ""
            note += f"; {len(c['duplicates'])} near-duplicates merged" if c.get("duplicates") else ""
            lines.append(f"  {c['file']}  {c['property']} margin {float(c['margin']):.4g} [{c['label']}] "
                         f"{c['agents']} agents, {c['obstacles']} obstacles{note}")
    else:
        lines.append("no counterexample file yet" if summary.get("unshrunk_violations") else "no counterexample found")
    return "\n".join(lines)
