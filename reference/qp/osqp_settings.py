"""Settings of the OSQP build (:mod:`reference.qp.osqp_build`): OSQP's
tolerances, the recovery, the hot start and its kernel, and the KKT check
that alone decides whether an answer is OPTIMAL."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from .kkt import KKTTolerances

__all__ = ["OSQPBuildSettings", "OSQPStatus", "KKT_CHECK", "MODES", "KERNELS"]


class OSQPStatus(enum.IntEnum):
    """OSQP's ``info.status_val`` codes (``osqp.SolverStatus``), and the build's own 0.

    ``LocalSolution.info["osqp_status_val"]`` holds the plain integer.
    """

    NOT_CALLED = 0
    """The build's own: the block was settled without an OSQP solve (hot start, active set)."""
    SOLVED = 1
    SOLVED_INACCURATE = 2
    PRIMAL_INFEASIBLE = 3
    PRIMAL_INFEASIBLE_INACCURATE = 4
    DUAL_INFEASIBLE = 5
    DUAL_INFEASIBLE_INACCURATE = 6
    MAX_ITER_REACHED = 7
    TIME_LIMIT_REACHED = 8


MODES = ("per-agent", "block")
KERNELS = ("compiled", "numpy")

KKT_CHECK = KKTTolerances(primal=1e-10, dual=1e-7, complementarity=1e-9)
"""Residual tolerances a solution must meet to be OPTIMAL (see module docstring).

The primal residual is a rate error of a barrier row (units of z).  An agent
sliding along a barrier with each step's row short by r sinks to about
-r / alpha into it, so the tolerance must stay well under the properties'
1 nm safety slack: at 1e-8 a crossing run (probe=turned,
follower_target=standoff) sank two agents 4.9 nm into each other within 400
steps through hot starts that left a newly binding row 1e-9 short; at 1e-10
the deepest is 3e-11 m, at no measurable cost (the GI method or OSQP takes
the few blocks the hot start no longer settles)."""

@dataclass(frozen=True)
class OSQPBuildSettings:
    """Settings of the OSQP build.

    Attributes
    ----------
    mode : {"per-agent", "block"}
        One OSQP workspace per agent, or one block-diagonal problem per step.
    eps_abs, eps_rel : float
        OSQP's ADMM termination tolerances.
    polishing : bool
        Polish the ADMM solution (an exact solve on the guessed active set).
    max_iter : int
    check_termination : int
        ADMM iterations between termination checks.
    kkt : KKTTolerances
        The acceptance check (OPTIMAL only when it passes).
    eps_prim_inf : float
        OSQP's primal infeasibility tolerance; OSQP's default (1e-4) declares
        feasible QPs near a barrier boundary (multipliers ~1/B) infeasible
        often; every claim is checked (Farkas) and a false one recovered.
    check_dualgap : bool
        OSQP 1.x's extra duality-gap termination test.
    adaptive_rho_interval : int
        ADMM iterations between rho updates (0: OSQP decides).
    recover : bool
        Give a problem that fails the KKT check a second method (``recover_with``).
    recover_with : {"daqp", "osqp"}
        The exact active-set method (DAQP, as in the arbiter) on the same
        padded block, or OSQP again, warm-started, at ``recover_eps``.
    recover_eps : float
    recover_max_iter : int
    hot_start : bool
        Per-agent mode: first solve each agent's QP exactly without OSQP
        (``kernel``) and accept that answer when it passes the KKT check;
        ADMM runs only for the others.  False: ADMM (and the recovery) alone.
    kernel : {"compiled", "numpy"}
        The exact solves of ``hot_start``: the compiled kernel (the previous
        active set, then a dual active-set method; :mod:`reference.qp.compiled`)
        or the re-solve on the previous active set alone, batched in NumPy
        (:mod:`reference.qp.hot_start`).
    osqp : mapping
        Further OSQP settings passed through unchanged.
    """

    mode: str = "per-agent"
    eps_abs: float = 1e-4
    eps_rel: float = 1e-4
    polishing: bool = True
    max_iter: int = 400
    check_termination: int = 5
    kkt: KKTTolerances = field(default_factory=lambda: KKT_CHECK)
    eps_prim_inf: float = 1e-6
    check_dualgap: bool = False
    adaptive_rho_interval: int = 0
    recover: bool = True
    recover_with: str = "daqp"
    recover_eps: float = 1e-9
    recover_max_iter: int = 20000
    hot_start: bool = True
    kernel: str = "compiled"
    osqp: tuple[tuple[str, Any], ...] = ()

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {self.mode!r}")
        if self.recover_with not in ("daqp", "osqp"):
            raise ValueError(f"recover_with must be 'daqp' or 'osqp', got {self.recover_with!r}")
        if self.kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {KERNELS}, got {self.kernel!r}")

    def osqp_settings(self) -> dict[str, Any]:
        """Keyword settings for ``osqp.OSQP.setup``."""
        return {
            "verbose": False, "eps_abs": self.eps_abs, "eps_rel": self.eps_rel, "polishing": self.polishing,
            "max_iter": self.max_iter, "check_termination": self.check_termination, "warm_starting": True,
            "eps_prim_inf": self.eps_prim_inf, "check_dualgap": int(self.check_dualgap),
            "adaptive_rho_interval": self.adaptive_rho_interval,
            **dict(self.osqp),
        }

    def recovery_settings(self) -> dict[str, Any]:
        return {**self.osqp_settings(), "eps_abs": self.recover_eps, "eps_rel": self.recover_eps,
                "polishing": True, "max_iter": self.recover_max_iter, "check_termination": 25,
                "eps_prim_inf": min(self.eps_prim_inf, 1e-9)}
