"""OSQP used as a straightforward implementation uses it: the ``osqp-naive`` solver of ``falsify bench``.

Every problem gets its matrices built (:mod:`reference.qp.osqp_assembly`)
and a fresh OSQP ``setup``; there is no warm start and OSQP's status is
trusted, no KKT check.  It is the baseline the OSQP build
(:mod:`reference.qp.osqp_build`) is timed against.  OSQP is imported when a
problem is solved, not with this module.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .osqp_settings import OSQPStatus
from .problem import LocalProblem, LocalSolution, SolveStatus

__all__ = ["NaiveOSQPSolver"]


class NaiveOSQPSolver:
    """OSQP as a straightforward implementation uses it: matrices built and
    ``setup`` called for every problem, no warm start, OSQP's status trusted."""

    name = "osqp-naive"

    def solve(self, problem: LocalProblem) -> LocalSolution:
        """Solve one agent's QP (3).

        Parameters
        ----------
        problem : LocalProblem

        Returns
        -------
        LocalSolution
            OPTIMAL when OSQP reports solved (``u`` the first two entries of
            ``z``), otherwise INACCURATE with ``u`` NaN and no ``z``.
        """
        import osqp

        from .osqp_assembly import Padding, assemble

        began = time.perf_counter()
        bounded = math.isfinite(problem.params.alpha_min) or math.isfinite(problem.params.alpha_max)
        batch = assemble([problem], Padding(problem.n_obstacles, problem.n_neighbours, problem.n_connected, bounded))
        pat = batch.pattern
        solver = osqp.OSQP()
        solver.setup(pat.P_matrix(batch.P[0]), batch.q[0], pat.A_matrix(batch.A[0]), batch.l[0], batch.u[0],
                     verbose=False, eps_abs=1e-6, eps_rel=1e-6, polishing=True)
        res = solver.solve(raise_error=False)
        ok = res.info.status_val == OSQPStatus.SOLVED
        z = np.asarray(res.x, float)
        return LocalSolution(u=z[:2].copy() if ok else np.full(2, np.nan),
                             status=SolveStatus.OPTIMAL if ok else SolveStatus.INACCURATE,
                             objective=float(batch.objective(z[None])[0]) if ok else math.nan,
                             z=z if ok else None, solve_time=time.perf_counter() - began)
