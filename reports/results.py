"""``results.json``: the report for machines (``"schema": "report/1"``).

The same content as the Markdown and HTML reports -- overview facts, the
property x family table, one entry per violation with its replay command,
the figure files -- as JSON; :func:`report_from_json` reads it back into
the :class:`~reports.model.Report` it was written from (figures excepted:
their file names are listed, the images are the PNG files).

Margins follow the suite's JSON convention: +-infinity as ``"inf"`` /
``"-inf"``, NaN (not applicable) as ``null``.
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any, Mapping

from reference import schemas
from reference.json_numbers import json_value

from .content import verdict_sentence
from .errors import ResultFormatError
from .figures import ReportFigures
from .model import Fact, Report, TableRow, Violation
from .text import number

__all__ = ["SCHEMA", "report_to_json", "report_from_json"]

SCHEMA = schemas.REPORT
_FLOAT_FIELDS = {TableRow: {"min_margin"}, Violation: {"margin", "t", "value"}}


def _record(obj: Any) -> dict[str, Any]:
    return {f.name: json_value(getattr(obj, f.name)) for f in fields(obj)}


def report_to_json(report: Report, figures: ReportFigures | None = None, *,
                   figures_dir: str = "report-figures") -> dict[str, Any]:
    """The ``report/1`` object of ``report``.

    Parameters
    ----------
    report : Report
    figures : ReportFigures, optional
        Listed by file (relative to the report directory) and section.
    figures_dir : str

    Returns
    -------
    dict
    """
    return {
        "schema": SCHEMA,
        "kind": report.kind,
        "directory": str(report.directory),
        "title": report.title,
        "verdict": verdict_sentence(report),
        "violations_found": bool(report.violations) or any(r.violations for r in report.rows),
        "facts": [_record(f) for f in report.facts],
        "table": [_record(r) for r in report.rows],
        "violations": [_record(v) for v in report.violations],
        "notes": list(report.notes),
        "suites": [{"name": name, "time_s": json_value(float(t))} for name, t in report.suites],
        "figures": [] if figures is None else [
            {"file": f"{figures_dir}/{f.name}", "section": f.section, "title": f.title, "alt": f.alt}
            for f in figures.all],
    }


def _tuple(x: Any) -> tuple:
    return tuple(x or ())


def _from(cls: type, data: Any, where: str) -> Any:
    if not isinstance(data, Mapping):
        raise ResultFormatError(f"{where}: expected an object, got {data!r}")
    values = {}
    for f in fields(cls):
        if f.name not in data:
            continue
        value = data[f.name]
        if f.name in _FLOAT_FIELDS.get(cls, ()):
            value = number(value)
        elif f.name in ("agents",):
            value = tuple(int(a) for a in value or ())
        elif f.name in ("labels", "counterexamples", "violated"):
            value = tuple(str(v) for v in value or ())
        values[f.name] = value
    try:
        return cls(**values)
    except TypeError as exc:
        raise ResultFormatError(f"{where}: {exc}") from None


def report_from_json(data: Any) -> Report:
    """Read a ``report/1`` object back into a :class:`Report`.

    Raises
    ------
    ResultFormatError
        When ``data`` is not a ``report/1`` object.
    """
    if not isinstance(data, Mapping) or data.get("schema") != SCHEMA:
        got = data.get("schema") if isinstance(data, Mapping) else type(data).__name__
        raise ResultFormatError(f"results.json: schema: expected {SCHEMA!r}, got {got!r}")
    for key in ("kind", "directory", "title"):
        if not isinstance(data.get(key), str):
            raise ResultFormatError(f"results.json: {key}: expected a string")
    return Report(
        kind=data["kind"], directory=Path(data["directory"]), title=data["title"],
        facts=tuple(_from(Fact, f, f"results.json: facts[{n}]") for n, f in enumerate(data.get("facts") or ())),
        rows=tuple(_from(TableRow, r, f"results.json: table[{n}]") for n, r in enumerate(data.get("table") or ())),
        violations=tuple(_from(Violation, v, f"results.json: violations[{n}]")
                         for n, v in enumerate(data.get("violations") or ())),
        notes=_tuple(data.get("notes")),
        suites=tuple((str(s["name"]), float(number(s.get("time_s")) or 0.0)) for s in data.get("suites") or ()),
    )
