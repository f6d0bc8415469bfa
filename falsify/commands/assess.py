"""``falsify assess``: what a counterexample refutes (sturdiness, sampling, premises)."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from ..errors import UsageError

NAME = "assess"
HELP = ("assess counterexample files: sturdiness under small perturbations, sampling artifacts, theorem premises, "
        "bounded horizons (exit 1 when some file stands as a refutation, 0 when none does)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", type=Path, metavar="FILE", help="counterexample/1 JSON files")
    parser.add_argument("--trials", type=int, default=20, metavar="N",
                        help="perturbed scenarios per counterexample (default: 20)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the perturbations (default: 0)")
    parser.add_argument("--threshold", type=float, default=0.5, metavar="SHARE",
                        help="share of perturbations that must still violate for a sturdy counterexample "
                             "(default: 0.5)")
    parser.add_argument("--factor", type=int, default=10, metavar="K",
                        help="the sampling check re-runs at dt / K (default: 10)")
    parser.add_argument("--write", action="store_true", help="store the assessment in each file")


def run(args: argparse.Namespace) -> int:
    from reference.atomic import write_json_atomic

    from ..search.assessment import assess
    from ..search.counterexample import Counterexample

    if args.trials < 1 or args.factor < 2 or not 0 < args.threshold <= 1:
        raise UsageError("--trials must be >= 1, --factor >= 2 and --threshold in (0, 1]")
    loaded = [(path, Counterexample.load(path)) for path in args.files]  # bad input: exit 2 before any work
    refutations = 0
    for path, cex in loaded:
        a = assess(cex, trials=args.trials, seed=args.seed, threshold=args.threshold, factor=args.factor)
        refutations += a.refutation
        print(f"{path}: {cex.property} -- {a.standing}")
        print(f"    label       {cex.label.value}")
        if a.sturdiness is not None:
            print(f"    sturdiness  {a.sturdiness.describe()}")
        if a.sampling is not None:
            print(f"    sampling    {a.sampling.describe()}")
        if a.premises is not None:
            print(f"    premises    {'inside' if a.premises.inside else 'outside'}: {a.premises.reason}")
        if a.horizon is not None:
            print(f"    horizon     {a.horizon.describe()}")
        if a.readings is not None:
            print(f"    readings    {a.readings['summary']}")
        if args.write:
            write_json_atomic(path, dataclasses.replace(cex, assessment=a.to_json()).to_json())
    return 1 if refutations else 0
