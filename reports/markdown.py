"""``report.md``: the report in Markdown, the figures linked as PNG files.

Markdown viewers (GitHub, GitLab, IDEs) do not show data-URI images
reliably, so the Markdown report links the PNG files written beside it
(``report-figures/``); ``report.html`` is the self-contained one.
"""

from __future__ import annotations

from .content import (Table, overview_heading, parameter_table, replay_heading, summary_heading, summary_table,
                      verdict_sentence, violation_fields, violations_heading)
from .figures import RUN_SECTION, ReportFigures
from .model import Report

__all__ = ["render_markdown"]


def _cell(text: str) -> str:
    return str(text).replace("\\", "\\\\").replace("|", "\\|").replace("\n", " ")


def _table(table: Table) -> list[str]:
    lines = ["| " + " | ".join(_cell(h) for h in table.header) + " |",
             "|" + "|".join("---" for _ in table.header) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in table.rows]
    return lines


def _figures(figures: ReportFigures, section: str, figures_dir: str) -> list[str]:
    lines = []
    for fig in figures.of(section):
        lines += [f"![{_cell(fig.alt)}]({figures_dir}/{fig.name})", "", f"*{fig.title}*", ""]
    return lines


def render_markdown(report: Report, figures: ReportFigures, *, figures_dir: str = "report-figures") -> str:
    """The Markdown text of ``report``.

    Parameters
    ----------
    report : Report
    figures : ReportFigures
    figures_dir : str
        Directory of the PNG files, relative to the report.

    Returns
    -------
    str
    """
    out = [f"# {report.title}", "", f"**{verdict_sentence(report)}**", ""]
    for note in report.notes + figures.notes:
        out += [f"> Note: {note}", ""]
    out += [f"## {overview_heading(report)}", "", "| | |", "|---|---|"]
    out += [f"| {_cell(f.label)} | {_cell(f.text)} |" for f in report.facts]
    out += ["", f"## {summary_heading(report)}", ""]
    if report.rows:
        out += _table(summary_table(report))
        out.append("")
        out.append("Margins are signed robustness values: negative exactly when the property is violated "
                   "(units per property; see docs/properties.md).")
    else:
        out.append("No results recorded.")
    out.append("")
    if report.kind == "trace":
        out += _figures(figures, RUN_SECTION, figures_dir)
    out += [f"## {violations_heading(report)}", ""]
    if not report.violations:
        out += ["None.", ""]
    for n, v in enumerate(report.violations, 1):
        out += [f"### {n}. {v.property}" + (f" — `{v.id}`" if v.id != v.property else ""), "", "| | |", "|---|---|"]
        out += [f"| {_cell(label)} | {_cell(text)} |" for label, text in violation_fields(v)]
        out.append("")
        if v.params:
            out += ["**Parameters**", ""] + _table(parameter_table(v.params)) + [""]
        if v.replay:
            out += [f"**{replay_heading(report)}**", "", "```sh", v.replay, "```", ""]
        out += _figures(figures, v.id, figures_dir)
    return "\n".join(out).rstrip() + "\n"
