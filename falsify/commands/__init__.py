"""Subcommands of the ``falsify`` command line, one module each.

Each module defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and
``run(args) -> int`` (the exit code: 0 nothing violated, 1 violations or
divergences found, 2 bad usage or bad input).
"""

from . import assess, bench, check, gate, paper, readings, replay, report, scenarios, search, search_bench, simulate

COMMANDS = (scenarios, simulate, check, search, replay, assess, gate, paper, readings, bench, search_bench, report)

__all__ = ["COMMANDS"]
