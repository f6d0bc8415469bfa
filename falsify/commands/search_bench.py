"""``falsify search-bench``: the search engines against uniform random sampling (see falsify.experiments.search_bench)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from reference import schemas
from reference.json_numbers import json_text

from ..errors import FalsifyError, UsageError
from ..progress import Progress

NAME = "search-bench"
HELP = ("the falsification benchmark: each search engine against uniform random sampling with the same budget of "
        "simulations, on a fixed suite of problems (success rate, median simulations to the first violation, "
        "size of the shrunk counterexample, wall time)")

QUICK = {"budget": 20, "seeds": 2}
FULL = {"budget": 150, "seeds": 10}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..experiments.search_bench import BENCH_ENGINES, problems

    names = [p.name for p in problems()]
    parser.epilog = "Problems: " + "; ".join(f"{p.name} ({p.property_id}, {p.controller.kind}): {p.note}"
                                             for p in problems()) + ". Exit codes: 0 done, 2 bad usage."
    parser.add_argument("--problem", action="append", metavar="NAME", choices=names,
                        help=f"a problem (repeatable; default all {len(names)}: {', '.join(names)})")
    parser.add_argument("--engine", action="append", metavar="E", choices=list(BENCH_ENGINES),
                        help=f"an engine (repeatable; default all: {', '.join(BENCH_ENGINES)}; random is the baseline "
                             "and is always run)")
    parser.add_argument("--budget", type=int, metavar="N",
                        help=f"simulations per engine and seed (default {FULL['budget']}, --quick {QUICK['budget']})")
    parser.add_argument("--seeds", type=int, metavar="K",
                        help=f"seeds 0..K-1 per engine (default {FULL['seeds']}, --quick {QUICK['seeds']})")
    parser.add_argument("--quick", action="store_true", help="a small budget and two seeds (a smoke run)")
    parser.add_argument("--workers", type=int, metavar="K", help="worker processes (default: the CPU count)")
    parser.add_argument("--out", type=Path, metavar="DIR",
                        help="append every finished run to DIR/runs.jsonl and write DIR/summary.json; rerunning "
                             "resumes from it")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from reports.search_bench_text import render_search_bench

    from ..experiments import search_bench

    preset = QUICK if args.quick else FULL
    budget = preset["budget"] if args.budget is None else args.budget
    seeds = preset["seeds"] if args.seeds is None else args.seeds
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    for name, value in (("--budget", budget), ("--seeds", seeds), ("--workers", workers)):
        if value < 1:
            raise UsageError(f"{name}: expected a positive integer, got {value}")
    names = args.problem or [p.name for p in search_bench.problems()]
    engines = list(dict.fromkeys(["random", *(args.engine or search_bench.BENCH_ENGINES)]))
    total = len(names) * len(engines) * seeds
    bar = Progress(total, "search-bench", enabled=not args.quiet, unit="runs")
    try:
        runs = search_bench.run_bench(names, engines, range(seeds), budget, args.out, workers=workers,
                                      on_run=lambda run, done, _: bar.update(done, now=f"{run.problem} {run.engine}"))
    except FalsifyError as exc:
        raise UsageError(str(exc)) from None
    finally:
        bar.close()
    rows = search_bench.summarise(runs)
    print(render_search_bench(rows))
    if args.out is not None:
        summary = {"schema": schemas.SEARCH_BENCH, "budget": budget, "seeds": seeds,
                   "rows": [r.__dict__ for r in rows]}
        (args.out / "summary.json").write_text(json_text(summary, indent=2))
        print(f"runs in {args.out / 'runs.jsonl'}, summary in {args.out / 'summary.json'}")
    return 0
