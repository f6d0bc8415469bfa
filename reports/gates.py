"""Loader of regression-gate directories (``falsify gate``, ``summary.json``
with ``"kind": "gate"``, schema ``gate/1``).

A gate summary lists ``checks`` (corpus, differential, properties,
containment, ...), each with the ``cases`` it ran, its ``findings`` (what
the implementation got wrong: check, name -- a property id, a mismatch or
fault kind --, case, message, step, details) and ``known`` failures the
reference shares.  The table has one row per check and case (JUnit: one
test case each, ``classname`` = check); each finding gets a section.  A
gate summary in the campaign-like form (``table`` and ``counterexamples``)
is read like a campaign's.
"""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Any, Mapping

from reference import schemas

from .campaigns import load_campaign_like, reading_flags
from .catalog import property_info
from .errors import ResultFormatError
from .loading import read_summary
from .model import Fact, Report, TableRow, Violation
from .text import fmt_number, number

__all__ = ["GateLoader", "gate_command"]

GATE_SCHEMA = schemas.GATE


def gate_command(summary: Mapping[str, Any], directory: Path) -> str | None:
    """The ``falsify gate`` command line that reproduces ``summary`` (None when the target is unknown)."""
    target = summary.get("target") or {}
    options = summary.get("options") or {}
    kind = target.get("kind")
    parts = ["falsify", "gate"]
    flags = {"controller": "--controller", "solver": "--solver", "command": "--controller-cmd"}
    if kind in flags and target.get("name"):
        parts += [flags[kind], shlex.quote(str(target["name"]))]
    elif kind == "traces" and target.get("traces"):
        parts += ["--traces", *(shlex.quote(str(t)) for t in target["traces"])]
    else:
        return None
    for key, flag in (("budget", "--budget"), ("seed", "--seed"), ("reference_kind", "--reference"),
                      ("reference_solver", "--reference-solver"), ("tolerance", "--tolerance"),
                      ("step_timeout", "--step-timeout"), ("steps", "--steps")):
        if options.get(key) is not None:
            parts += [flag, shlex.quote(str(options[key]))]
    for family in options.get("families") or ():
        parts += ["--family", shlex.quote(str(family))]
    parts += reading_flags(options.get("reference_readings"))
    parts += ["--out", shlex.quote(str(directory.resolve()))]
    return " ".join(parts)


def _target_text(target: Mapping[str, Any]) -> str:
    kind = target.get("kind", "?")
    if kind == "traces":
        traces = target.get("traces") or []
        return f"recorded traces ({len(traces)}): " + ", ".join(Path(str(t)).name for t in traces)
    return f"{kind} {target.get('name', '')}".strip()


class GateLoader:
    """``falsify gate`` output directories."""

    kind = "gate"

    def detect(self, directory: Path) -> bool:
        summary = read_summary(directory)
        return summary is not None and (summary.get("kind") == "gate" or summary.get("schema") == GATE_SCHEMA)

    def load(self, directory: Path) -> Report:
        summary = read_summary(directory)
        where = directory / "summary.json"
        if summary is None:  # pragma: no cover - detect() said so
            raise ResultFormatError(f"{where}: missing")
        if "checks" not in summary and isinstance(summary.get("table"), list):
            return load_campaign_like(directory, summary, "gate")
        checks = summary.get("checks")
        if not isinstance(checks, list):
            raise ResultFormatError(f"{where}: checks: expected a list (schema {GATE_SCHEMA})")
        command = gate_command(summary, directory)
        rows: list[TableRow] = []
        violations: list[Violation] = []
        suites = []
        elapsed = number(summary.get("elapsed_s")) or 0.0
        for n, check in enumerate(checks):
            if not isinstance(check, dict) or not isinstance(check.get("name"), str):
                raise ResultFormatError(f"{where}: checks[{n}]: expected an object with a 'name'")
            name = check["name"]
            suites.append((name, elapsed / max(len(checks), 1)))
            findings = [f for f in check.get("findings") or () if isinstance(f, dict)]
            known = [f for f in check.get("known") or () if isinstance(f, dict)]
            cases = [str(c) for c in check.get("cases") or ()]
            for f in findings + known:
                if f.get("case") is not None and str(f["case"]) not in cases:
                    cases.append(str(f["case"]))
            if not cases:
                rows.append(TableRow("(no case)", name, 0, 0, None, "", "not_applicable",
                                     message=check.get("note") or "the check ran no case"))
            for case in cases:
                mine = [f for f in findings if str(f.get("case")) == case]
                shared = [f for f in known if str(f.get("case")) == case]
                ids = []
                for f in mine:
                    pid = str(f.get("name", "finding"))
                    info = property_info(pid)
                    vid = f"{name}-{len(violations) + 1}"
                    ids.append(vid)
                    details = f.get("details") if isinstance(f.get("details"), dict) else {}
                    violations.append(Violation(
                        id=vid, property=pid, title=info.heading, margin=number(details.get("margin")),
                        units=info.units, step=f.get("step"), note=str(f.get("message", "")), family=name,
                        case=case, replay=command,
                        agents=tuple(int(a) for a in ([details["agent"]] if isinstance(details.get("agent"), int)
                                                      else details.get("agents") or ())),
                    ))
                margins = [m for m in (number((f.get("details") or {}).get("margin")) for f in mine) if m is not None]
                message = "; ".join(f"{f.get('name')}: {f.get('message', '')}" for f in mine)
                if shared:
                    message += ("; " if message else "") + (f"{len(shared)} known failure(s) shared by the reference: "
                                                            + ", ".join(str(f.get("name")) for f in shared))
                if not message and check.get("note"):
                    message = str(check["note"])
                rows.append(TableRow(case, name, 1, len(mine), min(margins) if margins else None, "",
                                     "violated" if mine else "holds", counterexamples=tuple(ids), message=message))
        options = summary.get("options") or {}
        target = summary.get("target") or {}
        passed = bool(summary.get("passed"))
        facts = [Fact("result", "Result", passed, "PASSED" if passed else "FAILED"),
                 Fact("target", "Gated implementation", dict(target), _target_text(target))]
        if options.get("reference_kind"):
            facts.append(Fact("reference", "Reference", {"kind": options.get("reference_kind"),
                                                         "solver": options.get("reference_solver")},
                              f"{options.get('reference_kind')} (solver {options.get('reference_solver')})"))
        for key, label, unit in (("tolerance", "Control tolerance", " m/s, rad/s"), ("step_timeout", "Step time limit", " s"),
                                 ("budget", "Budget", " generated scenarios"), ("seed", "Seed", ""),
                                 ("steps", "Steps", " control periods")):
            if options.get(key) is not None:
                value = options[key]
                facts.append(Fact(key, label, value, (fmt_number(value) if isinstance(value, float) else str(value)) + unit))
        if options.get("families"):
            facts.append(Fact("families", "Scenario families", list(options["families"]), ", ".join(options["families"])))
        facts.append(Fact("checks", "Checks", [c.get("name") for c in checks],
                          ", ".join(f"{c.get('name')} ({str(c.get('verdict', '?')).upper()})" for c in checks)))
        facts.append(Fact("elapsed_s", "Wall time", elapsed, f"{elapsed:.1f} s"))
        if command:
            facts.append(Fact("command", "Reproduce", command, command))
        title = f"Regression gate: {_target_text(target)} — {'PASSED' if passed else 'FAILED'}"
        return Report(kind="gate", directory=directory, title=title, facts=tuple(facts), rows=tuple(rows),
                      violations=tuple(violations), suites=tuple(suites))
