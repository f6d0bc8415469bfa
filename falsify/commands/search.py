"""``falsify search``: a falsification campaign against the paper's guarantees."""

from __future__ import annotations

import argparse
import os
import re
import sys
from pathlib import Path

import reference
from reports.campaigns import campaign_summary_text

from ..errors import UsageError
from ..horizon import BOUNDED_PROPERTIES
from ..progress import Progress
from ..reading_args import add_reading_arguments, reading_choice
from ..search.family_catalog import FAMILY_NAMES
from ..spec_arg import add_spec_argument, register_spec, spec_requirements

NAME = "search"
HELP = "search for counterexamples: a parallel, resumable falsification campaign"

DEFAULT_CONTROLLER = "hierarchical"

EPILOG = (
    "The budget is dealt round-robin over the cells family x engine (all families with hypothesis first, then "
    "with the optimizer); cells it cannot reach are named before the search starts. Every run is checkpointed: "
    "rerunning the same command after a kill, Ctrl-C or --max-time resumes the campaign and finds exactly what "
    "an uninterrupted one finds. With --steps, violations of " + " and ".join(BOUNDED_PROPERTIES) + " on runs cut "
    "short by the step cap are reported as bounded horizon and are not counterexamples unless --count-bounded. "
    "Exit codes: 0 no violation found, 1 a counterexample or a violating scenario found (also when stopped by "
    "--max-time), 2 bad usage or bad input."
)

# A scheduler address with a port: tcp://host:8786, host:8786, tls://[::1]:8786.
_DASK_ADDRESS = re.compile(r"^(?:[a-z]+://)?(?:\[[0-9a-fA-F:]+\]|[^:/\s\[\]]+):\d+/?$")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..evaluate import DEFAULT_PROPERTIES
    from ..search.campaign_config import ENGINES
    from ..search.engines.optimizers import DEFAULT_OPTIMIZER, OPTIMIZERS

    parser.epilog = EPILOG
    parser.add_argument("--family", action="append", metavar="F", choices=list(FAMILY_NAMES),
                        help=f"scenario family (repeatable; default: all of {', '.join(FAMILY_NAMES)}; "
                             "`falsify scenarios` describes them)")
    parser.add_argument("--controller", default=None, metavar="C",
                        help=f"built-in controller or MODULE:FACTORY (default: {DEFAULT_CONTROLLER})")
    parser.add_argument("--controller-cmd", metavar="'CMD ARGS'",
                        help="an external candidate speaking step-protocol/1 on its standard input and output (docs/gate.md)")
    parser.add_argument("--solver", metavar="S", help=f"QP solver for QP-based controllers (default: {reference.DEFAULT_SOLVER})")
    parser.add_argument("--properties", metavar="IDS",
                        help="comma-separated property ids or families (safety, connectivity, ...) that count as "
                             "violations (default: %s)" % ", ".join(DEFAULT_PROPERTIES))
    parser.add_argument("--budget", type=int, default=100, metavar="N",
                        help="scenarios to generate, shared by the cells (default: 100)")
    parser.add_argument("--seed", type=int, default=0, metavar="S", help="campaign seed (default: 0)")
    parser.add_argument("--workers", type=int, default=None, metavar="K",
                        help="local worker processes (default: the number of CPUs)")
    parser.add_argument("--dask", metavar="ADDRESS",
                        help="run the shards on the Dask scheduler at ADDRESS (tcp://HOST:PORT) instead")
    parser.add_argument("--engine", action="append", choices=ENGINES, metavar="E",
                        help="search engine: hypothesis and/or optimizer (repeatable; default: both)")
    parser.add_argument("--optimizer", default=DEFAULT_OPTIMIZER, choices=list(OPTIMIZERS), metavar="NAME",
                        help=f"optimizer of the optimizer engine: {', '.join(OPTIMIZERS)} (default: %(default)s; "
                             "random is uniform sampling of the same perturbation box, the baseline)")
    add_spec_argument(parser, "is searched for a violation: the optimizer engine minimises its robustness, and "
                              "a violation is a counterexample; without --properties only the requirements count")
    parser.add_argument("--shard-size", type=int, default=10, metavar="N",
                        help="largest number of scenarios per shard (default: 10); an optimizer shard has at least "
                             "40, so that the optimizer climbs past its first population")
    parser.add_argument("--steps", type=int, metavar="N", help="override every scenario's max_steps")
    parser.add_argument("--count-bounded", action="store_true",
                        help="count " + " and ".join(BOUNDED_PROPERTIES) + " violations of runs cut short by "
                             "--steps as counterexamples")
    parser.add_argument("--max-time", metavar="DURATION",
                        help="stop starting runs after DURATION (30s, 5m, 1h30m); the runs in flight finish, "
                             "everything found is written, and the same command resumes")
    parser.add_argument("--no-confirm", action="store_true", help="do not re-run counterexamples with the cvxpy reference")
    parser.add_argument("--no-shrink", action="store_true", help="do not minimise counterexamples")
    parser.add_argument("--out", required=True, type=Path, metavar="DIR",
                        help="campaign directory; rerunning the same command resumes it")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    add_reading_arguments(parser, subject="the controller searched")


