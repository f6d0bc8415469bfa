"""Local QP instances from the closed-loop state: who is in range, and the
obstacle geometry each agent sees.

This is problem *description* (sensing), shared by every QP implementation;
constraint rows are not built here.  Neighbour search uses a k-d tree, so a
step costs O(N log N), not O(N^2); "within R_s" is the one rule of
:mod:`reference.proximity`, and every pair or obstacle within its epsilon
of R_s is a near-tie of the step's :class:`reference.decisions.DecisionLog`.
"""

from __future__ import annotations

import enum

import numpy as np

from ..decisions import DecisionKind, DecisionLog
from ..obstacles import obstacle_arrays
from ..proximity import pairs_within
from ..scenario import Scenario
from .heading_scope import HeadingScopeRule, heading_masks_all
from .problem import QPParams
from .step_problems import StepProblems

__all__ = ["NeighbourVelocity", "NEIGHBOUR_VELOCITIES", "neighbour_sets", "obstacle_features", "local_problems"]


class NeighbourVelocity(enum.StrEnum):
    """A11: the neighbours' controls in dB/dx_j x_j' of QP (3); equal to its value string."""

    PREVIOUS = "previous"
    """Their last applied controls."""
    ZERO = "zero"
    """Zero: neighbours treated as standing still."""


NEIGHBOUR_VELOCITIES = tuple(v.value for v in NeighbourVelocity)
"""The values of :class:`NeighbourVelocity`, in its order."""


def neighbour_sets(poses: np.ndarray, radius: float, decisions: DecisionLog | None = None) -> list[np.ndarray]:
    """For each agent, the sorted indices of the other agents within ``radius``.

    Parameters
    ----------
    poses : ndarray, shape (N, 3) or (N, 2)
    radius : float
        R_s (m); ``||p_i - p_j|| <= R_s`` makes j a neighbour (Sec. II).
    decisions : DecisionLog, optional
        Takes the test of each pair near R_s (kind ``neighbour``, subject
        (i, j), i < j); the relation is symmetric, so one decision serves
        both agents' sets.
    """
    agents, ids = _neighbour_pairs(poses, radius, decisions)
    bounds = np.searchsorted(agents, np.arange(len(poses) + 1)).tolist()
    return [ids[lo:hi] for lo, hi in zip(bounds[:-1], bounds[1:])]


def _neighbour_pairs(poses: np.ndarray, radius: float, decisions: DecisionLog | None) -> tuple[np.ndarray, np.ndarray]:
    """The sets of :func:`neighbour_sets` as rows: neighbour ``ids[r]`` of agent
    ``agents[r]``, sorted by agent, then by neighbour."""
    points = np.asarray(poses, dtype=float)[:, :2]
    eps = 0.0 if decisions is None else decisions.tolerances.state(radius)
    pairs, dist = pairs_within(points, radius, slack=eps)
    if decisions is None:
        keep = dist <= radius
    else:
        keep = decisions.test_many(DecisionKind.NEIGHBOUR, pairs, "within", dist, "<=", radius)
    both = np.concatenate((pairs[keep], pairs[keep][:, ::-1])).astype(int).reshape(-1, 2)
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    return both[:, 0], both[:, 1]


