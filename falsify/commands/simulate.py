"""``falsify simulate``: run one scenario in closed loop and write its trace."""

from __future__ import annotations

import argparse
from pathlib import Path

import reference

from ..errors import UsageError
from ..horizon import BOUNDED_PROPERTIES
from ..progress import Progress
from ..reading_args import add_reading_arguments, reading_choice
from ..scenario_arg import resolve_scenario

NAME = "simulate"
HELP = "simulate a scenario in closed loop and write its trace directory"

EPILOG = (
    "Every applicable property of the properties package is evaluated on the trace (safety and connectivity at "
    "and between samples, feasibility, deadlock, goals, ...), printed and recorded in summary.json. "
    "Violations outside --fail-on (e.g. goal-reaching, no-deadlock, which the CBF-QP baseline is expected to "
    "fail) are reported without changing the exit code; gate on them with --fail-on or `falsify check`. "
    "A run cut short by --steps away from the goals has a bounded horizon: its "
    + " and ".join(BOUNDED_PROPERTIES) + " violations never count unless --count-bounded. "
    "Exit codes: 1 when the run violates a property selected by --fail-on -- by default safety and "
    "connectivity (Problem 1.1 and 1.2: safety.agents, safety.obstacles, connectivity.proximity, "
    "connectivity.maintained, connectivity.edge-range) --, 0 otherwise, 2 for bad usage or bad input."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..verdicts import DEFAULT_GATE

    parser.epilog = EPILOG
    parser.add_argument("scenario", metavar="SCENARIO", help="a built-in scenario name or a scenario/1 JSON file")
    parser.add_argument("--controller", required=True, metavar="NAME",
                        help=f"built-in controller: {', '.join(reference.controller_names())}")
    parser.add_argument("--solver", metavar="NAME",
                        help="local-QP solver for QP-based controllers (default: %s)" % reference.DEFAULT_SOLVER)
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="trace directory to write")
    parser.add_argument("--steps", type=int, metavar="N", help="number of control periods (default: params.max_steps)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed recorded with the run (default: 0)")
    parser.add_argument("--horizon", type=int, metavar="T",
                        help="prediction horizon in steps, for the mpc controller (default: 10)")
    parser.add_argument("--force", action="store_true", help="overwrite DIR if it already holds a trace")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--no-report", action="store_true",
                        help="do not render report.md, report.html, junit.xml and results.json into DIR")
    parser.add_argument("--fail-on", metavar="IDS", default=",".join(DEFAULT_GATE),
                        help="comma-separated property ids or families whose violation makes the exit code 1 "
                             "(default: %(default)s; 'all' for every property)")
    parser.add_argument("--count-bounded", action="store_true",
                        help="count " + " and ".join(BOUNDED_PROPERTIES) + " violations of a run cut short by --steps")
    add_reading_arguments(parser)


def run(args: argparse.Namespace) -> int:
    import properties
    from reports.verdict_table import render_run

    from ..controllers import ControllerSpec
    from ..evaluate import simulate_spec
    from ..horizon import bounded_violations, cut_short
    from ..verdicts import Verdicts, trace_verdicts

    if args.steps is not None and args.steps < 1:
        raise UsageError(f"--steps: expected a positive integer, got {args.steps}")
    try:
        gate = properties.select(args.fail_on.split(","))
    except properties.PropertyError as exc:
        raise UsageError(f"--fail-on: {exc}") from None
    scenario = resolve_scenario(args.scenario)
    out: Path = args.out
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not args.force:
        what = "already holds a trace" if reference.holds_trace(out) else "exists and is not an empty directory"
        raise UsageError(f"--out {out}: {what}; pass --force to overwrite it")
    options = {} if args.horizon is None else {"horizon": args.horizon}
    if options and args.controller != "mpc":
        raise UsageError(f"--horizon: only the mpc controller takes a horizon, not {args.controller!r}")
    spec = ControllerSpec(args.controller, args.solver, options, reading_choice(args).for_controller(args.controller))
    total = args.steps or scenario.params.max_steps
    bar = Progress(total, f"simulate {scenario.name}", enabled=None if not args.quiet else False, unit="steps")
    try:
        trace = simulate_spec(scenario, spec, steps=args.steps, seed=args.seed,
                              progress=lambda done, _total: bar.update(done))
    finally:
        bar.close()
    verdicts = trace_verdicts(trace, gate=gate)
    bounded = () if args.count_bounded else bounded_violations(
        [v.property_id for v in verdicts.verdicts if v.violated], cut_short(trace, args.steps))
    verdicts = Verdicts(verdicts.verdicts, tuple(p for p in verdicts.gate if p not in bounded))
    summary = {**trace.summary, **verdicts.summary_fields(), "bounded_horizon": list(bounded)}
    trace = reference.Trace(**{**trace.__dict__, "summary": summary})
    reference.write_trace(trace, out, force=args.force)
    print(render_run(verdicts, trace.summary))
    if bounded:
        print(f"bounded horizon: --steps {args.steps} ended the run away from the goals; {', '.join(bounded)} "
              "not counted (--count-bounded counts them)")
    print(f"trace written to {out}")
    if not args.no_report:
        from .report import write_report

        write_report(out)
    return 1 if verdicts.violated else 0
