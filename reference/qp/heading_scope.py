"""Which heading rows (3c), (3e) of QP (3) are imposed: the heading-barrier scope (A38).

QP (3) prints the heading barriers "for all l in M_i" (3c) and "for all j in
N_i" (3e): every obstacle and agent within R_s.  Read that way, an agent with
obstacles and neighbours all around has its heading pinned by barriers whose
purpose -- "so that the input omega_i helps steer the agent i away from the
obstacle" -- only concerns what is close, or ahead.  Three readings:

``all``
    every row, as printed;
``radius``
    only obstacles and neighbours within ``radius`` (m) of the agent;
``cone``
    only those whose direction is within ``cone`` (rad) of the agent's
    heading, ``|wrap(theta_i - atan2(q))| <= cone`` (``q`` from the agent to
    the closest obstacle point or the neighbour; ``q = 0`` counts as ahead).

Each test is a discrete decision of the step, taken through the
:class:`reference.decisions.DecisionLog` (kinds ``obstacle`` and
``neighbour``, subject ``(i, l)`` or ``(i, j)`` -- agent i's row for
obstacle l or neighbour j, in that order -- tests ``heading_radius`` and
``heading_cone``, state epsilons).  An out-of-scope row stays in the layout
of z and of the duals, with no bounds (``LocalProblem``).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ..decisions import DecisionKind, DecisionLog

__all__ = ["HeadingScope", "HeadingScopeRule", "heading_masks"]


class HeadingScope(enum.Enum):
    """The rows (3c), (3e) imposed (module docstring)."""

    ALL = "all"
    RADIUS = "radius"
    CONE = "cone"


@dataclass(frozen=True)
class HeadingScopeRule:
    """A heading-barrier scope with its constants.

    Attributes
    ----------
    scope : HeadingScope
    radius : float
        Activation radius (m) of ``RADIUS``.
    cone : float
        Half-width (rad) of the heading cone of ``CONE``, in (0, pi].
    """

    scope: HeadingScope = HeadingScope.RADIUS  # the default reading (reference.readings.DEFAULT)
    radius: float = 0.5
    cone: float = math.pi / 2

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> "HeadingScopeRule | None":
        """The rule that ``values`` name -- controller options or readings in
        force (``heading_scope``, ``heading_radius``, ``heading_cone``; the
        same names in both) --, or None when they name no ``heading_scope``."""
        if values.get("heading_scope") is None:
            return None
        constants = {field: float(values[name]) for name, field in (("heading_radius", "radius"), ("heading_cone", "cone"))
                     if isinstance(values.get(name), (int, float))}
        return cls(HeadingScope(values["heading_scope"]), **constants)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"heading_radius: expected a positive number of m, got {self.radius!r}")
        if not 0 < self.cone <= math.pi:
            raise ValueError(f"heading_cone: expected a half-width in (0, pi] rad, got {self.cone!r}")


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + math.pi) % (2 * math.pi) - math.pi


def heading_masks(rule: HeadingScopeRule, agent: int, pose: np.ndarray, obstacle_ids: np.ndarray,
                  obstacle_points: np.ndarray, neighbour_ids: np.ndarray, neighbour_positions: np.ndarray,
                  decisions: DecisionLog | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Which rows (3c) and (3e) of agent ``agent``'s QP are in scope.

    Parameters
    ----------
    rule : HeadingScopeRule
    agent : int
    pose : ndarray, shape (3,)
        x_i = (x, y, theta) (m, m, rad).
    obstacle_ids : ndarray of int, shape (m,)
    obstacle_points : ndarray, shape (m, 2)
        Closest point p_o of each obstacle in M_i.
    neighbour_ids : ndarray of int, shape (n,)
    neighbour_positions : ndarray, shape (n, 2)
    decisions : DecisionLog, optional
        Takes every test (module docstring).

    Returns
    -------
    obstacles, neighbours : ndarray of bool, shapes (m,) and (n,)
    """
    m, n = len(obstacle_ids), len(neighbour_ids)
    if rule.scope is HeadingScope.ALL:
        return np.ones(m, dtype=bool), np.ones(n, dtype=bool)
    log = decisions or DecisionLog()
    p = np.asarray(pose, dtype=float)
    out = []
    for kind, ids, targets in ((DecisionKind.OBSTACLE, obstacle_ids, obstacle_points),
                               (DecisionKind.NEIGHBOUR, neighbour_ids, neighbour_positions)):
        q = np.asarray(targets, dtype=float).reshape(-1, 2) - p[:2]
        subjects = np.column_stack((np.full(len(ids), agent), np.asarray(ids, dtype=int))).reshape(-1, 2)
        if rule.scope is HeadingScope.RADIUS:
            mask = log.test_many(kind, subjects, "heading_radius", np.linalg.norm(q, axis=1), "<=", rule.radius)
        else:
            ahead = np.linalg.norm(q, axis=1) == 0.0
            off = np.where(ahead, 0.0, np.abs(_wrap(p[2] - np.arctan2(q[:, 1], q[:, 0]))))
            mask = log.test_many(kind, subjects, "heading_cone", off, "<=", rule.cone, units="rad")
        out.append(np.asarray(mask, dtype=bool))
    return out[0], out[1]
