"""The kernel for the solvers that call it, imported on their first solve.

Of :mod:`reference.qp.compiled` the solvers import only this module (and
the package's ``__init__``, which imports nothing heavy): :func:`kernel`
imports the pipeline, and numba with it, on its first call, so that
importing a solver, ``--help`` or ``falsify scenarios`` never loads numba.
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
