"""``report.html``: the report as one self-contained HTML file.

No external resource of any kind: the style sheet is inline, there is no
script, and every figure is embedded as a base64 PNG data URI, so the file
opens offline and can be archived or attached to a CI run on its own.
"""

from __future__ import annotations

import base64
import struct
from html import escape

from .content import (Table, overview_heading, parameter_table, replay_heading, summary_heading, summary_table,
                      verdict_sentence, violation_fields, violations_heading)
from .figures import RUN_SECTION, ReportFigures
from .model import Figure, Report

__all__ = ["render_html", "section_anchor"]

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; font-size: 15px;
       line-height: 1.45; color: #1d1d1f; max-width: 1240px; margin: 1.5em auto; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.3em; border-bottom: 2px solid #ddd; padding-bottom: 0.2em; margin-top: 1.8em; }
h3 { font-size: 1.12em; margin: 0 0 0.5em 0; }
p.verdict { font-size: 1.1em; font-weight: 600; padding: 0.6em 0.8em; border-radius: 6px; }
p.verdict.bad { background: #fdecea; border-left: 5px solid #d62728; }
p.verdict.good { background: #eaf6ec; border-left: 5px solid #2ca02c; }
p.note { background: #fff8e1; border-left: 4px solid #f0b400; padding: 0.4em 0.7em; }
table { border-collapse: collapse; margin: 0.4em 0 1em 0; font-size: 0.93em; }
th, td { border: 1px solid #d0d0d0; padding: 0.25em 0.55em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr.violated td { background: #fdecea; }
tr.not_applicable td { color: #777; }
table.facts th { width: 15em; font-weight: 600; background: #f7f7f7; }
code, pre { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; font-size: 0.9em; }
pre { background: #f4f4f4; padding: 0.6em 0.8em; border-radius: 5px; overflow-x: auto; white-space: pre-wrap;
      word-break: break-all; }
section.violation { border: 1px solid #ddd; border-left: 5px solid #d62728; border-radius: 6px; padding: 0.9em 1.1em;
                    margin: 1.2em 0; }
div.columns { display: flex; flex-wrap: wrap; gap: 1.2em; align-items: flex-start; }
div.figures { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
figure { margin: 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #e0e0e0; }
figcaption { font-size: 0.88em; color: #555; }
nav ol { columns: 2; font-size: 0.92em; }
"""


def section_anchor(section_id: str) -> str:
    """The HTML id of a section (``v-`` + the id with only safe characters)."""
    return "v-" + "".join(c if c.isalnum() or c in "-_." else "_" for c in section_id)


def _png_size(png: bytes) -> tuple[int, int] | None:
    if png[:8] != b"\x89PNG\r\n\x1a\n" or len(png) < 24:
        return None
    return struct.unpack(">II", png[16:24])


def _figure(fig: Figure) -> str:
    data = base64.b64encode(fig.png).decode("ascii")
    size = _png_size(fig.png)
    dims = f' width="{size[0]}" height="{size[1]}"' if size else ""
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{escape(fig.alt)}"{dims}>'
            f"<figcaption>{escape(fig.title)}</figcaption></figure>")


def _figures(figures: ReportFigures, section: str) -> str:
    figs = figures.of(section)
    return f'<div class="figures">{"".join(_figure(f) for f in figs)}</div>' if figs else ""


def _table(table: Table, *, link: bool = False, numeric: tuple[int, ...] = ()) -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in table.header)
    body = []
    for n, row in enumerate(table.rows):
        status = table.status[n] if n < len(table.status) else ""
        cells = []
        for c, text in enumerate(row):
            cls = ' class="num"' if c in numeric else ""
            content = escape(text)
            if link and c == 0 and n < len(table.links) and table.links[n]:
                content += " " + " ".join(f'<a href="#{section_anchor(sid)}">[{k + 1}]</a>'
                                          for k, sid in enumerate(table.links[n]))
            cells.append(f"<td{cls}>{content}</td>")
        body.append(f'<tr class="{escape(status)}">{"".join(cells)}</tr>')
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _facts(pairs) -> str:
    rows = "".join(f"<tr><th>{escape(k)}</th><td>{escape(v)}</td></tr>" for k, v in pairs)
    return f'<table class="facts">{rows}</table>'


def render_html(report: Report, figures: ReportFigures) -> str:
    """The self-contained HTML text of ``report``.

    Parameters
    ----------
    report : Report
    figures : ReportFigures

    Returns
    -------
    str
    """
    bad = bool(report.violations) or any(r.violations for r in report.rows)
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           '<meta name="viewport" content="width=device-width, initial-scale=1">',
           f"<title>{escape(report.title)}</title><style>{_CSS}</style></head><body>",
           f"<h1>{escape(report.title)}</h1>",
           f'<p class="verdict {"bad" if bad else "good"}">{escape(verdict_sentence(report))}</p>']
    out += [f'<p class="note">{escape(note)}</p>' for note in report.notes + figures.notes]
    if report.violations:
        items = "".join(f'<li><a href="#{section_anchor(v.id)}">{escape(v.property)}</a>'
                        + (f" <code>{escape(v.id)}</code>" if v.id != v.property else "") + "</li>"
                        for v in report.violations)
        out.append(f"<nav><strong>{escape(violations_heading(report))}:</strong><ol>{items}</ol></nav>")
    out += [f"<h2>{escape(overview_heading(report))}</h2>", _facts((f.label, f.text) for f in report.facts)]
    out.append(f"<h2>{escape(summary_heading(report)).replace(' x ', ' &times; ')}</h2>")
    if report.rows:
        numeric = {"trace": (), "gate": (2, 3)}.get(report.kind, (2, 3, 4, 5))
        out.append(_table(summary_table(report), link=True, numeric=numeric))
        out.append("<p>Margins are signed robustness values: negative exactly when the property is violated "
                   "(units per property; see <code>docs/properties.md</code>).</p>")
    else:
        out.append("<p>No results recorded.</p>")
    if report.kind == "trace":
        out.append(_figures(figures, RUN_SECTION))
    out.append(f"<h2>{escape(violations_heading(report))}</h2>")
    if not report.violations:
        out.append("<p>None.</p>")
    for n, v in enumerate(report.violations, 1):
        parts = [f'<section class="violation" id="{section_anchor(v.id)}">',
                 f"<h3>{n}. {escape(v.property)}"
                 + (f" &mdash; <code>{escape(v.id)}</code>" if v.id != v.property else "") + "</h3>",
                 '<div class="columns">', _facts(violation_fields(v))]
        if v.params:
            parts.append("<div><strong>Parameters</strong>" + _table(parameter_table(v.params), numeric=(2,)) + "</div>")
        parts.append("</div>")
        if v.replay:
            parts.append(f"<p><strong>{escape(replay_heading(report))}</strong></p>"
                         f"<pre><code>{escape(v.replay)}</code></pre>")
        parts.append(_figures(figures, v.id))
        parts.append("</section>")
        out.append("".join(parts))
    out.append("</body></html>")
    return "\n".join(out) + "\n"
