"""What the Markdown and HTML reports say, as plain text cells: one place
for the wording, two layouts (``markdown`` and ``html``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from .model import Report, TableRow, Violation
from .text import agents_text, fmt_margin, fmt_number, label_text, semantics_text, where_text

__all__ = ["Table", "verdict_sentence", "summary_table", "violation_fields", "parameter_table", "overview_heading",
           "violations_heading", "summary_heading", "replay_heading", "PARAMETERS"]

# Scenario parameters (scenario/1 params): symbol in the paper and units.
PARAMETERS = {
    "dt": ("dt", "s", "sampling period (input held constant)"),
    "sensing_radius": ("R_s", "m", "sensing / communication radius"),
    "safety_distance": ("d_m", "m", "safety distance (agents keep 2 d_m, obstacles d_m)"),
    "v_max": ("v_max", "m/s", "speed bound"),
    "omega_max": ("omega_max", "rad/s", "turn-rate bound"),
    "u_min": ("u_min", "m/s", "mean-speed threshold of Algorithm 1"),
    "d_min": ("d_min", "m", "distance to goal beyond which temporary goals are given"),
    "goal_tolerance": ("", "m", "goal reached within this distance"),
    "max_steps": ("", "steps", "default simulation length"),
}


@dataclass(frozen=True)
class Table:
    """A table of text cells.

    Attributes
    ----------
    header : tuple of str
    rows : tuple of tuple of str
    status : tuple of str
        Per row: ``violated``, ``holds`` or ``not_applicable`` (for styling).
    links : tuple of tuple of str
        Per row: ids of the sections the row refers to.
    """

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    status: tuple[str, ...] = ()
    links: tuple[tuple[str, ...], ...] = ()


def _reference_cell(row: TableRow) -> str:
    if not row.violations:
        return "-"
    return ", ".join(row.labels) if row.labels else "no counterexample file"


def summary_table(report: Report) -> Table:
    """Property x family: runs, violations, smallest margin, reference labels."""
    if report.kind == "gate" and not any(r.labels for r in report.rows):
        header = ("check", "case", "findings", "smallest margin", "detail")
        rows = tuple((r.family, r.property, str(r.violations) if r.status != "not_applicable" else "-",
                      fmt_margin(r.min_margin, r.units) if r.min_margin is not None else "-", r.message)
                     for r in report.rows)
    elif report.kind == "trace":
        header = ("property", "verdict", "margin", "detail")
        rows = tuple((r.property, r.status.replace("_", " ").upper(), fmt_margin(r.min_margin, r.units), r.message)
                     for r in report.rows)
    else:
        header = ("property", "scenario family", "runs", "violations", "smallest margin", "counterexamples",
                  "reference")
        rows = tuple((r.property, r.family, str(r.runs), str(r.violations),
                      fmt_margin(r.min_margin, r.units) if r.status != "not_applicable" else "not applicable",
                      str(len(r.counterexamples)), _reference_cell(r)) for r in report.rows)
    return Table(header, rows, tuple(r.status for r in report.rows), tuple(r.counterexamples for r in report.rows))


def verdict_sentence(report: Report) -> str:
    """The report's conclusion in one sentence."""
    if report.kind == "trace":
        applicable = [r for r in report.rows if r.status != "not_applicable"]
        if not report.rows:
            return "No property verdicts are recorded for this trace."
        if report.violations:
            return (f"{len(report.violations)} of {len(applicable)} applicable properties are violated: "
                    + ", ".join(v.property for v in report.violations) + ".")
        return f"All {len(applicable)} applicable properties hold ({len(report.rows) - len(applicable)} not applicable)."
    result = report.fact("result")
    if report.kind == "gate" and result is not None:
        failed = sorted({r.family for r in report.rows if r.violations})
        if result.value:
            return f"Gate PASSED: no finding in {len(report.rows)} check case(s)."
        return (f"Gate FAILED: {len(report.violations)} finding(s) in " + ", ".join(failed) + "."
                if failed else "Gate FAILED.")
    runs = report.fact("runs")
    families = report.fact("families")
    props = {r.property for r in report.rows}
    where = f"{runs.value if runs else '?'} runs" + (f" on {families.text}" if families else "")
    if not report.violations:
        violated = sum(r.violations for r in report.rows)
        if violated:
            return (f"{violated} property violations in {where}, but no counterexample file was written "
                    "(see the table).")
        return f"No violation found: {where}, none violated any of the {len(props)} properties checked."
    labels: dict[str, int] = {}
    for v in report.violations:
        labels[v.label or "unchecked"] = labels.get(v.label or "unchecked", 0) + 1
    kinds = ", ".join(f"{n} {label}" for label, n in sorted(labels.items()))
    violated_props = sorted({v.property for v in report.violations})
    return (f"{len(report.violations)} counterexample(s) ({kinds}) in {where}, violating "
            + ", ".join(violated_props) + ".")


