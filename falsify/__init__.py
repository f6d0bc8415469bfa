"""Search for counterexamples to the paper's guarantees (:mod:`falsify.search`),
gate other implementations (:mod:`falsify.gate`), run the experiments of the
paper and the benchmarks (:mod:`falsify.experiments`), and the ``falsify``
command line; the modules at the top are what all three share.

Importing the package injects the reference's QP (3) into the
``continuity`` property (:mod:`falsify.continuity_qp`).
"""

from .cli import build_parser, main
from .continuity_qp import use_reference_qp as _use_reference_qp
from .errors import FalsifyError, UsageError
from .scenario_arg import resolve_scenario

_use_reference_qp()

__all__ = ["FalsifyError", "UsageError", "build_parser", "main", "resolve_scenario"]