def obstacle_features(scenario: Scenario, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Closest points, curvature distances and distances of every obstacle.

    Returns
    -------
    points : ndarray, shape (M, N, 2)
    curvature : ndarray, shape (M, N)
    dist : ndarray, shape (M, N)
    """
    p = np.asarray(poses, dtype=float)[:, :2]
    points, curvature = obstacle_arrays(tuple(scenario.obstacles)).closest_features(p)
    dist = np.linalg.norm(points - p[None], axis=-1)
    return points, curvature, dist


def local_problems(
    scenario: Scenario,
    poses: np.ndarray,
    neighbour_controls: np.ndarray,
    u_prev: np.ndarray,
    goals: np.ndarray,
    *,
    connected_edges: np.ndarray | None = None,
    qp_params: QPParams | None = None,
    neighbour_velocity: NeighbourVelocity | str = NeighbourVelocity.ZERO,
    decisions: DecisionLog | None = None,
    heading_scope: HeadingScopeRule | None = None,
) -> StepProblems:
    """The QP (3) instance of every agent at one step.

    Parameters
    ----------
    scenario : Scenario
    poses : ndarray, shape (N, 3)
    neighbour_controls : ndarray, shape (N, 2)
        Controls the neighbours are assumed to apply (A11: the last applied).
    u_prev : ndarray, shape (N, 2)
        Each agent's last computed input (enters F of (3a)).
    goals : ndarray, shape (N, 2)
        The goal each agent's CLFs drive to (terminal or temporary).
    connected_edges : ndarray, shape (E, 2), optional
        Pairs under connectivity constraints (the maintained graph); by
        default every same-group pair within R_s (the CBF-QP baseline).
        A pair farther apart than R_s cannot communicate and is left out (A12).
    qp_params : QPParams, optional
        Defaults to ``QPParams.from_params(scenario.params)``.
    neighbour_velocity : NeighbourVelocity or its value, {"previous", "zero"}
        A11: neighbours' controls for dB/dx_j x_j' -- their last applied
        controls, or zero (neighbours treated as standing still).
    decisions : DecisionLog, optional
        Takes the "within R_s" tests of neighbours and obstacles (near-ties),
        and the heading-scope tests.
    heading_scope : HeadingScopeRule, optional
        Which heading rows (3c), (3e) are imposed (A38); default
        ``HeadingScopeRule()``, the default reading (within 0.5 m).

    Returns
    -------
    StepProblems, length N
        Agent i's ``LocalProblem`` is item i.
    """
    if neighbour_velocity not in NEIGHBOUR_VELOCITIES:
        raise ValueError(f"neighbour_velocity must be one of {NEIGHBOUR_VELOCITIES}, got {neighbour_velocity!r}")
    qp = qp_params or QPParams.from_params(scenario.params)
    scope = heading_scope or HeadingScopeRule()
    poses = np.asarray(poses, dtype=float)
    n = len(poses)
    radius = scenario.params.sensing_radius
    nb_agent, nb_ids, n_connected = _neighbour_rows(*_neighbour_pairs(poses, radius, decisions), scenario.groups,
                                                    connected_edges)
    ob_points, ob_curv, ob_dist = obstacle_features(scenario, poses)
    # M_i of every agent as rows (obstacle ob_id[r] of agent ob_agent[r]), agent by agent
    ob_id, ob_agent = np.nonzero(_obstacles_in_range(ob_dist, radius, decisions).T)[::-1]
    ob_points, ob_curv = ob_points[ob_id, ob_agent], ob_curv[ob_id, ob_agent]
    obs_heading, nb_heading = heading_masks_all(scope, poses, (ob_agent, ob_id, ob_points),
                                                (nb_agent, nb_ids, poses[nb_ids, :2]), decisions)
    velocities = (np.zeros_like(neighbour_controls) if neighbour_velocity == NeighbourVelocity.ZERO
                  else np.asarray(neighbour_controls, float))
    # the row arrays are this step's own copies: each problem takes its disjoint rows and slices of them
    return StepProblems(
        poses=np.array(poses, dtype=float), goals=np.array(goals, dtype=float), u_prev=np.array(u_prev, dtype=float),
        neighbour_ids=nb_ids, neighbour_poses=poses[nb_ids], neighbour_controls=velocities[nb_ids],
        agent_heading_active=nb_heading, obstacle_ids=ob_id, obstacle_points=ob_points, obstacle_curvature=ob_curv,
        obstacle_heading_active=obs_heading,
        counts=np.column_stack((np.bincount(ob_agent, minlength=n), np.bincount(nb_agent, minlength=n),
                                n_connected)).astype(np.int64, copy=False),
        params=qp,
    )


def _neighbour_rows(agents: np.ndarray, ids: np.ndarray, groups: np.ndarray,
                    connected_edges: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every agent's N_i (rows of :func:`_neighbour_pairs`) in the order of
    ``LocalProblem.neighbour_ids``: the connected neighbours N~_i first (the
    pairs of ``connected_edges``, or every same-group neighbour), each part in
    increasing index.

    Returns
    -------
    agents, ids : ndarray of int, shape (J,)
        Row r is neighbour ``ids[r]`` of agent ``agents[r]``; agents in increasing order.
    n_connected : ndarray of int, shape (N,)
        |N~_i|.
    """
    n = len(groups)
    if connected_edges is None:
        connected = groups[ids] == groups[agents]
    else:
        edges = np.asarray(connected_edges, dtype=int).reshape(-1, 2)
        keys = np.sort(np.concatenate((edges[:, 0] * n + edges[:, 1], edges[:, 1] * n + edges[:, 0])))
        rows = agents * n + ids
        # membership of each row's key among the sorted edge keys
        found = keys[np.minimum(np.searchsorted(keys, rows), len(keys) - 1)] if len(keys) else np.full(len(rows), -1)
        connected = found == rows
    order = np.lexsort((~connected, agents))  # stable: each part keeps its increasing order
    return agents, ids[order], np.bincount(agents[connected], minlength=n)


def _obstacles_in_range(dist: np.ndarray, radius: float, decisions: DecisionLog | None) -> np.ndarray:
    """M_i of every agent: obstacle l is in agent i's range when dist(p_i, O_l) <= R_s
    (Sec. II), shape (M, N) of bool."""
    if decisions is None or not dist.size:
        return dist <= radius
    m, n = dist.shape

    def subjects(rows: np.ndarray) -> np.ndarray:  # (i, l) of the flat index l * n + i
        return np.column_stack((rows % n, rows // n))

    flat = decisions.test_many_lazy(DecisionKind.OBSTACLE, subjects, "within", dist.ravel(), "<=", radius)
    return flat.reshape(m, n)