def summary_heading(report: Report) -> str:
    return {"trace": "Summary by property", "gate": "Summary: check x case"}.get(
        report.kind, "Summary: property x scenario family")


def replay_heading(report: Report) -> str:
    return "Replay" if report.kind == "campaign" else "Reproduce"


def overview_heading(report: Report) -> str:
    return {"trace": "The run", "gate": "What was gated"}.get(report.kind, "What was tried")


def violations_heading(report: Report) -> str:
    return {"trace": "Violations", "gate": "Findings"}.get(report.kind, "Counterexamples")


def _reference_text(v: Violation) -> str:
    text = label_text(v.label) if v.label else "-"
    ref = v.reference or {}
    if ref:
        extra = []
        conformance = ref.get("conformance")
        if isinstance(conformance, dict) and conformance.get("summary"):
            extra.append(str(conformance["summary"]))
        if ref.get("solver"):
            extra.append(f"reference solver {ref['solver']}")
        elif v.label in ("confirmed", "divergence"):
            extra.append("a controller without a QP is its own reference")
        if "violated" in ref:
            own = "also violates it" if ref.get("violated") else "follows another branch and keeps it"
            extra.append(f"the reference's own closed loop {own} (margin {fmt_margin(ref.get('margin'), v.units)})")
        if ref.get("error"):
            extra.append(f"error: {ref['error']}")
        if extra:
            text += " (" + "; ".join(extra) + ")"
    return text


def violation_fields(v: Violation) -> tuple[tuple[str, str], ...]:
    """The facts of one violation section, as (label, text) pairs."""
    fields: list[tuple[str, str]] = [
        ("property", f"{v.property}: {v.title}" if v.title != v.property else v.property),
        ("margin", fmt_margin(v.margin, v.units) + (" (negative = violated)" if v.margin is not None else "")),
        ("where", where_text(v.step, v.t, None)),
    ]
    if v.semantics:
        fields.append(("semantics", semantics_text(v.semantics)))
    if v.agents or not v.case:
        fields.append(("agents", agents_text(v.agents)))
    if v.case:
        fields.insert(1, ("case", f"{v.case} ({v.family} check)" if v.family else v.case))
    if v.obstacle is not None:
        fields.append(("obstacle", str(v.obstacle)))
    if v.group is not None:
        fields.append(("group", str(v.group)))
    if v.value is not None:
        unit = " m" if v.property.startswith("safety.") else ""
        fields.append(("value at the witness", fmt_number(v.value, 6) + unit))
    if v.note:
        fields.append(("detail", v.note))
    if v.label or v.reference:
        fields.append(("reference", _reference_text(v)))
    if v.engine:
        fields.append(("found by", f"{v.engine} engine on the {v.family or '?'} family"))
    if v.controller:
        from .campaigns import controller_text

        fields.append(("controller", controller_text(v.controller)))
    if v.n_agents:
        fields.append(("scenario", f"{v.n_agents} agents, {v.n_obstacles} obstacles"))
    if v.seed is not None:
        fields.append(("seed", str(v.seed)))
    if v.params or v.steps is not None:
        fields.append(("steps", "the scenario's max_steps" if v.steps is None else f"{v.steps} control periods"))
    others = [p for p in v.violated if p != v.property]
    if others:
        fields.append(("the same run also violates", ", ".join(others)))
    if v.file:
        fields.append(("counterexample file", v.file))
    if v.trace and v.trace != ".":
        fields.append(("trace directory", v.trace))
    return tuple(fields)


def parameter_table(params: Mapping[str, Any]) -> Table:
    """The scenario parameters with the paper's symbols and units."""
    rows = []
    for key, value in params.items():
        if key == "gains":
            text = ", ".join(f"{k} = {fmt_number(x, 6)}" for k, x in sorted((value or {}).items())) or "defaults"
            rows.append(("gains", "", text, "", "controller gains (docs/formalization.md)"))
            continue
        symbol, unit, meaning = PARAMETERS.get(key, ("", "", ""))
        rows.append((key, symbol, fmt_number(value, 6) if isinstance(value, (int, float)) else str(value), unit, meaning))
    return Table(("parameter", "symbol", "value", "units", "meaning"), tuple(rows))
