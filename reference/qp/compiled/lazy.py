"""The kernel for the solvers that call it, imported on their first solve.

Nothing of :mod:`reference.qp.compiled` but this module is imported with
the solvers: :func:`kernel` imports the pipeline (and numba) on its first
call, so that importing a solver, ``--help`` or ``falsify scenarios`` never
loads numba.
"""

from __future__ import annotations

from functools import cache
from types import ModuleType

__all__ = ["kernel"]


@cache
def kernel() -> ModuleType:
    """:mod:`reference.qp.compiled.pipeline`, imported on the first call (the first that imports numba)."""
    from . import pipeline

    return pipeline
