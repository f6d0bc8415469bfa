"""``falsify check``: evaluate the paper's properties on a trace directory.

Any implementation's trace can be checked (``docs/trace-format.md``); the
verdicts are printed as a table.  The input directory is only read: with
``--out DIR`` the trace is copied to DIR (or updated in place when DIR is the
input) with the verdicts merged into its ``summary.json``, and the reports
are rendered there.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

import reference

from ..errors import UsageError
from ..horizon import BOUNDED_PROPERTIES
from ..spec_arg import add_spec_argument, register_spec, spec_requirements

NAME = "check"
HELP = "check the paper's properties on a trace directory (read only; --out records the verdicts and reports)"



def add_arguments(parser: argparse.ArgumentParser) -> None:
    import properties

    from ..verdicts import DEFAULT_GATE

    parser.epilog = (
        "Properties whose data the trace lacks are NOT APPLICABLE and never count as passing or failing. "
        "A trace that ends before its scenario's max_steps away from the goals was cut short: its "
        + " and ".join(BOUNDED_PROPERTIES) + " violations are a bounded horizon and do not count unless "
        "--count-bounded. Ids: " + ", ".join(properties.property_ids()) + ". "
        "Exit codes: 0 no property selected by --fail-on is violated, 1 at least one is, 2 bad usage or bad input "
        "(unknown property, unreadable trace, a --spec that does not parse, --out not writable)."
    )
    parser.add_argument("trace", type=Path, metavar="TRACE_DIR", help="a trace directory (docs/trace-format.md)")
    parser.add_argument("--properties", metavar="IDS",
                        help="comma-separated property ids or families to evaluate, e.g. "
                             "safety,connectivity.maintained (default: all)")
    parser.add_argument("--fail-on", metavar="IDS", default=",".join(DEFAULT_GATE),
                        help="comma-separated property ids or families whose violation makes the exit code 1 "
                             "(default: %(default)s, as for simulate; 'all' for every property)")
    parser.add_argument("--count-bounded", action="store_true",
                        help="count " + " and ".join(BOUNDED_PROPERTIES) + " violations of a trace cut short")
    add_spec_argument(parser, "is checked and fails the check when violated")
    parser.add_argument("--solver", metavar="NAME",
                        help="local-QP solver for the continuity property (Theorem 1); without it continuity is "
                             f"not applicable (registered: {', '.join(reference.solver_names()) or 'none'})")
    parser.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                        help="a property option, e.g. deadlock_window=10 (repeatable; see docs/properties.md)")
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help="write the trace with the verdicts in its summary.json, and the reports, to DIR "
                             "(TRACE_DIR itself to update it in place); without it nothing is written")
    parser.add_argument("--force", action="store_true", help="replace DIR if it holds another directory's files")
    parser.add_argument("--no-report", action="store_true",
                        help="with --out: do not render report.md, report.html, junit.xml and results.json")


def _selected(text: str | None, option: str) -> tuple[str, ...]:
    import properties

    try:
        return properties.select(text.split(",") if text is not None else None)
    except properties.PropertyError as exc:
        raise UsageError(f"{option}: {exc}" if option else str(exc)) from None


def _copy(source: Path, out: Path, force: bool) -> None:
    """Copy the trace directory ``source`` to ``out`` (which must be new, empty or forced)."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        if not force:
            raise UsageError(f"--out {out}: exists and is not empty; pass --force to replace it")
        shutil.rmtree(out) if out.is_dir() else out.unlink()
    try:
        shutil.copytree(source, out, dirs_exist_ok=True)
    except OSError as exc:
        raise UsageError(f"--out {out}: cannot write ({exc.strerror or exc})") from None


def run(args: argparse.Namespace) -> int:
    import properties
    from reports.verdict_table import render_table

    from ..horizon import bounded_violations, cut_short
    from ..verdicts import merged_summary_fields

    required = register_spec(spec_requirements(args.spec))
    ids = (*_selected(args.properties, ""), *required)
    gate = (*_selected(args.fail_on, "--fail-on"), *required)
    try:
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
    violated = [v.property_id for v in verdicts if v.violated]
    bounded = () if args.count_bounded else bounded_violations(violated, cut_short(trace))
    print(render_table(verdicts, gate=gate))
    if bounded:
        print(f"bounded horizon: the trace ends at step {trace.n_steps} of max_steps {trace.scenario.params.max_steps}, "
              f"away from the goals; {', '.join(bounded)} not counted (--count-bounded counts them)")
    if args.out is not None:
        same = args.out.resolve() == args.trace.resolve()
        if not same:
            _copy(args.trace, args.out, args.force)
        try:
            reference.update_summary(args.out, {**merged_summary_fields(trace.summary, verdicts),
                                                "bounded_horizon": list(bounded)})
        except OSError as exc:
            raise UsageError(f"{args.out / 'summary.json'}: cannot write ({exc.strerror or exc})") from None
        print(f"verdicts recorded in {args.out / 'summary.json'}")
        if not args.no_report:
            from .report import write_report

            write_report(args.out)
    return 1 if any(pid in gate and pid not in bounded for pid in violated) else 0
