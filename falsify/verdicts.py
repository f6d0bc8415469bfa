"""Verdicts of a trace as ``simulate`` and ``check`` print and record them.

Every applicable property of :mod:`properties` is evaluated (at and between
samples); ``simulate``'s exit code is decided by a *gate*, a selection of
property ids (by default Problem 1.1 and 1.2: safety and connectivity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

import properties
import reference

__all__ = ["DEFAULT_GATE", "Verdicts", "trace_verdicts", "render_table", "summary_entries", "merged_summary_fields"]

# Problem 1.1 (safety) and 1.2 (connectivity), the guarantees a run must keep.
DEFAULT_GATE = ("safety", "connectivity")


@dataclass(frozen=True)
class Verdicts:
    """The property verdicts of one trace and the ids that decide the exit code.

    Attributes
    ----------
    verdicts : tuple of properties.Verdict
    gate : tuple of str
        Property ids whose violation makes the run fail.
    """

    verdicts: tuple[properties.Verdict, ...]
    gate: tuple[str, ...]

    @property
    def failures(self) -> tuple[properties.Verdict, ...]:
        """Violated verdicts within the gate."""
        return tuple(v for v in self.verdicts if v.violated and v.property_id in self.gate)

    @property
    def violated(self) -> bool:
        return bool(self.failures)

    def summary_fields(self) -> dict[str, Any]:
        """``properties``, ``violations`` and ``gate`` for ``summary.json``."""
        return {**merged_summary_fields({}, self.verdicts), "gate": list(self.gate)}

    def render(self, summary: Mapping[str, Any]) -> str:
        lines = [
            f"scenario            {summary['scenario']}  ({summary['agents']} agents, {summary['steps']} steps, "
            f"{summary['duration_s']:g} s)",
            f"controller          {summary['controller']}" + (f"  solver {summary['solver']}" if summary.get("solver") else ""),
            "readings            " + (", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                                for k, v in (summary.get("reading_selection") or {}).items())
                                      or "default set (none selected)"),
            f"agents at goal      {summary['agents_at_goal']}/{summary['agents']}",
            f"min agent distance  {_fmt(summary['min_agent_distance'])} m (at the samples)",
            f"min obstacle dist.  {_fmt(summary['min_obstacle_distance'])} m (at the samples)",
            f"min lambda2         {_fmt(summary['min_lambda2'])} (at the samples)",
            f"ms per agent-step   {_fmt(summary['ms_per_agent_step'])}",
            "",
            render_table(self.verdicts, gate=self.gate),
            "",
        ]
        if self.failures:
            lines.append("run fails: " + ", ".join(v.property_id for v in self.failures) + " violated")
        else:
            lines.append("run passes: no violation of " + ", ".join(self.gate))
        return "\n".join(lines)


def _fmt(value: Any) -> str:
    return "n/a" if value is None else f"{value:.4g}"


def _margin(v: properties.Verdict) -> str:
    if not v.applicable:
        return "-"
    if math.isinf(v.margin):
        return "+inf" if v.margin > 0 else "-inf"
    return f"{v.margin:.6g}"


def render_table(verdicts: Iterable[properties.Verdict], *, gate: Iterable[str] | None = None) -> str:
    """A plain-text table: property, verdict, margin (units), where; then one line per violation."""
    verdicts = tuple(verdicts)
    gated = set(gate or ())
    rows = [("property", "verdict", "margin", "units", "where")]
    for v in verdicts:
        name = v.property_id + (" *" if v.property_id in gated else "")
        where = v.witness.describe() if v.witness is not None else v.message if not v.applicable else ""
        rows.append((name, v.status.value.upper().replace("_", " "), _margin(v), v.units, where))
    widths = [max(len(r[c]) for r in rows) for c in range(4)]
    lines = []
    for r in rows:
        lines.append("  ".join((r[0].ljust(widths[0]), r[1].ljust(widths[1]), r[2].rjust(widths[2]),
                                r[3].ljust(widths[3]), r[4])).rstrip())
    violated = [v for v in verdicts if v.violated]
    if violated:
        lines.append("")
        lines.extend(f"{v.property_id}: {v.message}" for v in violated)
    if gated:
        lines.append("(* decides the exit code)")
    return "\n".join(lines)


def summary_entries(verdicts: Iterable[properties.Verdict]) -> dict[str, Any]:
    """The ``properties`` object of ``summary.json``: id -> verdict JSON."""
    return {v.property_id: v.to_json() for v in verdicts}


def merged_summary_fields(summary: Mapping[str, Any], verdicts: Iterable[properties.Verdict]) -> dict[str, Any]:
    """``properties`` (the stored ones updated with ``verdicts``) and ``violations``
    (``"id: message"`` of every stored violated property)."""
    stored = summary.get("properties")
    merged = dict(stored) if isinstance(stored, Mapping) else {}
    merged.update(summary_entries(verdicts))
    violations = [f"{pid}: {entry.get('message', '')}" for pid, entry in merged.items()
                  if isinstance(entry, Mapping) and entry.get("verdict") == properties.Status.VIOLATED.value]
    return {"properties": merged, "violations": violations}


def trace_verdicts(trace: reference.Trace, *, gate: Iterable[str] = DEFAULT_GATE,
                   options: properties.Options | Mapping[str, Any] | None = None) -> Verdicts:
    """Every property on ``trace``; ``gate`` (selectors) decides ``violated``."""
    return Verdicts(properties.check_trace(trace, options=options), properties.select(list(gate)))
