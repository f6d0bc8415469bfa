"""``render_directory``: detect a result directory, read it, write the reports into it."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from reference.atomic import umask_mode
from reference.json_numbers import json_text

from .errors import ReportError
from .figures import ReportFigures, report_figures
from .html import render_html
from .junit import render_junit
from .loading import load_directory
from .markdown import render_markdown
from .model import Report, ReportPaths
from .plots import DEFAULT_DPI
from .results import report_to_json

__all__ = ["FIGURES_DIR", "OUTPUT_FILES", "render_directory", "write_report"]

FIGURES_DIR = "report-figures"
OUTPUT_FILES = ("report.md", "report.html", "junit.xml", "results.json")


def _write(path: Path, data: str | bytes) -> None:
    """Atomic write (temporary file + rename), so a reader never sees half a report."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode("utf-8") if isinstance(data, str) else data)
        os.chmod(tmp, umask_mode(0o666))  # mkstemp's 0600 would make every report private
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_report(report: Report, figures: ReportFigures) -> ReportPaths:
    """Write ``report.md``, ``report.html``, ``junit.xml``, ``results.json`` and
    the PNG files into ``report.directory``.

    Raises
    ------
    ReportError
        When the directory cannot be written.
    """
    directory = Path(report.directory)
    paths = ReportPaths(directory=directory, kind=report.kind, markdown=directory / "report.md",
                        html=directory / "report.html", junit=directory / "junit.xml",
                        json=directory / "results.json", figures=directory / FIGURES_DIR)
    try:
        paths.figures.mkdir(exist_ok=True)
        names = set()
        for fig in figures.all:
            _write(paths.figures / fig.name, fig.png)
            names.add(fig.name)
        for stale in paths.figures.glob("*.png"):  # figures of an earlier rendering
            if stale.name not in names:
                stale.unlink()
        _write(paths.markdown, render_markdown(report, figures, figures_dir=FIGURES_DIR))
        _write(paths.html, render_html(report, figures))
        _write(paths.junit, render_junit(report))
        _write(paths.json, json_text(report_to_json(report, figures, figures_dir=FIGURES_DIR), indent=2) + "\n")
    except OSError as exc:
        raise ReportError(f"{directory}: cannot write the report ({exc.strerror or exc})") from None
    return paths


def render_directory(directory: str | Path, *, dpi: int = DEFAULT_DPI, workers: int | None = None) -> ReportPaths:
    """Render the reports of a result directory, into it.

    Reads stored results only (never re-runs a simulation): a campaign
    directory (``falsify search``), a campaign-like directory whose
    ``summary.json`` names its ``kind`` (e.g. a gate), or a trace directory
    (``falsify simulate`` / ``check``).

    Parameters
    ----------
    directory : str or Path
    dpi : int
        Resolution of the figures (PNG).
    workers : int, optional
        Processes drawing the figures of many counterexamples in parallel
        (default: one per available CPU, at most 4, from 8 counterexamples on).

    Returns
    -------
    ReportPaths
        The files written.

    Raises
    ------
    NotAResultDirectory
        When ``directory`` is not a result directory.
    ReportError
        When a stored file is malformed or the report cannot be written.

    Notes
    -----
    Not thread-safe: figures of the same shape are reused from one
    counterexample to the next within a process (``reports.canvas``).
    """
    report = load_directory(Path(directory))
    return write_report(report, report_figures(report, dpi=dpi, workers=workers))
