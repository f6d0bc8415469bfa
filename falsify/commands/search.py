"""``falsify search``: a falsification campaign against the paper's guarantees."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import reference

from ..campaign import ENGINES, CampaignConfig, run_campaign
from ..controllers import ControllerSpec
from ..errors import UsageError
from ..evaluate import DEFAULT_PROPERTIES
from ..gate.external import command_spec
from ..progress import Progress
from .report import write_report
from ..strategies import FAMILIES

NAME = "search"
HELP = "search for counterexamples: a parallel, resumable falsification campaign"

DEFAULT_CONTROLLER = "hierarchical"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--family", action="append", metavar="F", choices=list(FAMILIES),
                        help=f"scenario family (repeatable; default: all of {', '.join(FAMILIES)})")
    parser.add_argument("--controller", default=None, metavar="C",
                        help=f"built-in controller or MODULE:FACTORY (default: {DEFAULT_CONTROLLER})")
    parser.add_argument("--controller-cmd", metavar="'CMD ARGS'",
                        help="an external candidate speaking step-protocol/1 on its standard input and output (docs/gate.md)")
    parser.add_argument("--solver", metavar="S", help=f"QP solver for QP-based controllers (default: {reference.DEFAULT_SOLVER})")
    parser.add_argument("--properties", metavar="IDS",
                        help="comma-separated property ids that count as violations (default: %s)" % ",".join(DEFAULT_PROPERTIES))
    parser.add_argument("--budget", type=int, default=100, metavar="N", help="scenarios to generate (default: 100)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="campaign seed (default: 0)")
    parser.add_argument("--workers", type=int, default=None, metavar="K",
                        help="local worker processes (default: the number of CPUs)")
    parser.add_argument("--dask", metavar="ADDRESS", help="run the shards on the Dask scheduler at ADDRESS instead")
    parser.add_argument("--engine", action="append", choices=ENGINES, metavar="E",
                        help="search engine: hypothesis and/or optimizer (repeatable; default: both)")
    parser.add_argument("--shard-size", type=int, default=10, metavar="N", help="scenarios per shard (default: 10)")
    parser.add_argument("--steps", type=int, metavar="N", help="override every scenario's max_steps")
    parser.add_argument("--no-confirm", action="store_true", help="do not re-run counterexamples with the cvxpy reference")
    parser.add_argument("--no-shrink", action="store_true", help="do not minimise counterexamples")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="campaign directory; rerunning the same command resumes it")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def parse_properties(text: str | None) -> tuple[str, ...]:
    import properties

    if not text:
        return DEFAULT_PROPERTIES
    ids = tuple(p.strip() for p in text.split(",") if p.strip())
    known = set(properties.property_ids())
    unknown = [p for p in ids if p not in known]
    if unknown:
        raise UsageError(f"--properties: unknown property {unknown[0]!r} (known: {', '.join(sorted(known))})")
    return ids


def run(args: argparse.Namespace) -> int:
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise UsageError(f"--workers: expected a positive integer, got {workers}")
    kind = args.controller or DEFAULT_CONTROLLER
    if args.controller_cmd is not None and (args.controller or args.solver):
        raise UsageError("--controller-cmd: an external candidate takes neither --controller nor --solver")
    controller = command_spec(args.controller_cmd) if args.controller_cmd is not None else ControllerSpec(kind, args.solver)
    config = CampaignConfig(
        families=tuple(args.family or FAMILIES), controller=controller,
        properties=parse_properties(args.properties), budget=args.budget, seed=args.seed,
        shard_size=args.shard_size, engines=tuple(args.engine or ENGINES), steps=args.steps,
        confirm=not args.no_confirm, shrink=not args.no_shrink,
    )
    total = len(config.shards())
    bar = Progress(total, "search", enabled=False if args.quiet else None, unit="shards")
    counts = {"runs": 0, "violations": 0}

    def on_shard(result, done, _total) -> None:
        counts["runs"] += len(result["runs"])
        counts["violations"] += sum(bool(r["violated"]) for r in result["runs"])
        bar.update(done, runs=counts["runs"], violations=counts["violations"])

    try:
        summary = run_campaign(config, args.out, workers=workers, dask_address=args.dask, on_shard=on_shard)
    finally:
        bar.close()
    print(render_summary(summary))
    write_report(args.out)
    return 1 if summary["counterexamples"] else 0




def render_summary(summary: dict) -> str:
    cfg = summary["config"]
    lines = [
        f"campaign: {cfg['controller']['kind']}"
        + (f"[{cfg['controller']['solver']}]" if cfg["controller"].get("solver") else "")
        + f", families {', '.join(cfg['families'])}, seed {cfg['seed']}",
        f"shards {summary['shards']['done']}/{summary['shards']['total']}, scenarios {summary['scenarios_generated']}, "
        f"runs {summary['runs']} (with shrinking), violating runs {summary['violating_runs']}",
    ]
    if summary.get("scenarios_per_minute"):
        lines.append(f"throughput {summary['scenarios_per_minute']:.1f} scenarios/minute "
                     f"({summary['elapsed_s']:.1f} s this invocation)")
    violated = [r for r in summary["table"] if r["violations"]]
    if violated:
        lines.append(f"{'property':<26} {'family':<18} {'runs':>5} {'viol.':>5} {'min margin':>11}  counterexamples")
        for r in violated:
            margin = "n/a" if r["min_margin"] is None else f"{r['min_margin']:.4g}"
            lines.append(f"{r['property']:<26} {r['family']:<18} {r['runs']:>5} {r['violations']:>5} {margin:>11}  "
                         f"{', '.join(r['counterexamples']) or '-'}")
    if summary["counterexamples"]:
        lines.append("counterexamples:")
        for c in summary["counterexamples"]:
            lines.append(f"  {c['file']}  {c['property']} margin {float(c['margin']):.4g} [{c['label']}] "
                         f"{c['agents']} agents, {c['obstacles']} obstacles")
    else:
        lines.append("no counterexample found")
    return "\n".join(lines)
