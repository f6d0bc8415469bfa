"""``falsify report``: (re)generate the reports of a result directory.

Renders stored results only (``reports.render_directory``): a campaign
directory (``falsify search``), a gate directory (``falsify gate``) or a
trace directory (``falsify simulate`` / ``check``) gets ``report.md``, a
self-contained ``report.html``, ``junit.xml`` and ``results.json``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import UsageError

NAME = "report"
HELP = "render the reports of a campaign, gate or trace directory: report.md, report.html, junit.xml, results.json"

EPILOG = ("Nothing is re-run: the reports are drawn from the stored files. Exit codes: 0 the reports were written "
          "(whatever they say), 2 the directory is not a result directory or cannot be read or written.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = EPILOG
    parser.add_argument("directory", type=Path, metavar="DIR", help="a campaign, gate or trace directory")
    parser.add_argument("--dpi", type=int, default=None, metavar="N", help="resolution of the figures (default: 90)")
    parser.add_argument("--workers", type=int, default=None, metavar="K",
                        help="processes drawing the figures (default: one per CPU, at most 4, for 8 or more "
                             "counterexamples)")


def run(args: argparse.Namespace) -> int:
    import reports

    if args.dpi is not None and not 30 <= args.dpi <= 600:
        raise UsageError(f"--dpi: expected 30..600, got {args.dpi}")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers: expected a positive integer, got {args.workers}")
    options = {} if args.dpi is None else {"dpi": args.dpi}
    try:
        paths = reports.render_directory(args.directory, workers=args.workers, **options)
    except reports.ReportError as exc:
        raise UsageError(str(exc)) from None
    print(f"{paths.kind} report written to {paths.html}")
    print(f"  also {paths.markdown.name}, {paths.junit.name}, {paths.json.name} in {paths.directory}")
    return 0


def prepare_report() -> None:
    """Load the renderer of :func:`write_report` now (matplotlib among it, over a second), where
    another command has a core to spare; an ImportError is left for :func:`write_report`."""
    try:
        import reports.render  # noqa: F401
    except ImportError:  # pragma: no cover - the suite installs reports
        pass


def write_report(directory: Path) -> Path | None:
    """Render ``directory``'s reports at the end of another command; print the path.

    A failure to render is reported on standard error and never changes the
    calling command's outcome. Returns the HTML report's path, or None.
    """
    try:
        import reports
    except ImportError:  # pragma: no cover - the suite installs reports
        return None
    try:
        paths = reports.render_directory(directory)
    except reports.ReportError as exc:
        print(f"warning: no report: {exc}", file=sys.stderr)
        return None
    print(f"report written to {paths.html}")
    return paths.html
