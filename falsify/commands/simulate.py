"""``falsify simulate``: run one scenario in closed loop and write its trace."""

from __future__ import annotations

import argparse
from pathlib import Path

import reference

from ..errors import UsageError
from ..progress import Progress
from ..scenario_arg import resolve_scenario
from ..verdicts import trace_verdicts

NAME = "simulate"
HELP = "simulate a scenario in closed loop and write its trace directory"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", metavar="SCENARIO", help="a built-in scenario name or a scenario/1 JSON file")
    parser.add_argument("--controller", required=True, metavar="NAME",
                        help=f"built-in controller: {', '.join(reference.controller_names())}")
    parser.add_argument("--solver", metavar="NAME",
                        help="local-QP solver for QP-based controllers (default: %s)" % reference.DEFAULT_SOLVER)
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="trace directory to write")
    parser.add_argument("--steps", type=int, metavar="N", help="number of control periods (default: params.max_steps)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed recorded with the run (default: 0)")
    parser.add_argument("--force", action="store_true", help="overwrite DIR if it already holds a trace")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    if args.steps is not None and args.steps < 1:
        raise UsageError(f"--steps: expected a positive integer, got {args.steps}")
    scenario = resolve_scenario(args.scenario)
    out: Path = args.out
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not args.force:
        what = "already holds a trace" if reference.holds_trace(out) else "exists and is not an empty directory"
        raise UsageError(f"--out {out}: {what}; pass --force to overwrite it")
    solver = args.solver
    if reference.uses_solver(args.controller):
        solver = solver or reference.DEFAULT_SOLVER
    controller = reference.make_controller(args.controller, scenario, solver=solver)
    total = args.steps or scenario.params.max_steps
    bar = Progress(total, f"simulate {scenario.name}", enabled=None if not args.quiet else False, unit="steps")
    try:
        trace = reference.simulate(scenario, controller, steps=args.steps, seed=args.seed,
                                   controller_name=args.controller, solver=solver, progress=lambda done, _total: bar.update(done))
    finally:
        bar.close()
    verdicts = trace_verdicts(trace)
    trace = reference.Trace(**{**trace.__dict__, "summary": {**trace.summary, **verdicts.summary_fields()}})
    reference.write_trace(trace, out, force=args.force)
    print(verdicts.render(trace.summary))
    print(f"trace written to {out}")
    return 1 if verdicts.violated else 0
