"""``falsify paper``: reproduce the paper's evaluation (Sec. IV, Figs. 3-5, Table I)."""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import reference

from ..errors import UsageError
from ..progress import Progress
from ..reading_args import add_reading_arguments, reading_choice

if TYPE_CHECKING:  # imported where they run, so that `falsify --help` stays light
    from ..experiments.paper import Budget, PaperConfig

NAME = "paper"
HELP = ("reproduce the paper's evaluation: the proposed controller, CBF-QP and MPC (T = 10, 20) on the built-in "
        "scenarios, with outcomes, margins and times next to Table I")

_FILES = ("paper.md", "paper.json", "paper.csv")


EPILOG = (
    "Writes DIR/paper.md (table and definitions), paper.json, paper.csv and one trajectory figure per scenario "
    "(paper_SCENARIO.png). Runs are capped in steps and wall time and stopped once deadlocked; the table says which. "
    "Exit codes: 1 when a run collided, disconnected or raised, 0 otherwise (deadlocks and unavailable methods "
    "are reported, not failures), 2 for bad usage."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..experiments.paper import METHODS

    parser.epilog = EPILOG
    keys = ", ".join(m.key for m in METHODS)
    parser.add_argument("--quick", action="store_true",
                        help="a run under 10 minutes on 2 cores: fewer steps, MPC on apartment and crossing only")
    parser.add_argument("--out", type=Path, default=Path("paper-results"), metavar="DIR",
                        help="directory for paper.md, paper.json, paper.csv and the figures (default: paper-results)")
    parser.add_argument("--scenarios", metavar="LIST",
                        help="comma-separated built-in scenarios (default: the paper's "
                             f"{', '.join(reference.PAPER_SCENARIOS)}; known: {', '.join(reference.builtin_names())})")
    parser.add_argument("--methods", metavar="LIST", help=f"comma-separated methods (default: all of {keys})")
    parser.add_argument("--steps", type=int, metavar="N", help="step cap of every run")
    parser.add_argument("--wall", type=float, metavar="S", help="wall-time cap of every run (s)")
    parser.add_argument("--mpc-steps", type=int, metavar="N", help="step cap of the MPC runs (default: 600; --quick: 100 to 300)")
    parser.add_argument("--mpc-wall", type=float, metavar="S", help="wall-time cap of the MPC runs (s; default: 1800, --quick 72)")
    parser.add_argument("--deadlock-window", type=int, metavar="N",
                        help="steps of mean speed below u_min that make a run deadlocked (default: 100, --quick 50)")
    parser.add_argument("--no-figures", action="store_true", help="write no trajectory figures")
    parser.add_argument("--force", action="store_true", help="overwrite earlier results in DIR")
    parser.add_argument("--quiet", action="store_true", help="no progress output")
    add_reading_arguments(parser, subject="every method (each takes the readings that concern it)")


def _names(value: str | None, known: tuple[str, ...], option: str) -> tuple[str, ...] | None:
    if value is None:
        return None
    names = tuple(v.strip() for v in value.split(",") if v.strip())
    if not names:
        raise UsageError(f"{option}: expected a comma-separated list, got {value!r}")
    for name in names:
        if name not in known:
            raise UsageError(f"{option}: unknown name {name!r} (known: {', '.join(known)})")
    return names


def _positive(value: float | int | None, option: str) -> None:
    if value is not None and not value > 0:
        raise UsageError(f"{option}: expected a positive number, got {value}")


def build_config(args: argparse.Namespace) -> PaperConfig:
    """The configuration of ``args``: ``--quick`` or the full one, restricted and re-capped."""
    from ..experiments.paper import METHODS, Budget, full_config, quick_config

    for option in ("steps", "wall", "mpc_steps", "mpc_wall", "deadlock_window"):
        _positive(getattr(args, option), "--" + option.replace("_", "-"))
    base = quick_config() if args.quick else full_config()
    scenarios = _names(args.scenarios, reference.builtin_names(), "--scenarios") or base.scenarios
    methods = _names(args.methods, tuple(m.key for m in METHODS), "--methods") or base.methods
    mpc = {m.key for m in METHODS if m.is_mpc}
    budgets: dict[tuple[str, str], Budget | None] = {}
    for s in scenarios:
        for m in methods:
            budget = base.budget(s, m)
            if budget is None:
                if args.scenarios is None or args.methods is None:
                    budgets[(s, m)] = None  # left out by --quick unless asked for explicitly
                    continue
                budget = base.default_budget
            steps = args.mpc_steps if m in mpc and args.mpc_steps is not None else args.steps
            wall = args.mpc_wall if m in mpc and args.mpc_wall is not None else args.wall
            budgets[(s, m)] = Budget(steps=steps if steps is not None else budget.steps,
                                     wall=wall if wall is not None else budget.wall)
    changed = any(getattr(args, o) is not None for o in ("scenarios", "methods", "steps", "wall", "mpc_steps", "mpc_wall"))
    choice = reading_choice(args)
    config = replace(
        base, scenarios=scenarios, methods=methods, budgets=budgets,
        deadlock_window=args.deadlock_window or base.deadlock_window,
        name=base.name + (" (custom)" if changed or args.deadlock_window else ""),
        reading_set=choice.set_name, reading_overrides=dict(choice.overrides),
    )
    try:
        for method in METHODS:
            if method.key in methods:
                config.readings(method)
    except reference.ModelError as exc:
        raise UsageError(f"--reading: {exc}") from None
    return config


def run(args: argparse.Namespace) -> int:
    from reports.paper_figure import paper_figure_png
    from reports.paper_text import markdown_table

    from ..experiments.outcomes import Outcome
    from ..experiments.paper import run_paper
    from ..experiments.paper_report import write_report

    config = build_config(args)
    out: Path = args.out
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {out}: exists and is not a directory")
    if not args.force and any((out / f).exists() for f in _FILES):
        raise UsageError(f"--out {out}: already holds paper results; pass --force to overwrite them")
    began = time.perf_counter()
    bars: list[Progress] = []

    def on_start(scenario: str, method, budget: Budget):
        if args.quiet:
            return None
        total = budget.steps or reference.builtin_scenario(scenario).params.max_steps
        bar = Progress(total, f"{scenario} {method.key}", unit="steps")
        bars.append(bar)
        return lambda done, _total: bar.update(done)

    def on_done(result) -> None:
        if bars:
            bars.pop().close()
        if not args.quiet:
            extra = f" ({result.note})" if result.note else ""
            print(f"{result.scenario:<10} {result.label:<16} {result.outcome.value:<12} {result.steps:>5} steps "
                  f"{result.wall_time:7.1f} s{extra}", file=sys.stderr, flush=True)

    results = run_paper(config, on_start=on_start, on_done=on_done)
    if not args.no_figures:
        for name in config.scenarios:
            mine = [r for r in results if r.scenario == name]
            if mine:
                path = out / f"paper_{name}.png"
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(paper_figure_png(reference.builtin_scenario(name), mine))
    wall = time.perf_counter() - began
    write_report(results, config, out, wall_time=wall)
    print(markdown_table(results))
    unavailable = sorted({r.label for r in results if r.outcome is Outcome.UNAVAILABLE})
    if unavailable:
        print(f"not available here: {', '.join(unavailable)} (see {out / 'paper.md'})")
    print(f"results written to {out} in {wall:.1f} s")
    bad = [r for r in results if r.outcome in (Outcome.COLLIDED, Outcome.DISCONNECTED, Outcome.ERROR)]
    return 1 if bad else 0
