"""``falsify check``: evaluate the paper's properties on a trace directory.

Any implementation's trace can be checked (``docs/trace-format.md``); the
verdicts are printed as a table and merged into the directory's
``summary.json`` under ``properties`` (atomically).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import properties
import reference

from ..errors import UsageError
from ..verdicts import merged_summary_fields, render_table

NAME = "check"
HELP = "check the paper's properties on a trace directory and record the verdicts in its summary.json"

EPILOG = (
    "Exit codes: 0 no selected property is violated, 1 at least one is violated, 2 bad usage or bad input "
    "(unknown property, unreadable trace). Properties whose data the trace lacks are NOT APPLICABLE and never "
    "count as passing or failing. Ids: " + ", ".join(properties.property_ids()) + "."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = EPILOG
    parser.add_argument("trace", type=Path, metavar="TRACE_DIR", help="a trace directory (docs/trace-format.md)")
    parser.add_argument("--properties", metavar="IDS",
                        help="comma-separated property ids or families, e.g. safety,connectivity.maintained "
                             "(default: all)")
    parser.add_argument("--solver", metavar="NAME",
                        help="local-QP solver for the continuity property (Theorem 1); without it continuity is "
                             f"not applicable (registered: {', '.join(reference.solver_names()) or 'none'})")
    parser.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                        help="a property option, e.g. deadlock_window=10 (repeatable; see docs/properties.md)")
    parser.add_argument("--no-write", action="store_true", help="do not update summary.json (nor the reports)")
    parser.add_argument("--no-report", action="store_true",
                        help="do not render report.md, report.html, junit.xml and results.json into TRACE_DIR")


def run(args: argparse.Namespace) -> int:
    try:
        ids = properties.select(args.properties.split(",") if args.properties is not None else None)
        options = properties.Options.parse(args.option)
    except properties.PropertyError as exc:
        raise UsageError(str(exc)) from None
    if args.solver is not None:
        options = options.replace(qp_solver=reference.make_solver(args.solver))
    trace = reference.read_trace(args.trace)
    try:
        verdicts = properties.check_trace(trace, ids, options)
    except properties.PropertyError as exc:
        raise UsageError(str(exc)) from None
    print(render_table(verdicts))
    if not args.no_write:
        try:
            reference.update_summary(args.trace, merged_summary_fields(trace.summary, verdicts))
        except OSError as exc:
            raise UsageError(f"{args.trace / 'summary.json'}: cannot write ({exc.strerror or exc})") from None
        print(f"verdicts recorded in {args.trace / 'summary.json'}")
        if not args.no_report:
            from .report import write_report

            write_report(args.trace)
    return 1 if any(v.violated for v in verdicts) else 0
