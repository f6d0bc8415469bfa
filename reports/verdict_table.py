"""The text ``falsify simulate`` and ``falsify check`` print: the verdicts of one trace as a table.

Rendering only: the verdicts are ``properties.Verdict`` records, computed by
``falsify.verdicts`` (or read back from a ``summary.json``); nothing here
evaluates a property.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping

import properties

__all__ = ["render_table", "render_run"]


def _fmt(value: Any) -> str:
    return "n/a" if value is None else f"{value:.4g}"


def _margin(v: properties.Verdict) -> str:
    if not v.applicable:
        return "-"
    if math.isinf(v.margin):
        return "+inf" if v.margin > 0 else "-inf"
    return f"{v.margin:.6g}"


def render_table(verdicts: Iterable[properties.Verdict], *, gate: Iterable[str] | None = None) -> str:
    """A plain-text table: property, verdict, margin (units), where; then one line per violation.

    Parameters
    ----------
    verdicts : iterable of properties.Verdict
    gate : iterable of str, optional
        Property ids that decide the exit code: marked ``*`` in the table,
        with a closing line saying so.

    Returns
    -------
    str
        The table, without a final newline.
    """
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


def render_run(verdicts: Any, summary: Mapping[str, Any]) -> str:
    """What ``falsify simulate`` prints of a run: its headline figures, the verdict table and the outcome.

    Parameters
    ----------
    verdicts : falsify.verdicts.Verdicts
        The verdicts of the trace (``verdicts``), the ids that decide the
        exit code (``gate``) and the violated ones among them (``failures``).
    summary : mapping
        The trace's ``summary.json``: scenario, agents, steps, duration,
        controller, solver, reading selection and the headline figures.

    Returns
    -------
    str
        The lines, without a final newline.
    """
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
        render_table(verdicts.verdicts, gate=verdicts.gate),
        "",
    ]
    if verdicts.failures:
        lines.append("run fails: " + ", ".join(v.property_id for v in verdicts.failures) + " violated")
    else:
        lines.append("run passes: no violation of " + ", ".join(verdicts.gate))
    return "\n".join(lines)
