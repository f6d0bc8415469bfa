"""``falsify replay``: re-run a counterexample file and say whether it reproduces."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import reference

from ..errors import UsageError

NAME = "replay"
HELP = "replay a counterexample file: exit 1 if the violation reproduces, 0 if not"
EPILOG = ("The trace of the replayed run is written to DIR with its report. "
          "Exit codes: 1 the violation reproduces, 0 it does not, 2 bad usage or bad input (unreadable file).")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = EPILOG
    parser.add_argument("file", type=Path, metavar="FILE", help="a counterexample/1 JSON file")
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help="trace directory to write (default: replay-<file stem> in the current directory, "
                             "replay-<file stem>-2, -3, ... when that exists)")
    parser.add_argument("--solver", metavar="S", help="replay with another QP solver (e.g. cvxpy, the reference)")
    parser.add_argument("--force", action="store_true", help="overwrite DIR if it already holds a trace")
    parser.add_argument("--no-conformance", action="store_true",
                        help="do not check the replayed trajectory step by step against the cvxpy reference")
    parser.add_argument("--no-report", action="store_true",
                        help="do not render report.md, report.html, junit.xml and results.json into DIR")


def default_out(file: Path) -> Path:
    """``replay-<stem>``, or the first ``replay-<stem>-N`` (N = 2, 3, ...) that does not exist yet."""
    base = Path(f"replay-{file.stem}")
    candidate, n = base, 1
    while candidate.exists():
        n += 1
        candidate = Path(f"{base}-{n}")
    return candidate


def run(args: argparse.Namespace) -> int:
    from ..evaluate import evaluate
    from ..search.counterexample import Counterexample

    cex = Counterexample.load(args.file)
    out: Path = args.out or default_out(args.file)
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not args.force:
        raise UsageError(f"--out {out}: already exists; pass --force to overwrite it")
    spec = cex.controller if args.solver is None else cex.controller.with_solver(args.solver)
    ids = [] if cex.property.startswith("controller.") else [cex.property]
    run = evaluate(cex.scenario, spec, property_ids=ids, steps=cex.steps, seed=cex.seed,
                   keep_trace=True)
    reproduced = cex.property in run.violated
    margin = run.margins.get(cex.property, math.nan)
    print(f"counterexample  {args.file}")
    print(f"property        {cex.property}  (recorded margin {cex.margin:.6g}, label {cex.label.value})")
    print(f"controller      {spec.label}, {cex.scenario.n_agents} agents, {len(cex.scenario.obstacles)} obstacles")
    if run.error:
        print(f"controller error {run.error}")
    else:
        exact = "exactly" if margin == cex.margin else f"now {margin:.6g}"
        print(f"replayed margin {margin:.6g} ({exact})")
        trace = run.trace_with_verdicts()
        assert trace is not None
        if not args.no_conformance:
            trace = _with_conformance(trace, cex, spec)
        reference.write_trace(trace, out, force=args.force)
        print(f"trace written to {out}")
        if not args.no_report:
            from .report import write_report

            write_report(out)
    print("REPRODUCED" if reproduced else "NOT REPRODUCED")
    return 1 if reproduced else 0


def _with_conformance(trace: reference.Trace, cex: Counterexample, spec) -> reference.Trace:
    """Print whether the replayed trajectory conforms to the reference, and the
    near-ties it went through; the report goes into the trace's summary."""
    from ..conformance import check_conformance
    from ..search.counterexample import REFERENCE_SOLVER

    if spec.is_plugin:
        print("conformance     not checked: a plug-in controller has no reference counterpart")
        return trace
    ref_spec = spec.with_solver(REFERENCE_SOLVER) if spec.uses_solver else spec
    report = check_conformance(trace, ref_spec)
    print(f"conformance     {report.describe()}")
    for branch in report.taken[:10]:
        print(f"    near-tie    {branch.describe()}")
    return reference.Trace(**{**trace.__dict__, "summary": {**trace.summary, "conformance": report.to_json()}})
