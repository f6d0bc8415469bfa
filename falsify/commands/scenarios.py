"""``falsify scenarios``: list the built-in scenarios and the search's scenario
families, or print one as JSON (a family as one drawn example)."""

from __future__ import annotations

import argparse

import reference

from ..errors import UsageError
from ..search.family_catalog import FAMILY_DESCRIPTIONS

NAME = "scenarios"
HELP = ("list the built-in scenarios and the scenario families of `falsify search`, or print one in the "
        "scenario/1 JSON format")
EPILOG = ("A family is a random generator: --show FAMILY --seed S prints the example it draws for seed S (the "
          "same every time). Exit codes: 0 listed or printed, 2 unknown name or bad usage.")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = EPILOG
    parser.add_argument("--show", metavar="NAME",
                        help="print the built-in scenario or a drawn example of the family NAME as scenario/1 JSON")
    parser.add_argument("--seed", type=int, default=None, metavar="S",
                        help="with --show FAMILY: the seed of the drawn example (default: 0)")
    parser.add_argument("--schema", action="store_true", help="print the JSON Schema of the scenario/1 format")


def run(args: argparse.Namespace) -> int:
    if args.schema:
        print(reference.scenario.SCHEMA_FILE.read_text(encoding="utf-8"), end="")
        return 0
    if args.show:
        if args.show in FAMILY_DESCRIPTIONS:
            from ..search.shard import family_example  # hypothesis loads only to draw

            print(family_example(args.show, 0 if args.seed is None else args.seed).dumps())
            return 0
        if args.seed is not None:
            raise UsageError(f"--seed: only a family's example is drawn; {args.show!r} is not a family "
                             f"({', '.join(FAMILY_DESCRIPTIONS)})")
        print(reference.builtin_scenario(args.show).dumps())
        return 0
    width = max(len(name) for name in ("built-in scenario", *reference.builtin_names(), *FAMILY_DESCRIPTIONS))
    print(f"{'built-in scenario':<{width}} {'agents':>6} {'groups':>6} {'obstacles':>9}  description")
    for name in reference.builtin_names():
        s = reference.builtin_scenario(name)
        doc = (reference.BUILTIN_SCENARIOS[name].__doc__ or "").strip().splitlines()[0]
        print(f"{name:<{width}} {s.n_agents:>6} {len(s.group_ids):>6} {len(s.obstacles):>9}  {doc}")
    print()
    print(f"{'search family':<{width}} description (falsify scenarios --show FAMILY --seed S draws an example)")
    for name, description in FAMILY_DESCRIPTIONS.items():
        print(f"{name:<{width}} {description}")
    return 0
