"""The exact path on the compiled kernel: QP (3) solved to the arbiter's tolerances (solver ``"exact"``).

Every problem of a step is assembled by the OSQP build's compiled assembly, on
the smallest padding that holds them all, and solved by the compiled dual
active-set method (:mod:`reference.qp.compiled`), in one compiled loop; an answer is OPTIMAL only when it passes the KKT check
at the arbiter's tolerances (:data:`reference.qp.arbiter.ARBITER_TOLERANCES`),
so it is as exact as the arbiter's.  A problem the kernel does not settle
(an empty feasible set, a near-degenerate working set) goes to the DAQP
arbiter, which stays the arbiter of last resort; the answer's
``info["method"]`` says which.

The solver is stateless (no hot start from earlier answers), so that its
answer to a problem does not depend on what it solved before.  It is a fast
exact solver for campaigns and benchmarks; conformance and the
differential tests keep the DAQP arbiter (``"daqp"``), whose methods share
nothing with the kernel.
"""

from __future__ import annotations

import time
from functools import lru_cache
from types import MappingProxyType
from typing import Sequence

import numpy as np

from .arbiter import ARBITER_TOLERANCES, DAQPArbiter
from .compiled.lazy import kernel
from .osqp_assembly import Padding
from .problem import LocalProblem, LocalSolution
from .step_problems import alpha_bounded, problem_counts

__all__ = ["ExactKernelSolver"]

_KERNEL_NOTE = MappingProxyType({"method": "kernel"})
"""The ``info`` of an answer the kernel settled, but its residuals."""


@lru_cache(maxsize=256)
def _exact_fit(m: int, n: int, c: int, alpha_bounds: bool) -> Padding:
    """The smallest padding that holds a step whose largest counts are (m, n, c).

    No headroom: a stateless solver never grows a padding, and padded slots only cost time (the
    answers do not depend on the padding; the objective's last bit does, through its sum's order).
    """
    return Padding(m, n, c, alpha_bounds)


@lru_cache(maxsize=64)
def _no_previous(K: int) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's previous multipliers and their flags for K blocks without any: shapes (K, 0), (K,)."""
    return np.zeros((K, 0)), np.zeros(K, bool)


class ExactKernelSolver:
    """QP (3) by the compiled dual active-set method, DAQP as the last resort (solver name ``"exact"``)."""

    name = "exact"

    def __init__(self) -> None:
        self.fallback = DAQPArbiter()
        self.stats = {"kernel": 0, "fallback": 0}

    def warm(self) -> None:
        """Compile the kernel (or load it from numba's on-disk cache) now, so that the first solve
        does not pay it."""
        from .compiled import warm

        warm()

    def solve(self, problem: LocalProblem) -> LocalSolution:
        return self.solve_many([problem])[0]

    def solve_many(self, problems: Sequence[LocalProblem]) -> Sequence[LocalSolution]:
        """Solve the local QPs of one step (see the module docstring).

        Returns
        -------
        sequence of LocalSolution
            A :class:`~reference.qp.step_solutions.StepSolutions` when the
            kernel settled every problem, else a list.  As the arbiter's:
            ``z`` in ``VariableLayout`` order, ``duals`` in the spec's row
            order (OSQP sign convention), ``info`` with the ``method``
            (``"kernel"`` or the arbiter's) and the KKT residuals.
        """
        if not problems:
            return []
        began = time.perf_counter()
        K = len(problems)
        most = map(max, zip(*problem_counts(problems).tolist()))      # (K, 3) rows: faster than NumPy's max
        run = kernel().solve_problems(problems, _exact_fit(*most, alpha_bounded(problems)), *_no_previous(K),
                                      ARBITER_TOLERANCES)
        shared = (time.perf_counter() - began) / K
        answers = run.solutions(shared, (_KERNEL_NOTE,) * K)
        if not run.unsettled:                          # the common case: one array of answers
            self.stats["kernel"] += K
            return answers
        out: list[LocalSolution] = []
        for k, settled in enumerate(run.settled.tolist()):
            if settled:                                # an item is made only for a block the kernel settled
                out.append(answers[k])
                self.stats["kernel"] += 1
            else:                                      # Settled.NO
                out.append(self.fallback.solve(problems[k]))
                self.stats["fallback"] += 1
        return out
