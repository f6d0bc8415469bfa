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

__all__ = ["HeadingScope", "HeadingScopeRule", "heading_masks", "heading_masks_all"]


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


def _scope_values(rule: HeadingScopeRule, poses: np.ndarray, targets: np.ndarray) -> np.ndarray:
    """The quantity each row's test compares (module docstring): ``||q||`` (m)
    under ``radius``, ``|wrap(theta_i - atan2(q))|`` (rad, 0 at ``q = 0``) under
    ``cone``; ``q`` from each row's pose (K, 3) to its target (K, 2)."""
    q = np.asarray(targets, dtype=float).reshape(-1, 2) - poses[:, :2]
    if rule.scope is HeadingScope.RADIUS:
        return np.linalg.norm(q, axis=1)
    ahead = np.linalg.norm(q, axis=1) == 0.0
    return np.where(ahead, 0.0, np.abs(_wrap(poses[:, 2] - np.arctan2(q[:, 1], q[:, 0]))))


def _scope_test(rule: HeadingScopeRule) -> tuple[str, float, str]:
    """The test name, bound and units of ``rule``'s decisions."""
    if rule.scope is HeadingScope.RADIUS:
        return "heading_radius", rule.radius, "m"
    return "heading_cone", rule.cone, "rad"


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
    test, bound, units = _scope_test(rule)
    out = []
    for kind, ids, targets in ((DecisionKind.OBSTACLE, obstacle_ids, obstacle_points),
                               (DecisionKind.NEIGHBOUR, neighbour_ids, neighbour_positions)):
        subjects = np.column_stack((np.full(len(ids), agent), np.asarray(ids, dtype=int))).reshape(-1, 2)
        values = _scope_values(rule, np.broadcast_to(p, (len(ids), 3)), targets)
        out.append(np.asarray(log.test_many(kind, subjects, test, values, "<=", bound, units=units), dtype=bool))
    return out[0], out[1]


def heading_masks_all(rule: HeadingScopeRule, poses: np.ndarray, obstacle_rows: tuple[np.ndarray, ...],
                      neighbour_rows: tuple[np.ndarray, ...],
                      decisions: DecisionLog | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`heading_masks` of every agent at once.

    Parameters
    ----------
    rule : HeadingScopeRule
    poses : ndarray, shape (N, 3)
    obstacle_rows : (agents, ids, points), shapes (K,), (K,), (K, 2)
        The rows (3c) of every agent -- agent i, obstacle l in M_i, its closest
        point p_o --, agents in increasing order.
    neighbour_rows : (agents, ids, positions), shapes (J,), (J,), (J, 2)
        Likewise for the rows (3e).
    decisions : DecisionLog, optional
        Takes every test, agent by agent, in the order of :func:`heading_masks`.

    Returns
    -------
    obstacles, neighbours : ndarray of bool, shapes (K,) and (J,)
    """
    rows = ((DecisionKind.OBSTACLE, *obstacle_rows), (DecisionKind.NEIGHBOUR, *neighbour_rows))
    if rule.scope is HeadingScope.ALL:
        return np.ones(len(obstacle_rows[0]), dtype=bool), np.ones(len(neighbour_rows[0]), dtype=bool)
    log = decisions or DecisionLog()
    p = np.asarray(poses, dtype=float)
    test, bound, units = _scope_test(rule)
    values = [_scope_values(rule, p[agents], targets) for _, agents, _, targets in rows]
    masks = [v <= bound for v in values]
    # test_many decides a subject differently only at a near-tie (or records every test)
    near = [agents[log.near_tie_rows(v, bound)] for (_, agents, _, _), v in zip(rows, values)]
    near_agents = np.concatenate(near)
    logged = range(len(p)) if log.record_all else (np.unique(near_agents) if len(near_agents) else ())
    for agent in logged:
        for (kind, agents, ids, _), v, mask in zip(rows, values, masks):
            lo, hi = np.searchsorted(agents, [agent, agent + 1])
            subjects = np.column_stack((agents[lo:hi], ids[lo:hi])).astype(int).reshape(-1, 2)
            mask[lo:hi] = log.test_many(kind, subjects, test, v[lo:hi], "<=", bound, units=units)
    return masks[0], masks[1]
