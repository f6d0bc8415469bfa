"""The OSQP build's per-step kernel, compiled with numba.

Everything here works on the padded arrays of the OSQP build
(:mod:`reference.qp.osqp_assembly`) with loops over blocks and rows inside
compiled code.  Nothing of it is imported by ``import reference``: numba and
the kernels load on the first solve that uses them, and compiled kernels are
kept in numba's on-disk cache, so only the first run on a machine compiles
(``docs/architecture.md``).  The cvxpy reference and the certificate check
never use this package.
"""

from __future__ import annotations

import time
from functools import cache
from types import ModuleType

__all__ = ["kernel", "warm"]


@cache
def kernel() -> ModuleType:
    """:mod:`reference.qp.compiled.pipeline`, imported on the first call (the first that imports numba)."""
    from . import pipeline

    return pipeline


def warm() -> float:
    """Compile (or load from the cache) every kernel the OSQP build uses; the seconds it took.

    One solve of a small step through the OSQP build: a process that calls
    this first (``python -m reference.qp.compiled``, the README's set-up
    commands) spares the processes it starts the compilation.
    """
    import numpy as np

    from ..osqp_build import OSQPBuildSolver
    from ..problem import LocalProblem, QPParams

    began = time.perf_counter()
    problem = LocalProblem(
        agent=0, pose=np.array([0.0, 0.0, 0.0]), goal=np.array([3.0, 0.0]), u_prev=np.array([0.3, 0.0]),
        neighbour_ids=np.array([1]), neighbour_poses=np.array([[0.3, 0.0, np.pi]]),
        neighbour_controls=np.array([[0.3, 0.0]]), n_connected=1, obstacle_ids=np.array([0]),
        obstacle_points=np.array([[0.0, 0.5]]), obstacle_curvature=np.array([0.2]), params=QPParams())
    solver = OSQPBuildSolver()
    solver.solve_many([problem, problem])       # the dual active-set method
    solver.solve_many([problem, problem])       # the hot start
    return time.perf_counter() - began
