"""The reference's QP (3), injected into the ``continuity`` property.

:mod:`properties.continuity` knows QP (3) only through what its caller gives
it (docs/architecture.md, independent oracles).  This module gives it the
reference's: the problem description (``reference.qp.build.local_problems``),
the constraint rows of the KKT certificate
(``reference.qp.certificate.dense_qp``) and the reader of the
heading-barrier scope (``reference.qp.heading_scope.HeadingScopeRule``),
each imported on first use.  ``import falsify`` registers the property with
them (:func:`use_reference_qp`), so that every command and campaign that
checks ``continuity`` rebuilds the controller's own QPs.
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np

import properties
from properties.continuity import Continuity, ProbeQP

__all__ = ["REFERENCE_QP", "continuity", "reference_rows", "use_reference_qp"]


def _local_problems(scenario: Any, poses: np.ndarray, neighbour_controls: np.ndarray, u_prev: np.ndarray,
                    goals: np.ndarray, *, connected_edges: np.ndarray | None, neighbour_velocity: str,
                    heading_scope: Any) -> list[Any]:
    """``reference.qp.build.local_problems`` (the problem description every QP implementation shares)."""
    from reference.qp.build import local_problems

    return local_problems(scenario, poses, neighbour_controls, u_prev, goals, connected_edges=connected_edges,
                          neighbour_velocity=neighbour_velocity, heading_scope=heading_scope)


def reference_rows(problem: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """The rows ``(A, lower, upper)`` of ``problem``'s QP (3) in the certificate's assembly, or None.

    None when the certificate cannot assemble the problem (a problem of
    another shape): the strict-complementarity report then says "unknown".
    """
    from reference.qp.certificate import dense_qp   # the checker's own assembly of QP (3)

    try:
        qp = dense_qp(problem)
        return np.asarray(qp.A, float), np.asarray(qp.lower, float), np.asarray(qp.upper, float)
    except Exception:  # noqa: BLE001 - any problem the certificate cannot assemble means "unknown"
        return None


def _heading_scope(readings: Mapping[str, Any]) -> Any:
    """``HeadingScopeRule.from_values(readings)``: the scope (A38) the readings name, or None."""
    from reference.qp.heading_scope import HeadingScopeRule

    return HeadingScopeRule.from_values(readings)


REFERENCE_QP = ProbeQP(problems=_local_problems, rows=reference_rows, heading_scope=_heading_scope)
"""The reference's problem builder, constraint rows and heading-scope reader."""


def continuity(solve: Any = None, rows: Any = None) -> Continuity:
    """The ``continuity`` property with the reference's QP (3) injected.

    Parameters
    ----------
    solve : callable or LocalQPSolver, optional
        The probes' solver (``options.qp_solver`` when not given).
    rows : properties.continuity.ConstraintRows, optional
        Rows for the strict-complementarity report in place of the certificate's.
    """
    return Continuity(solve, rows, qp=REFERENCE_QP)


def use_reference_qp() -> None:
    """Register :func:`continuity` in place of the property registered by ``properties``, which is given none."""
    properties.register_property(continuity(), replace=True)
