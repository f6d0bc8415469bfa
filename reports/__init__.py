"""Render stored results: Markdown/HTML reports, plots, JUnit XML, JSON.

``render_directory(DIR)`` detects the kind of result directory -- a
falsification campaign (``falsify search``), a campaign-like directory whose
``summary.json`` names its ``kind`` (a regression gate), or a trace directory
(``falsify simulate`` / ``check``) -- and writes into it ``report.md``, a
self-contained ``report.html`` (figures embedded as base64 PNG),
``junit.xml`` and ``results.json`` (``report/1``).  It reads stored results
only; it never runs a simulation (docs/architecture.md, data flow).

The text of the commands that print records is rendered here too:
:mod:`reports.verdict_table` (``simulate``, ``check``),
:mod:`reports.bench_text` (``bench``), :mod:`reports.paper_text` and
:mod:`reports.paper_figure` (``paper``), :mod:`reports.reading_text` and
:mod:`reports.reading_figure` (``readings``), the closing summary of
``search`` (:func:`reports.campaigns.campaign_summary_text`).  The names that draw figures (and so load matplotlib) are
imported when first used, not with the package.
"""

import importlib

from .campaigns import CampaignLoader, SummaryLoader
from .catalog import PropertyInfo, property_info
from .errors import NotAResultDirectory, ReportError, ResultFormatError
from .gates import GateLoader
from .junit import render_junit
from .loading import Loader, find_loader, load_directory, loaders, register_loader, registered_loader
from .model import Fact, Figure, Report, ReportPaths, TableRow, Violation
from .tracedirs import TraceLoader

# Detection order: the most specific first (register_loader puts new ones ahead).
register_loader(TraceLoader())
register_loader(SummaryLoader())
register_loader(CampaignLoader())
register_loader(GateLoader())

_LAZY = {
    "ReportFigures": "figures", "report_figures": "figures", "render_html": "html", "render_markdown": "markdown",
    "Mark": "plots", "timeseries_png": "plots", "trajectory_png": "plots", "render_directory": "render",
    "write_report": "render", "SCHEMA": "results", "report_from_json": "results", "report_to_json": "results",
    "TraceSeries": "series", "trace_series": "series", "solution_map_png": "solution_map",
}
"""Names imported on first use, and their modules (matplotlib, SciPy)."""


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY})


__all__ = [
    "CampaignLoader", "Fact", "Figure", "GateLoader", "Loader", "Mark", "NotAResultDirectory", "PropertyInfo", "Report",
    "ReportError", "ReportFigures", "ReportPaths", "ResultFormatError", "SCHEMA", "SummaryLoader", "TableRow",
    "TraceLoader", "TraceSeries", "Violation", "find_loader", "load_directory", "loaders", "property_info",
    "register_loader", "registered_loader", "render_directory", "render_html", "render_junit", "render_markdown", "report_figures",
    "report_from_json", "report_to_json", "solution_map_png", "timeseries_png", "trace_series", "trajectory_png",
    "write_report",
]
