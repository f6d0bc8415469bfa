"""The ``falsify`` command line.

Exit codes (docs/architecture.md): 0 nothing violated, 1 violations or divergences
found, 2 bad usage or bad input.  Bad input never produces a traceback: the
package error roots are turned into one message on standard error.
"""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

import reference

from .commands import COMMANDS
from .errors import FalsifyError

__all__ = ["main", "build_parser"]

INPUT_ERRORS: tuple[type[BaseException], ...] = (reference.ModelError, FalsifyError)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="falsify",
        description=(
            "Verification and falsification suite for the hierarchical multi-agent controller of "
            "'Deadlock Resolution in Multi-Agent Systems using Hierarchical Control'. "
            "Exit codes: 0 nothing violated, 1 violations or divergences found, 2 bad usage or bad input."
        ),
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {reference.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP[0].upper() + module.HELP[1:] + ".")
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except INPUT_ERRORS as exc:
        print(f"falsify {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"falsify {args.command}: interrupted", file=sys.stderr)
        return 130


def entry_point() -> None:
    """Console-script entry point."""
    sys.exit(main())


if __name__ == "__main__":  # pragma: no cover
    entry_point()
