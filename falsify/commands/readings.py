"""``falsify readings``: search the readings of the paper for those that reproduce Figs. 3-5."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import reference
from reference.readings import READINGS, format_value, reading_names

from ..errors import UsageError
from ..experiments.reading_sweep import DEFAULT_VARY, full_config, plan, quick_config, restrict, run_sweep, sample
from ..progress import Progress
from ..reading_args import add_reading_arguments, parse_pairs, reading_choice

NAME = "readings"
HELP = ("sweep the readings of the paper: the hierarchical controller and the CBF-QP baseline on the paper's "
        "scenarios under every combination of the varied readings, scored against the claims of Figs. 3-5")

EPILOG = (
    "Writes DIR/readings.md (the table, the readings that reproduce each figure, the charitable combination), "
    "readings.json, readings.png "
    "(outcome per reading), one file per run in DIR/runs and per finished combination in DIR/combinations. "
    "Rerunning resumes: finished runs are not run again. --quick runs 8 combinations on 300-step horizons "
    "(minutes); the default grid (" + " x ".join(DEFAULT_VARY) + ", 216 combinations at full horizon) took about an "
    "hour on 2 cores. Exit codes: 0 done, 2 bad usage."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = EPILOG
    parser.add_argument("--out", required=True, type=Path, metavar="DIR", help="sweep directory (resumable)")
    parser.add_argument("--quick", action="store_true", help="a small grid on short horizons (a few minutes)")
    parser.add_argument("--vary", action="append", metavar="NAME",
                        help=f"a reading to vary (repeatable; default: {', '.join(DEFAULT_VARY)}; "
                             f"known: {', '.join(reading_names())})")
    parser.add_argument("--values", action="append", default=[], metavar="NAME=V1,V2",
                        help="restrict a varied reading to these values (repeatable)")
    add_reading_arguments(parser, subject="every combination (--readings: the set under the grid)")
    parser.add_argument("--scenarios", metavar="LIST",
                        help="comma-separated built-in scenarios or family examples FAMILY@SEED (disc-ahead@3: what "
                             "`falsify scenarios --show disc-ahead --seed 3` prints; a family's figure is reproduced "
                             f"when every example of it in the list is) (default: {', '.join(reference.PAPER_SCENARIOS)})")
    parser.add_argument("--steps", type=int, metavar="N", help="step cap of every run (default: max_steps; --quick 300)")
    parser.add_argument("--wall", type=float, metavar="S", help="wall-time cap of every run in s (default: none; --quick 90)")
    parser.add_argument("--deadlock-window", type=int, metavar="N", help="default 100 steps, --quick 50")
    parser.add_argument("--solver", metavar="NAME",
                        help="local-QP solver of every run (default: exact; known: "
                             f"{', '.join(reference.solver_names())}): the exact arbiter's tolerances, so that the 1 nm "
                             "safety slack judges the controller, not a solver's acceptance tolerance")
    parser.add_argument("--sample", type=int, metavar="N", help="run N combinations drawn from the grid (seeded)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of --sample (default: 0)")
    parser.add_argument("--list", action="store_true", help="print the grid and the readings, run nothing")
    parser.add_argument("--workers", type=int, metavar="K", help="worker processes (default: the number of CPUs)")
    parser.add_argument("--quiet", action="store_true", help="no progress output")


def _config(args: argparse.Namespace):
    base = quick_config() if args.quick else full_config()
    for option in ("steps", "wall", "deadlock_window", "sample", "workers"):
        value = getattr(args, option)
        if value is not None and not value > 0:
            raise UsageError(f"--{option.replace('_', '-')}: expected a positive number, got {value}")
    values = {}
    for name, text in parse_pairs(args.values).items():
        values[name] = tuple(v.strip() for v in text.split(",") if v.strip())
    scenarios = None if args.scenarios is None else tuple(s.strip() for s in args.scenarios.split(",") if s.strip())
    choice = reading_choice(args)
    return restrict(base, vary=tuple(args.vary) if args.vary else None, values=values or None,
                    base_set=choice.set_name, fixed=dict(choice.overrides) or None, scenarios=scenarios,
                    steps=args.steps, wall=args.wall, deadlock_window=args.deadlock_window, solver=args.solver)


def _listing(config, combos) -> str:
    lines = [f"{len(combos)} combinations of {', '.join(config.vary)} on the '{config.base_set}' set"]
    for k, combo in enumerate(combos):
        lines.append(f"  {k:4d}  " + ", ".join(f"{n}={v}" for n, v in combo.varied.items()))
    lines.append("readings: " + "; ".join(
        f"{r.name} ({', '.join(format_value(v, r.numeric.units if r.numeric else '') for v in r.values)})"
        for r in READINGS))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from ..experiments.reading_report import write_report  # matplotlib loads for the report, not for --help

    config = _config(args)
    combos = plan(config)
    if args.sample:
        combos = sample(combos, args.sample, args.seed)
    if args.list:
        print(_listing(config, combos))
        return 0
    if args.out.exists() and not args.out.is_dir():
        raise UsageError(f"--out {args.out}: exists and is not a directory")
    workers = args.workers or os.cpu_count() or 1
    bar = Progress(1, "readings", enabled=False if args.quiet else None, unit="runs")
    began = time.perf_counter()

    def on_run(record, done, total) -> None:
        bar.total = max(total, 1)
        bar.update(done)
        if not args.quiet:
            run, result = record["run"], record["result"]
            print(f"{run['scenario']:<10} {run['controller']:<12} {result['outcome']:<12} {result['steps']:>5} steps "
                  f"{result['wall_time']:7.1f} s  {result['readings'] or 'default set'}", file=sys.stderr, flush=True)

    try:
        run_sweep(config, args.out, workers=workers, combinations=combos, on_run=on_run)
    finally:
        bar.close()
    paths = write_report(args.out, config, combos)
    print(paths["markdown"].read_text(encoding="utf-8"))
    print(f"sweep written to {args.out} in {time.perf_counter() - began:.1f} s")
    return 0
