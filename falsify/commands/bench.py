"""``falsify bench``: time the local-QP solvers in closed loop (see falsify.experiments.bench)."""

from __future__ import annotations

import argparse
from pathlib import Path

import reference
from reference.json_numbers import json_text

from ..errors import UsageError
from ..progress import Progress
from ..reading_args import add_reading_arguments, reading_choice

NAME = "bench"
HELP = ("time the local QP (3) solvers in closed loop -- the cvxpy reference, naive OSQP, the OSQP build "
        "(per-agent with its compiled kernel or with the NumPy hot start, and block-diagonal), the exact DAQP "
        "arbiter and the exact path on the compiled kernel -- on the built-in scenarios, beside the paper's "
        "Table I, with ratios to the cvxpy reference measured in the same run, a scaling run on generated "
        "scenarios (time per agent-step at N agents), and the throughput of a small campaign with and without "
        "the compiled kernel")

QUICK = {"steps": 15, "cvxpy_steps": 3, "scaling": (24, 100, 1000), "scaling_steps": (15, 8, 4), "throughput": 2}
FULL = {"steps": 150, "cvxpy_steps": 15, "scaling": (24, 100, 1000), "scaling_steps": (100, 40, 15), "throughput": 6}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..experiments import bench

    parser.add_argument("--quick", action="store_true",
                        help=f"short loops (about a minute on 2 cores): {QUICK['steps']} steps per loop, "
                             f"{QUICK['cvxpy_steps']} for cvxpy, scaling steps {QUICK['scaling_steps']}")
    parser.add_argument("--scenario", action="append", metavar="NAME", choices=reference.builtin_names(),
                        help="built-in scenario to time (repeatable; default: the paper's "
                             f"{', '.join(reference.PAPER_SCENARIOS)})")
    parser.add_argument("--solver", action="append", metavar="NAME", choices=list(bench.BENCH_SOLVERS),
                        help=f"solver to time (repeatable; default: all of {', '.join(bench.BENCH_SOLVERS)})")
    parser.add_argument("--controller", action="append", metavar="NAME",
                        help="controller (repeatable; default: cbfqp, and hierarchical when it is registered)")
    parser.add_argument("--steps", type=int, metavar="N", help=f"steps per loop (default {FULL['steps']}, "
                                                                 f"--quick {QUICK['steps']})")
    parser.add_argument("--cvxpy-steps", type=int, metavar="N",
                        help=f"steps of the cvxpy loops (default {FULL['cvxpy_steps']}, --quick {QUICK['cvxpy_steps']})")
    parser.add_argument("--scaling", type=int, action="append", metavar="N",
                        help="agents of a scaling run (repeatable; default 24, 100, 1000; 0 skips the scaling run)")
    parser.add_argument("--throughput", type=int, metavar="N",
                        help=f"scenarios of the campaign throughput run per solver (default {FULL['throughput']}, "
                             f"--quick {QUICK['throughput']}; 0 skips it): hierarchical, 10-agent grids, 300 steps, "
                             "with the compiled kernel and with the NumPy path")
    parser.add_argument("--json", type=Path, metavar="FILE", help="also write every figure to FILE (bench/1 JSON)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    add_reading_arguments(parser, subject="the timed controllers (each takes the readings that concern it)")


def run(args: argparse.Namespace) -> int:
    from reports.bench_text import render_bench

    from ..experiments import bench
    from ..experiments.throughput import CAMPAIGN

    preset = QUICK if args.quick else FULL
    steps = preset["steps"] if args.steps is None else args.steps
    cvxpy_steps = preset["cvxpy_steps"] if args.cvxpy_steps is None else args.cvxpy_steps
    cvxpy_steps = min(cvxpy_steps, steps)
    if steps < 1 or cvxpy_steps < 1:
        raise UsageError(f"--steps / --cvxpy-steps: expected positive integers, got {steps}, {cvxpy_steps}")
    controllers = args.controller or [c for c in ("cbfqp", "hierarchical") if c in reference.controller_names()]
    for c in controllers:
        if c not in reference.controller_names() or not reference.uses_solver(c):
            raise UsageError(f"--controller {c!r}: not a registered controller that solves QP (3)")
    choice = reading_choice(args)
    readings = {c: choice.for_controller(c, only_concerning=True) for c in controllers} if choice else {}
    if args.scaling == [0]:
        scaling, scaling_steps = (), ()
    elif args.scaling:
        if any(n < 2 for n in args.scaling):
            raise UsageError(f"--scaling: expected agent counts >= 2 (or 0 to skip), got {args.scaling}")
        scaling = tuple(args.scaling)
        scaling_steps = tuple(max(4, min(preset["scaling_steps"][0], int(preset["scaling_steps"][0] * 24 / n)))
                              for n in scaling)
    else:
        scaling, scaling_steps = preset["scaling"], preset["scaling_steps"]
    throughput = preset["throughput"] if args.throughput is None else args.throughput
    if throughput < 0:
        raise UsageError(f"--throughput: expected a scenario count >= 0, got {throughput}")
    bar = Progress(1, "bench", enabled=None if not args.quiet else False, unit="runs")

    def progress(done: int, total: int, what: str) -> None:
        bar.total = max(total, 1)
        bar.update(done, now=what)

    try:
        result = bench.run_bench(scenarios=args.scenario or reference.PAPER_SCENARIOS, controllers=controllers,
                                 solvers=args.solver or list(bench.BENCH_SOLVERS), steps=steps, cvxpy_steps=cvxpy_steps,
                                 scaling=scaling, scaling_steps=scaling_steps, progress=progress, readings=readings,
                                 throughput=throughput)
    finally:
        bar.close()
    print(render_bench(result, paper_table=bench.PAPER_TABLE_I, campaign=CAMPAIGN))
    if args.json:
        args.json.write_text(json_text(result.to_json(), indent=2))
        print(f"figures written to {args.json}")
    return 0
