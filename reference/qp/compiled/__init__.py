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

__all__ = ["warm"]


def warm() -> float:
    """Compile (or load from the cache) every kernel the solvers call; the seconds it took.

    The two entry points, on a small step: the one-call pipeline
    (:func:`~reference.qp.compiled.pipeline.solve_problems`, the OSQP build's
    and the exact path's), first without and then with previous
    multipliers, and the assembly alone
    (:func:`~reference.qp.compiled.assembly.assemble_compiled`: the blocks
    the pipeline hands back to OSQP, the OSQP build's block mode).  A process
    that calls this first (``python -m reference.qp.compiled``, the README's
    set-up commands) spares the processes it starts the compilation, and a
    solver's ``warm()`` spares its first step.
    """
    import numpy as np

    from ..osqp_assembly import padding_for
    from ..osqp_settings import KKT_CHECK
    from ..problem import LocalProblem, QPParams
    from .lazy import kernel

    began = time.perf_counter()
    problem = LocalProblem(
        agent=0, pose=np.array([0.0, 0.0, 0.0]), goal=np.array([3.0, 0.0]), u_prev=np.array([0.3, 0.0]),
        neighbour_ids=np.array([1]), neighbour_poses=np.array([[0.3, 0.0, np.pi]]),
        neighbour_controls=np.array([[0.3, 0.0]]), n_connected=1, obstacle_ids=np.array([0]),
        obstacle_points=np.array([[0.0, 0.5]]), obstacle_curvature=np.array([0.2]), params=QPParams())
    step, padding = [problem, problem], padding_for(1, 1, 1)
    pipeline = kernel()
    cold = pipeline.solve_problems(step, padding, np.zeros((2, 0)), np.zeros(2, bool), KKT_CHECK)
    pipeline.solve_problems(step, padding, cold.y, np.ones(2, bool), KKT_CHECK)
    # the assembly as an entry point of its own: a process that loads the pipeline from the cache
    # does not get it with the pipeline
    cold.batch                                   # noqa: B018
    return time.perf_counter() - began
