"""Render stored results: Markdown/HTML reports, plots, JUnit XML, JSON.

``render_directory(DIR)`` detects the kind of result directory -- a
falsification campaign (``falsify search``), a campaign-like directory whose
``summary.json`` names its ``kind`` (a regression gate), or a trace directory
(``falsify simulate`` / ``check``) -- and writes into it ``report.md``, a
self-contained ``report.html`` (figures embedded as base64 PNG),
``junit.xml`` and ``results.json`` (``report/1``).  It reads stored results
only; it never runs a simulation (docs/architecture.md, data flow).
"""

from .campaigns import CampaignLoader, SummaryLoader
from .catalog import PropertyInfo, property_info
from .errors import NotAResultDirectory, ReportError, ResultFormatError
from .figures import ReportFigures, report_figures
from .gates import GateLoader
from .html import render_html
from .junit import render_junit
from .loading import Loader, find_loader, load_directory, loaders, register_loader
from .markdown import render_markdown
from .model import Fact, Figure, Report, ReportPaths, TableRow, Violation
from .plots import Mark, timeseries_png, trajectory_png
from .render import render_directory, write_report
from .results import SCHEMA, report_from_json, report_to_json
from .series import TraceSeries, trace_series
from .solution_map import solution_map_png
from .tracedirs import TraceLoader

# Detection order: the most specific first (register_loader puts new ones ahead).
register_loader(TraceLoader())
register_loader(SummaryLoader())
register_loader(CampaignLoader())
register_loader(GateLoader())

__all__ = [
    "CampaignLoader", "Fact", "Figure", "GateLoader", "Loader", "Mark", "NotAResultDirectory", "PropertyInfo", "Report",
    "ReportError", "ReportFigures", "ReportPaths", "ResultFormatError", "SCHEMA", "SummaryLoader", "TableRow",
    "TraceLoader", "TraceSeries", "Violation", "find_loader", "load_directory", "loaders", "property_info",
    "register_loader", "render_directory", "render_html", "render_junit", "render_markdown", "report_figures",
    "report_from_json", "report_to_json", "solution_map_png", "timeseries_png", "trace_series", "trajectory_png", "write_report",
]
