"""Loader of trace directories (``falsify simulate`` writes them, ``falsify
check`` records verdicts in them; ``docs/trace-format.md``).

The verdicts come from ``summary.json``'s ``properties`` object (id ->
verdict, margin, units, step, t, agents, semantics, witness, ...); a trace
that was never checked gets a report that says so.
"""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Any, Mapping

from .campaigns import controller_text, reading_flags
from .catalog import property_info
from .errors import ResultFormatError
from .loading import read_json, read_summary
from .model import Fact, Report, TableRow, Violation
from .text import fmt_number, number

__all__ = ["TraceLoader", "rerun_command"]


def rerun_command(directory: Path, summary: Mapping[str, Any]) -> str:
    """How to reproduce a trace's verdicts.

    ``falsify simulate DIR/scenario.json --controller C [--solver S] --steps K
    --seed S --out DIR-replay`` (which re-evaluates every property) when the
    summary says how the trace was made; otherwise ``falsify check DIR``.
    """
    where = directory.resolve()
    check = f"falsify check {shlex.quote(str(where))}"
    controller = summary.get("controller")
    if not isinstance(controller, str) or not controller:
        return check
    parts = ["falsify", "simulate", shlex.quote(str(where / "scenario.json")), "--controller", shlex.quote(controller)]
    if summary.get("solver"):
        parts += ["--solver", shlex.quote(str(summary["solver"]))]
    if isinstance(summary.get("steps"), int):
        parts += ["--steps", str(summary["steps"])]
    if isinstance(summary.get("seed"), int):
        parts += ["--seed", str(summary["seed"])]
    parts += reading_flags(summary.get("reading_selection"))
    parts += ["--out", shlex.quote(str(where.parent / f"{where.name}-replay"))]
    return " ".join(parts)


class TraceLoader:
    """Trace directories: ``scenario.json`` and ``states.csv`` (``summary.json`` optional)."""

    kind = "trace"

    def detect(self, directory: Path) -> bool:
        return (directory / "scenario.json").is_file() and (directory / "states.csv").is_file()

    def load(self, directory: Path) -> Report:
        scenario = read_json(directory / "scenario.json")
        if not isinstance(scenario, dict):
            raise ResultFormatError(f"{directory / 'scenario.json'}: expected a JSON object")
        summary = read_summary(directory) or {}
        name = str(scenario.get("name") or summary.get("scenario") or directory.name)
        params = dict(scenario.get("params") or {})
        agents = scenario.get("agents") or []
        obstacles = scenario.get("obstacles") or []
        stored = summary.get("properties")
        if stored is not None and not isinstance(stored, dict):
            raise ResultFormatError(f"{directory / 'summary.json'}: properties: expected an object")
        stored = stored or {}
        command = rerun_command(directory, summary)
        controller = {"kind": summary["controller"], "solver": summary.get("solver"),
                      "readings": summary.get("reading_selection") or {}} \
            if isinstance(summary.get("controller"), str) else {}
        rows, violations = [], []
        for pid, entry in stored.items():
            if not isinstance(entry, dict):
                raise ResultFormatError(f"{directory / 'summary.json'}: properties.{pid}: expected an object")
            info = property_info(pid)
            units = str(entry.get("units") or info.units)
            verdict = str(entry.get("verdict", ""))
            margin = number(entry.get("margin"))
            rows.append(TableRow(
                property=pid, family=name, runs=0 if verdict == "not_applicable" else 1,
                violations=int(verdict == "violated"), min_margin=margin, units=units, status=verdict,
                counterexamples=(pid,) if verdict == "violated" else (), message=str(entry.get("message", "")),
            ))
            if verdict != "violated":
                continue
            witness = entry.get("witness") or {}
            violations.append(Violation(
                id=pid, property=pid, title=info.heading, margin=margin, units=units,
                step=entry.get("step", witness.get("step")), t=number(entry.get("t", witness.get("t"))),
                agents=tuple(int(a) for a in entry.get("agents") or witness.get("agents") or ()),
                obstacle=entry.get("obstacle", witness.get("obstacle")), group=entry.get("group", witness.get("group")),
                value=number(entry.get("value", witness.get("value"))),
                semantics=entry.get("semantics", witness.get("semantics")),
                note=str(entry.get("message") or witness.get("note") or ""),
                controller=controller, seed=summary.get("seed"), steps=summary.get("steps"), params=params,
                n_agents=len(agents), n_obstacles=len(obstacles),
                violated=tuple(p for p, e in stored.items() if isinstance(e, dict) and e.get("verdict") == "violated"),
                trace=".", replay=command,
            ))
        notes = []
        if not stored:
            notes.append("summary.json records no property verdicts: run `falsify check` on this directory first")
        facts = [
            Fact("scenario", "Scenario", name, name),
            Fact("agents", "Agents", len(agents), f"{len(agents)} in {len({a.get('group', 0) for a in agents})} group(s)"),
            Fact("obstacles", "Obstacles", len(obstacles), str(len(obstacles))),
        ]
        if controller:
            facts.append(Fact("controller", "Controller", controller, controller_text(controller)))
        for key, label, unit in (("seed", "Seed", ""), ("steps", "Steps", " control periods"),
                                 ("duration_s", "Duration", " s"), ("agents_at_goal", "Agents at goal", ""),
                                 ("min_agent_distance", "Min inter-agent distance (samples)", " m"),
                                 ("min_obstacle_distance", "Min obstacle distance (samples)", " m"),
                                 ("min_lambda2", "Min lambda2 (samples)", ""),
                                 ("ms_per_agent_step", "Controller time", " ms per agent-step")):
            if key in summary:
                value = summary[key]
                text = fmt_number(value) if isinstance(value, float) or value is None else str(value)
                if key == "agents_at_goal":
                    text += f" of {len(agents)}"
                facts.append(Fact(key, label, value, text + (unit if text != "n/a" else "")))
        if isinstance(summary.get("gate"), list):
            facts.append(Fact("gate", "Exit-code gate", summary["gate"], ", ".join(map(str, summary["gate"]))))
        facts.append(Fact("command", "Reproduce", command, command))
        return Report(kind="trace", directory=directory, title=f"Trace: {name}" + (
            f" with {controller_text(controller)}" if controller else ""), facts=tuple(facts), rows=tuple(rows),
            violations=tuple(violations), notes=tuple(notes), suites=((name, 0.0),))
