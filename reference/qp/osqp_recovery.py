"""The recovery of the OSQP build (:mod:`reference.qp.osqp_build`): an answer that passes the KKT check.

A block whose answer fails the KKT check (OSQP at its iteration cap, an
inexact polish, a false infeasibility claim) is solved again by
:func:`recover`, by exact methods on the same padded block
(``recover_with="daqp"``) or by OSQP at a tighter tolerance
(``recover_with="osqp"``).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

import numpy as np

from .hot_start import active_signs, solve_on_active_set
from .kkt import kkt_residuals
from .osqp_batch import QPBatch
from .osqp_settings import OSQPBuildSettings
from .osqp_workspace import Workspace
from .problem import LocalProblem, SolveStatus

__all__ = ["RecoveryOutcome", "Recovery", "recover"]


class RecoveryOutcome(enum.Enum):
    """What :func:`recover` found for a block."""

    FOUND = "found"
    """An answer that passes the KKT check."""
    INFEASIBLE = "infeasible"
    """The exact emptiness test: the block's feasible set is empty."""
    FAILED = "failed"
    """Neither an answer nor a proof of emptiness."""


@dataclass(frozen=True, eq=False)
class Recovery:
    """The result of :func:`recover`.

    Attributes
    ----------
    outcome : RecoveryOutcome
    z, y : ndarray or None
        The padded primal and dual answer (FOUND only).
    how : str or None
        The method that found them (``"active-set"``, ``"daqp"``, ``"reduced"``, ``"arbiter"``, ``"osqp"``,
        with ``"+active-set"`` when re-solved on its own active set; FOUND only).
    held : ndarray or None
        The rows an exact re-solve held, or None.
    """

    outcome: RecoveryOutcome
    z: np.ndarray | None = None
    y: np.ndarray | None = None
    how: str | None = None
    held: np.ndarray | None = None

    @classmethod
    def of(cls, answer: tuple | None) -> "Recovery":
        """FOUND from a ``(z, y, how, held)`` answer, FAILED from None."""
        return cls(RecoveryOutcome.FAILED) if answer is None else cls(RecoveryOutcome.FOUND, *answer)


_INFEASIBLE = Recovery(RecoveryOutcome.INFEASIBLE)


def recover(batch: QPBatch, k: int, z0: np.ndarray, y0: np.ndarray, problem: LocalProblem,
            settings: OSQPBuildSettings) -> Recovery:
    """An answer for block ``k`` (``problem``) that passes the KKT check, or None.

    First the exact re-solve on the active set of ADMM's answer
    (:mod:`reference.qp.hot_start`; ``"active-set"``); then
    ``recover_with="daqp"`` (default): the exact active-set method of the
    arbiter on the same padded block, at DAQP's default and at a tiny
    ``zero_tol`` (see :mod:`reference.qp.arbiter`), the exact emptiness
    test (INFEASIBLE), and last the arbiter itself on the
    unpadded problem (``"arbiter"``: where several hard rows (B = 0) meet
    at a vertex, the multipliers are not unique and the padded block's
    can grow to ~1e30, failing the check on rounding); ``"osqp"``: OSQP
    again, warm-started, at ``recover_eps``.  A candidate that misses the
    check by rounding (multipliers ~1/B near a barrier boundary) is
    re-solved once on its own active set.

    Returns
    -------
    Recovery
        FOUND with ``z`` and ``y`` padded, ``how`` the method that found
        them, ``held`` the rows an exact re-solve held (or None); INFEASIBLE;
        or FAILED.
    """
    one = batch.take(slice(k, k + 1))

    def passes(z: np.ndarray, y: np.ndarray, held: np.ndarray | None = None) -> bool:
        return bool(kkt_residuals(one, z[None], y[None], held=held).passed(settings.kkt)[0])

    def resolved(y: np.ndarray, how: str):
        """The exact re-solve on ``y``'s active set, if it passes."""
        zp, yp, held = solve_on_active_set(one, active_signs(y[None]))
        return (zp[0], yp[0], how, held[0]) if passes(zp[0], yp[0], held) else None

    def accept(z: np.ndarray, y: np.ndarray, how: str):
        return (z, y, how, None) if passes(z, y) else resolved(y, f"{how}+active-set")

    if np.isfinite(y0).all() and (answer := resolved(y0, "active-set")) is not None:
        return Recovery.of(answer)
    if settings.recover_with == "daqp":
        return _exactly(batch, k, problem, accept)
    ws = Workspace.for_block(batch, k, settings.recovery_settings())
    if np.isfinite(z0).all() and np.isfinite(y0).all() and np.abs(z0).max(initial=0) < 1e8:
        ws.warm_start(z0, y0)
    x, yy, _info_, _cert = ws.solve()
    return Recovery.of(accept(x, yy, "osqp"))


def _exactly(batch: QPBatch, k: int, problem: LocalProblem, accept: Any) -> Recovery:
    """``recover_with="daqp"`` (see :func:`recover`): DAQP on the padded block, the reduced problem, the arbiter."""
    from .arbiter import daqp_block, reduced_block

    for zero_tol in (1e-11, 1e-16):
        found = daqp_block(batch, k, zero_tol=zero_tol)
        if found is not None and (answer := accept(found[0], found[1], "daqp")) is not None:
            return Recovery.of(answer)
    for hard_ratio in (0.0, 1e-9):
        red = reduced_block(batch, k, hard_ratio)
        if red == "infeasible":
            if hard_ratio == 0.0:        # with hard_ratio > 0 emptiness is an artefact
                return _INFEASIBLE
            continue
        if red is not None and (answer := accept(red[0], red[1], "reduced")) is not None:
            return Recovery.of(answer)
    from .arbiter import DAQPArbiter

    exact = DAQPArbiter().solve(problem)      # accepted by its own, stricter, check
    if exact.status is SolveStatus.OPTIMAL:
        return Recovery(RecoveryOutcome.FOUND, batch.padded_z(k, exact.z), batch.padded_duals(k, exact.duals), "arbiter")
    return Recovery(RecoveryOutcome.FAILED)
