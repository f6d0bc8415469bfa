"""``falsify scenarios``: list the built-in scenarios or print one as JSON."""

from __future__ import annotations

import argparse

import reference

NAME = "scenarios"
HELP = "list the built-in scenarios, or print one in the scenario/1 JSON format"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--show", metavar="NAME", help="print the scenario NAME as scenario/1 JSON")
    parser.add_argument("--schema", action="store_true", help="print the JSON Schema of the scenario/1 format")


def run(args: argparse.Namespace) -> int:
    if args.schema:
        print(reference.scenario.SCHEMA_FILE.read_text(encoding="utf-8"), end="")
        return 0
    if args.show:
        print(reference.builtin_scenario(args.show).dumps())
        return 0
    width = max(len(name) for name in ("name", *reference.builtin_names()))
    print(f"{'name':<{width}} {'agents':>6} {'groups':>6} {'obstacles':>9}  description")
    for name in reference.builtin_names():
        s = reference.builtin_scenario(name)
        doc = (reference.BUILTIN_SCENARIOS[name].__doc__ or "").strip().splitlines()[0]
        print(f"{name:<{width}} {s.n_agents:>6} {len(s.group_ids):>6} {len(s.obstacles):>9}  {doc}")
    return 0
