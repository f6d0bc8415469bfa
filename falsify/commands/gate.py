"""``falsify gate``: regression-gate an implementation against the reference."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import UsageError
from ..reading_args import add_reading_arguments, reading_choice
from ..search.family_catalog import FAMILY_NAMES
from ..spec_arg import add_spec_argument, register_spec, spec_requirements
from .report import write_report

NAME = "gate"
HELP = ("regression-gate a controller, a QP solver or recorded traces against the reference "
        "(exit 1 when any check fails)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    what = parser.add_mutually_exclusive_group(required=True)
    what.add_argument("--controller", metavar="NAME_OR_MODULE:FACTORY",
                      help="a closed-loop implementation: factory(scenario) -> controller with step(state)")
    what.add_argument("--solver", metavar="NAME_OR_MODULE:FACTORY",
                      help="a local-QP implementation: factory() -> solver with solve(problem), plugged into the "
                           "reference planner and auction")
    what.add_argument("--controller-cmd", metavar="'CMD ARGS'",
                      help="an external candidate in any language: a program speaking step-protocol/1 on its standard "
                           "input and output (docs/gate.md)")
    what.add_argument("--traces", nargs="+", type=Path, metavar="DIR", help="trace directories recorded elsewhere")
    parser.add_argument("--budget", type=int, default=4, metavar="N",
                        help="generated scenarios for the properties check; 10 N local problems for --solver (default: 4)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the generated cases (default: 0)")
    parser.add_argument("--reference", default="hierarchical", choices=["hierarchical", "cbfqp"],
                        help="reference controller (default: hierarchical)")
    parser.add_argument("--reference-solver", default="cvxpy", metavar="S",
                        help="QP solver of the reference (default: cvxpy, the oracle)")
    add_spec_argument(parser, "is judged by the properties check like the built-in properties (a violation the "
                              "reference shares is known, not a finding)")
    parser.add_argument("--tolerance", type=float, default=1e-3, metavar="TOL",
                        help="largest allowed control difference to the reference, m/s and rad/s (default: 1e-3)")
    parser.add_argument("--step-timeout", type=float, default=10.0, metavar="SEC",
                        help="time limit per controller step or QP solve (default: 10)")
    parser.add_argument("--steps", type=int, metavar="N", help="override the length of the generated scenarios")
    parser.add_argument("--family", action="append", choices=list(FAMILY_NAMES), metavar="F",
                        help="families of the generated scenarios (repeatable)")
    parser.add_argument("--corpus", type=Path, metavar="DIR",
                        help="regression corpus directory with manifest.json (default: the corpus shipped with the suite)")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="directory for summary.json and the reports")
    parser.add_argument("--quiet", action="store_true", help="do not print the case being run")
    add_reading_arguments(parser, subject="the reference")


def run(args: argparse.Namespace) -> int:
    from ..gate import GateOptions, GateTarget, run_gate

    for name in ("budget", "steps"):
        value = getattr(args, name)
        if value is not None and value < (0 if name == "budget" else 1):
            raise UsageError(f"--{name}: expected a {'non-negative' if name == 'budget' else 'positive'} integer, got {value}")
    if args.tolerance <= 0 or args.step_timeout <= 0:
        raise UsageError("--tolerance and --step-timeout must be positive")
    if args.controller:
        target = GateTarget("controller", args.controller)
    elif args.solver:
        target = GateTarget("solver", args.solver)
    elif args.controller_cmd is not None:
        target = GateTarget("command", args.controller_cmd)
    else:
        target = GateTarget("traces", traces=tuple(args.traces))
    if target.kind != "traces":
        from ..controllers import ControllerSpec

        target.implementation(args.reference)  # validates names and imports plug-ins now
        ControllerSpec(args.reference, args.reference_solver)
    readings = reading_choice(args).for_controller(args.reference)
    required = register_spec(spec_requirements(args.spec))
    defaults = GateOptions()
    options = GateOptions(budget=args.budget, seed=args.seed, reference_kind=args.reference,
                          property_ids=(*defaults.property_ids, *required),
                          reference_solver=args.reference_solver, tolerance=args.tolerance,
                          step_timeout=args.step_timeout, steps=args.steps,
                          families=tuple(args.family or defaults.families),
                          corpus_dir=args.corpus or defaults.corpus_dir, reference_readings=readings)
    say = None if args.quiet else (lambda case: print(f"gate: {case}", file=sys.stderr, flush=True))
    summary = run_gate(target, args.out, options, progress=say)
    for check in summary["checks"]:
        line = f"{check['name']:<26} {check['verdict'].upper():<5} {len(check['cases'])} cases"
        if check["findings"]:
            line += f", {len(check['findings'])} findings"
        if check["known"]:
            line += f", {len(check['known'])} known (shared by the reference, or on a conforming trajectory)"
        if check["note"]:
            line += f"  ({check['note']})"
        print(line)
        for finding in check["findings"][:5]:
            step = "" if finding["step"] is None else f" step {finding['step']}"
            print(f"    {finding['name']} in {finding['case']}{step}: {finding['message']}")
        for finding in check["known"][:3]:
            print(f"    known: {finding['name']} in {finding['case']}: {finding['message']}")
    write_report(args.out)
    print(("PASSED" if summary["passed"] else "FAILED") + f"  (summary in {args.out / 'summary.json'})")
    return 0 if summary["passed"] else 1


