"""Search for counterexamples to the paper's guarantees, gate other
implementations, and the ``falsify`` command line.

Importing the package injects the reference's QP (3) into the
``continuity`` property (:mod:`falsify.continuity_qp`).
"""

from .cli import build_parser, main
from .continuity_qp import use_reference_qp as _use_reference_qp
from .errors import FalsifyError, UsageError
from .scenario_arg import resolve_scenario

_use_reference_qp()

__all__ = ["FalsifyError", "UsageError", "build_parser", "main", "resolve_scenario"]
