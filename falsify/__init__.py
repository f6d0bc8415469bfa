"""Search for counterexamples to the paper's guarantees, gate other
implementations, and the ``falsify`` command line."""

from .cli import build_parser, main
from .errors import FalsifyError, UsageError
from .scenario_arg import resolve_scenario

__all__ = ["FalsifyError", "UsageError", "build_parser", "main", "resolve_scenario"]
