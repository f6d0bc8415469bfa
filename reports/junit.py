"""``junit.xml``: the results as JUnit XML, for CI systems.

The dialect is the one Jenkins, GitLab, GitHub Actions reporters and Azure
read (the Jenkins/Ant schema, ``junit-4.xsd``): ``testsuites`` >
``testsuite`` (one per scenario family, or the scenario of a trace) >
``testcase`` (one per property, ``classname`` = family, ``name`` = property)
with a ``failure`` when a run violated it (message: how many, the smallest
margin; text: each counterexample with its replay command), an ``error``
for controller faults, and ``skipped`` when the property was not applicable
on any run of its family (families a campaign did not run have no suite:
the report's notes name them). That schema allows
``skipped`` counts on ``testsuite`` only and text (no attributes) inside
``skipped``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections import defaultdict

from .model import Report, TableRow, Violation
from .text import agents_text, fmt_margin, label_text, semantics_text, where_text

__all__ = ["render_junit", "FAULT_PROPERTY"]

FAULT_PROPERTY = "controller.fault"


def _time(seconds: float) -> str:
    return f"{max(seconds, 0.0):.3f}"


def _describe(v: Violation) -> str:
    lines = [f"{v.id}: margin {fmt_margin(v.margin, v.units)}; {where_text(v.step, v.t, None)}; "
             f"agents {agents_text(v.agents)}; {semantics_text(v.semantics)}"]
    if v.label:
        lines.append(f"  {label_text(v.label)}")
    if v.note:
        lines.append(f"  {v.note}")
    if v.replay:
        lines.append(f"  replay: {v.replay}")
    return "\n".join(lines)


def _message(row: TableRow, kind: str) -> str:
    if kind == "gate" and not row.labels:
        return f"{row.family} failed on {row.property}: {row.message}"
    if kind == "trace":
        return f"{row.property} violated, margin {fmt_margin(row.min_margin, row.units)}: {row.message}"
    runs = "generated scenarios" if kind == "campaign" else "runs"
    return (f"{row.violations} of {row.runs} {runs} violate {row.property}; smallest margin "
            f"{fmt_margin(row.min_margin, row.units)}")


def render_junit(report: Report) -> str:
    """The JUnit XML text of ``report``.

    Parameters
    ----------
    report : Report

    Returns
    -------
    str
    """
    by_id = {v.id: v for v in report.violations}
    families: dict[str, list[TableRow]] = defaultdict(list)
    for row in report.rows:
        families[row.family].append(row)
    wall = dict(report.suites)
    root = ET.Element("testsuites", name=report.title)
    totals = {"tests": 0, "failures": 0, "errors": 0, "time": 0.0}
    names = list(dict.fromkeys([r.family for r in report.rows] + list(wall)))
    for family in (names if report.kind == "gate" else sorted(names)):
        rows = families.get(family, [])
        suite_time = wall.get(family, 0.0)
        suite = ET.SubElement(root, "testsuite", name=family)
        counts = {"tests": len(rows), "failures": 0, "errors": 0, "skipped": 0}
        props = ET.SubElement(suite, "properties")
        for fact in report.facts:
            if fact.key in ("controller", "seed", "budget", "engines", "steps", "scenario", "command"):
                ET.SubElement(props, "property", name=fact.key, value=fact.text)
        ET.SubElement(props, "property", name="kind", value=report.kind)
        share = suite_time / len(rows) if rows else 0.0
        for row in rows:
            case = ET.SubElement(suite, "testcase", classname=family, name=row.property, time=_time(share))
            if row.status == "not_applicable" or (row.runs == 0 and not row.violations):
                skipped = ET.SubElement(case, "skipped")
                skipped.text = row.message or "not applicable"
                counts["skipped"] += 1
            elif row.violations:
                tag = "error" if row.property == FAULT_PROPERTY else "failure"
                kinds = sorted({by_id[sid].property for sid in row.counterexamples if sid in by_id})
                element = ET.SubElement(case, tag, message=_message(row, report.kind),
                                        type=row.property if report.kind != "gate" or not kinds else ",".join(kinds))
                described = [_describe(by_id[sid]) for sid in row.counterexamples if sid in by_id]
                element.text = "\n".join(described) if described else _message(row, report.kind)
                counts["errors" if tag == "error" else "failures"] += 1
        if not len(props):
            suite.remove(props)
        for key, value in counts.items():
            suite.set(key, str(value))
        suite.set("time", _time(suite_time))
        for key in ("tests", "failures", "errors"):
            totals[key] += counts[key]
        totals["time"] += suite_time
    for key in ("tests", "failures", "errors"):
        root.set(key, str(totals[key]))
    root.set("time", _time(totals["time"]))
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
