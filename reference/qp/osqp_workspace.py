"""One OSQP workspace of the OSQP build (:mod:`reference.qp.osqp_build`) and what its solves report.

:class:`Workspace` is a thin, fast handle on one OSQP problem, set up once
and then updated in place; :func:`osqp_info` turns OSQP's info into the
entries of ``LocalSolution.info``, :data:`EXACT_INFO` stands in for it where
no OSQP solve was needed, and :func:`solve_status` maps OSQP's status and
the KKT check to a :class:`~reference.qp.problem.SolveStatus`.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

import numpy as np
import scipy.sparse as sp

from .kkt import farkas_certificate_ok
from .osqp_batch import QPBatch
from .osqp_settings import OSQPStatus
from .problem import SolveStatus

__all__ = ["Workspace", "EXACT_INFO", "osqp_info", "solved", "solve_status"]

_OSQP_INFTY = 1e30
_SOLVED = (OSQPStatus.SOLVED, OSQPStatus.SOLVED_INACCURATE)
_PRIMAL_INFEASIBLE = (OSQPStatus.PRIMAL_INFEASIBLE, OSQPStatus.PRIMAL_INFEASIBLE_INACCURATE)


class Workspace:
    """One OSQP problem, set up once and then updated in place.

    Uses the extension object behind ``osqp.OSQP`` directly for the hot-path
    calls (``update_data_vec``, ``update_data_mat``, ``solve``), which avoids
    the Python wrapper's per-call bookkeeping, and falls back to the public
    methods when that object is not there.
    """

    __slots__ = ("wrapper", "raw", "n", "m")

    def __init__(self, P: sp.csc_matrix, q: np.ndarray, A: sp.csc_matrix, l: np.ndarray, u: np.ndarray,
                 settings: dict[str, Any]) -> None:
        import osqp

        self.wrapper = osqp.OSQP()
        self.wrapper.setup(P, q, A, l, u, **settings)
        raw = getattr(self.wrapper, "_solver", None)
        self.raw = raw if all(hasattr(raw, a) for a in ("update_data_vec", "update_data_mat", "solve", "solution", "info")) else None
        self.n, self.m = A.shape[1], A.shape[0]

    @classmethod
    def for_block(cls, batch: QPBatch, k: int, settings: dict[str, Any]) -> "Workspace":
        """A workspace holding block ``k`` of ``batch`` alone, on its padded pattern."""
        pat = batch.pattern
        return cls(pat.P_matrix(batch.P[k]), batch.q[k], pat.A_matrix(batch.A[k]), batch.l[k], batch.u[k], settings)

    def update(self, q: np.ndarray, l: np.ndarray, u: np.ndarray, Ax: np.ndarray, Px: np.ndarray | None) -> None:
        if self.raw is None:
            kwargs: dict[str, Any] = {"q": q, "l": l, "u": u, "Ax": Ax}
            if Px is not None:
                kwargs["Px"] = Px
            self.wrapper.update(**kwargs)
            return
        self.raw.update_data_vec(q=q, l=np.maximum(l, -_OSQP_INFTY), u=np.minimum(u, _OSQP_INFTY))
        self.raw.update_data_mat(P_x=Px, P_i=None, A_x=Ax, A_i=None)

    def warm_start(self, x: np.ndarray, y: np.ndarray) -> None:
        if self.raw is None:
            self.wrapper.warm_start(x=x, y=y)
        else:
            self.raw.warm_start(x, y)

    def solve(self) -> tuple[np.ndarray, np.ndarray, Any, np.ndarray | None]:
        """(x, y, info, prim_inf_cert) after one solve (arrays copied)."""
        if self.raw is None:
            r = self.wrapper.solve(raise_error=False)
            return np.array(r.x), np.array(r.y), r.info, np.array(r.prim_inf_cert)
        self.raw.solve()
        sol = self.raw.solution
        info = self.raw.info
        cert = np.array(sol.prim_inf_cert) if info.status_val in _PRIMAL_INFEASIBLE else None
        return np.array(sol.x), np.array(sol.y), info, cert


def solved(info: Any) -> bool:
    """Whether OSQP's ``info`` reports a solution (solved, or solved inaccurately)."""
    return info.status_val in _SOLVED


def solve_status(batch: QPBatch, k: int, passed: bool, info: dict[str, Any], cert: np.ndarray | None) -> SolveStatus:
    """The status of block ``k``: OPTIMAL when the KKT check ``passed``, else what OSQP's status allows.

    Records in ``info`` whether an infeasibility claim's Farkas certificate holds.
    """
    if passed:
        return SolveStatus.OPTIMAL
    if info.get("infeasible"):
        return SolveStatus.INFEASIBLE
    code = info.get("osqp_status_val")
    if code in _PRIMAL_INFEASIBLE:
        # An approximate Farkas certificate proves nothing here (the alphas
        # are unbounded; near-degenerate rows give ones for feasible QPs):
        # INFEASIBLE comes only from the exact test of the recovery.
        info["farkas_certificate_ok"] = bool(cert is not None and farkas_certificate_ok(batch, k, cert))
        return SolveStatus.ERROR          # an unverified infeasibility claim: no usable z
    if code in (OSQPStatus.DUAL_INFEASIBLE, OSQPStatus.DUAL_INFEASIBLE_INACCURATE):
        return SolveStatus.UNBOUNDED
    if code in (OSQPStatus.MAX_ITER_REACHED, OSQPStatus.TIME_LIMIT_REACHED):
        return SolveStatus.MAX_ITER
    if code in _SOLVED:
        return SolveStatus.INACCURATE
    return SolveStatus.ERROR


def _exact_info(how: str) -> MappingProxyType:
    return MappingProxyType({"osqp_status": f"not called ({how})", "osqp_status_val": int(OSQPStatus.NOT_CALLED),
                             "iterations": 0, "polished": False, "osqp_run_time": 0.0, "setup": False,
                             "hot_start": how == "hot-start", "settled_by": how})


EXACT_INFO = {"hot-start": _exact_info("hot-start"), "active-set": _exact_info("active-set"), None: {}}
"""The info of a block settled without OSQP, by the method that settled it (None: OSQP's info replaces it)."""


def osqp_info(info: Any, fresh: bool) -> dict[str, Any]:
    """OSQP's ``info`` of one solve as entries of ``LocalSolution.info`` (``fresh``: the workspace was just set up)."""
    return {
        "osqp_status": str(info.status), "osqp_status_val": int(info.status_val), "iterations": int(info.iter),
        "polished": int(info.status_polish) == 1, "osqp_run_time": float(info.run_time), "setup": fresh, "hot_start": False,
    }