def parse_properties(text: str | None) -> tuple[str, ...]:
    """Property ids from ``--properties`` (ids, families or ``all``)."""
    import properties

    from ..evaluate import DEFAULT_PROPERTIES

    if not text:
        return DEFAULT_PROPERTIES
    try:
        return properties.select(text.split(","))
    except properties.PropertyError as exc:
        raise UsageError(f"--properties: {exc}") from None


def check_dask_address(address: str | None) -> None:
    """Refuse a scheduler address without a port (``--dask localhost``)."""
    if address is not None and not _DASK_ADDRESS.match(address):
        raise UsageError(f"--dask {address}: expected a scheduler address with a port, such as "
                         "tcp://localhost:8786")


def run(args: argparse.Namespace) -> int:
    from ..controllers import ControllerSpec
    from ..durations import parse_duration
    from ..gate.external import command_spec
    from ..search.campaign import ENGINES, CampaignConfig, run_campaign
    from .report import prepare_report, write_report

    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise UsageError(f"--workers: expected a positive integer, got {workers}")
    check_dask_address(args.dask)
    max_time = None if args.max_time is None else parse_duration(args.max_time, "--max-time")
    kind = args.controller or DEFAULT_CONTROLLER
    if args.controller_cmd is not None and (args.controller or args.solver):
        raise UsageError("--controller-cmd: an external candidate takes neither --controller nor --solver")
    choice = reading_choice(args)
    if args.controller_cmd is not None and choice:
        raise UsageError("--reading: an external candidate (--controller-cmd) runs under its own readings")
    controller = (command_spec(args.controller_cmd) if args.controller_cmd is not None
                  else ControllerSpec(kind, args.solver, readings=choice.for_controller(kind)))
    requirements = spec_requirements(args.spec)
    config = CampaignConfig(
        families=tuple(args.family or FAMILY_NAMES), controller=controller,
        properties=(*register_spec(requirements),
                    *(parse_properties(args.properties) if args.properties or not requirements else ())),
        budget=args.budget,
        seed=args.seed, requirements=tuple((r.name, r.formula) for r in requirements),
        shard_size=args.shard_size, engines=tuple(args.engine or ENGINES), steps=args.steps,
        confirm=not args.no_confirm, shrink=not args.no_shrink, count_bounded=args.count_bounded,
        optimizer=args.optimizer,
    )
    unreachable = config.unreachable()
    if unreachable:
        print(f"search: the budget of {config.budget} scenarios reaches {len(config.cells()) - len(unreachable)} of "
              f"{len(config.cells())} cells; not run: {', '.join(c.name for c in unreachable)} "
              f"(--budget {len(config.cells())} or more runs them all)", file=sys.stderr)
    bar = Progress(config.budget, "search", enabled=not args.quiet, unit="scenarios")

    def on_progress(p) -> None:
        figures = {"shrink runs": p.shrink_runs} if config.shrink else {}
        figures.update({"confirmation runs": p.confirmation_runs, "violating": p.violating_scenarios})
        bar.update(p.scenarios_generated, **figures)

    try:
        summary = run_campaign(config, args.out, workers=workers, dask_address=args.dask, max_time=max_time,
                               on_progress=on_progress, on_idle=prepare_report)
    finally:
        bar.close()
    print(campaign_summary_text(summary))
    write_report(args.out)
    return 1 if summary["counterexamples"] or summary["violating_scenarios"] else 0
