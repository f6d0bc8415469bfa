"""The exact arbiter: QP (3) solved by a dense active-set method (DAQP).

It is fed the OSQP build's matrices (:func:`reference.qp.osqp_assembly.assemble`,
one unpadded block per problem) and solves them to machine precision: an
active-set method ends on an exact KKT point of the final working set, with
residuals at rounding level.  When the cvxpy reference and the OSQP build
disagree, the arbiter says which one is off: compare both to it (the
differential tests do).  It does not settle an *assembly* disagreement --
it shares the OSQP build's matrices -- which is what the certificate check
(written from the spec by another hand) is for.

Registered as the local-QP solver ``"daqp"``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .hot_start import active_signs, solve_on_active_set
from .kkt import KKTTolerances, kkt_residuals
from .osqp_assembly import Padding, QPBatch, assemble
from .problem import LocalProblem, LocalSolution, SolveStatus
from .reduced import solve_reduced

__all__ = ["ArbiterSettings", "DAQPArbiter", "ARBITER_TOLERANCES", "exact_batch", "daqp_block", "reduced_block"]

ARBITER_TOLERANCES = KKTTolerances(primal=1e-11, dual=1e-9, complementarity=1e-13)
"""KKT tolerances an arbiter answer must meet to be OPTIMAL; by the bounds of
:mod:`reference.qp.kkt` it is then within ~1e-9 (stationarity) to ~4e-7
(complementarity, worst case) of the exact optimum in every component of z,
and in practice at rounding level (an exact active-set answer)."""


@dataclass(frozen=True)
class ArbiterSettings:
    """DAQP settings of the arbiter.

    ``primal_tol`` is the violation DAQP tolerates before it adds a
    constraint to the working set; at 1e-12 the final working set is the
    exact active set of the QP up to rounding.  ``methods`` lists the
    attempts in order: ``("daqp", zero_tol)`` -- DAQP's default zero_tol
    (1e-11) makes it declare feasible QPs infeasible when a barrier is
    within ~1e-7 of zero (a row whose alpha coefficient B is tiny), which
    closed loops reach routinely -- and ``("reduced", hard_ratio)``, the
    reduced-space method of :mod:`reference.qp.reduced`.
    """

    primal_tol: float = 1e-12
    dual_tol: float = 1e-12
    iter_limit: int = 10_000
    methods: tuple[tuple[str, float], ...] = (
        ("daqp", 1e-11), ("daqp", 1e-16), ("reduced", 0.0), ("reduced", 1e-9), ("daqp", 1e-20), ("reduced", 1e-7),
    )
    tolerances: KKTTolerances = field(default_factory=lambda: ARBITER_TOLERANCES)



def daqp_block(batch: QPBatch, k: int, *, zero_tol: float = 1e-11, primal_tol: float = 1e-12,
               iter_limit: int = 10_000) -> tuple[np.ndarray, np.ndarray] | None:
    """DAQP on padded block ``k`` of ``batch`` as it stands (all OSQP rows as
    general constraints); the padded (z, y) in OSQP's sign convention, or
    None when DAQP reports no optimum."""
    import daqp

    pat = batch.pattern
    A = np.ascontiguousarray(pat.A_matrix(batch.A[k]).toarray())
    x, _f, flag, info = daqp.solve(np.diag(batch.P[k]), batch.q[k], A, batch.u[k].copy(), batch.l[k].copy(),
                                   primal_tol=primal_tol, zero_tol=zero_tol, iter_limit=iter_limit)
    if int(flag) != 1:
        return None
    return np.asarray(x, float), np.asarray(info["lam"], float)


def reduced_block(batch: QPBatch, k: int, hard_ratio: float = 0.0) -> str | tuple[np.ndarray, np.ndarray] | None:
    """The reduced-space method of :mod:`reference.qp.reduced` on block ``k``:
    ``"infeasible"`` (exact emptiness test), the padded (z, y), or None."""
    H, f, G, lo, hi = batch.dense(k)
    zlo, zhi = batch.bounds(k)
    r = solve_reduced(H, f, G, lo, hi, zlo, zhi, hard_ratio=hard_ratio)
    if r.status == "infeasible":
        return "infeasible"
    if r.status != "optimal":
        return None
    duals = np.concatenate((r.y_rows, r.y_bounds[:2], r.y_bounds[2:-2] if batch.alpha_rows(k) else []))
    return batch.padded_z(k, r.x), batch.padded_duals(k, duals)


def exact_batch(problem: LocalProblem) -> QPBatch:
    """The unpadded block of ``problem`` (padding equal to its counts)."""
    p = problem.params
    bounded = math.isfinite(p.alpha_min) or math.isfinite(p.alpha_max)
    padding = Padding(problem.n_obstacles, problem.n_neighbours, problem.n_connected, bounded)
    return assemble([problem], padding)


class DAQPArbiter:
    """Exact dense active-set solver of QP (3) (solver name ``"daqp"``).

    Parameters
    ----------
    settings : ArbiterSettings, optional
    """

    name = "daqp"

    def __init__(self, settings: ArbiterSettings | None = None) -> None:
        self.settings = settings or ArbiterSettings()

    def solve(self, problem: LocalProblem) -> LocalSolution:
        """Solve one local QP (3) exactly.

        Methods are tried in the order of ``ArbiterSettings.methods`` --
        DAQP, then the reduced-space method of :mod:`reference.qp.reduced`
        -- and the first answer that passes the KKT check at
        :data:`ARBITER_TOLERANCES` is returned as OPTIMAL.  INFEASIBLE needs
        both DAQP and the reduced method (whose emptiness test of the input
        polygon is exact) to agree; otherwise the answer with the smallest
        residuals is returned as INACCURATE.

        Returns
        -------
        LocalSolution
            ``z`` in ``VariableLayout`` order, ``duals`` in the spec's row
            order (the rows of ``certificate.row_labels``: (3b)-(3i), the box
            (3j), the alpha bounds when finite; OSQP sign convention),
            ``info`` with the ``method`` that produced it,
            ``attempts``, and the KKT residuals ``prim_res``, ``dual_res``,
            ``comp_res``.
        """
        import daqp

        began = time.perf_counter()
        batch = exact_batch(problem)
        H, f, G, lo_rows, hi_rows = batch.dense(0)
        lo_z, hi_z = batch.bounds(0)
        s = self.settings
        args = (np.diag(H), f, np.ascontiguousarray(G), np.concatenate((hi_z, hi_rows)), np.concatenate((lo_z, lo_rows)))
        best = None
        infeasible_votes = {"daqp": False, "reduced": False}
        attempts = 0
        for method, value in s.methods:
            attempts += 1
            if method == "daqp":
                x, _fval, flag, info = daqp.solve(*args, primal_tol=s.primal_tol, dual_tol=s.dual_tol,
                                                  zero_tol=value, iter_limit=s.iter_limit)
                if int(flag) == -1:
                    infeasible_votes["daqp"] = True
                if int(flag) != 1:
                    continue
                x = np.asarray(x, float)
                lam = np.asarray(info["lam"], float)
                y_bounds = lam[:x.size]                               # DAQP: bounds first
                duals = np.concatenate((lam[x.size:], y_bounds[:2], y_bounds[2:-2] if batch.alpha_rows(0) else []))
            else:
                r = solve_reduced(H, f, G, lo_rows, hi_rows, lo_z, hi_z, hard_ratio=value)
                if r.status == "infeasible" and value == 0.0:   # exact only without hard rows added
                    infeasible_votes["reduced"] = True
                if r.status != "optimal":
                    continue
                x = r.x
                duals = np.concatenate((r.y_rows, r.y_bounds[:2], r.y_bounds[2:-2] if batch.alpha_rows(0) else []))
            z_pad, y_pad = batch.padded_z(0, x), batch.padded_duals(0, duals)
            res = kkt_residuals(batch, z_pad[None], y_pad[None])
            if not bool(res.passed(s.tolerances)[0]):
                # near a barrier boundary (multipliers ~1/B) both methods can miss the check by
                # rounding; one exact re-solve on the candidate's active set settles it
                zp, yp, held = solve_on_active_set(batch, active_signs(y_pad[None]))
                polished = kkt_residuals(batch, zp, yp, held=held)
                if float(polished.score(s.tolerances)[0]) < float(res.score(s.tolerances)[0]):
                    z_pad, y_pad, res = zp[0], yp[0], polished
                    x, duals = batch.spec_z(0, z_pad), batch.spec_duals(0, y_pad)
            score = float(res.score(s.tolerances)[0])
            if best is None or score < best[0]:
                best = (score, method, value, x, duals, z_pad, res)
            if bool(res.passed(s.tolerances)[0]):
                break
        elapsed = time.perf_counter() - began
        if best is None:
            status = SolveStatus.INFEASIBLE if all(infeasible_votes.values()) else SolveStatus.ERROR
            return LocalSolution(u=np.full(2, np.nan), status=status, solve_time=elapsed,
                                 info={"method": None, "attempts": attempts, "infeasible_votes": dict(infeasible_votes)})
        _score, method, value, x, duals, z_pad, res = best
        passed = bool(res.passed(s.tolerances)[0])
        return LocalSolution(
            u=x[:2].copy(),
            status=SolveStatus.OPTIMAL if passed else SolveStatus.INACCURATE,
            objective=float(batch.objective(z_pad[None])[0]),
            z=x,
            duals=duals,
            solve_time=elapsed,
            info={"method": method, "method_setting": value, "attempts": attempts,
                  "prim_res": float(res.primal[0]), "dual_res": float(res.dual[0]),
                  "comp_res": float(res.complementarity[0])},
        )

    def solve_many(self, problems: Sequence[LocalProblem]) -> list[LocalSolution]:
        """``solve`` of each problem (the arbiter is not on the hot path)."""
        return [self.solve(p) for p in problems]
