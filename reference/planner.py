"""The high-level planner of Sec. III-A: Algorithm 1, run per group.

When a group's average speed stays below u_min (the trigger, A19), the
planner enters *leader-follower mode*: it picks a leader by (1), builds the
follower tree by (2), gives every agent at least d_min from its goal its
leader's position as temporary goal, and -- when the leader itself is slow
and away from its goal -- gives the leader the point of the unit circle
around it that maximises its QP speed (Sec. III-A.2, A21).  The mode ends by
the rules of A20.

Speeds "under a goal" (||p_dot_i|_p|| in (1) and in the leader's search) are
the speed |v*| of a QP (3) solve of agent i with that goal; they come in
through a ``probe(agent, goal) -> speed`` callable, so this module is pure
and testable with any probe.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .decisions import DecisionKind, DecisionLog, TieTolerances
from .planner_rules import FollowPoint, GoalSet, ModeEnd, Sight, goal_candidates, sight_target

__all__ = [
    "GroupMode",
    "LeaderSpeed",
    "LeaderPool",
    "FollowTarget",
    "EndReason",
    "TriggerSpeed",
    "TieRule",
    "PlannerParams",
    "Assignment",
    "GroupState",
    "PlanStep",
    "SpeedProbe",
    "FreeSpace",
    "group_mean_speed",
    "choose_leader",
    "follower_tree",
    "circle_probes",
    "best_probe",
    "assign",
    "PlannerSnapshot",
    "Planner",
]

SpeedProbe = Callable[[int, np.ndarray], float]
FreeSpace = Callable[[np.ndarray, np.ndarray, int], np.ndarray]


class GroupMode(enum.Enum):
    """A group is driven to its terminal goals (FREE) or in leader-follower mode."""

    FREE = "free"
    LEADER_FOLLOWER = "leader_follower"


class LeaderSpeed(enum.Enum):
    """||p_dot_i|_{p_gi,temp}|| in the leader choice (1) (A21).

    ``GOAL``: the QP speed with the goal in force (temporary if the agent has
    one, else terminal) -- the literal reading.  ``CIRCLE``: the largest QP
    speed over the unit-circle probes around the agent (its "mobility").
    """

    GOAL = "goal"
    CIRCLE = "circle"


class LeaderPool(enum.Enum):
    """Candidates of the argmin (1) (A21).

    ``ALL``: every agent of the group (as printed).  ``AWAY``: the agents at
    least d_min from their goals (all of them when there is none), so that an
    agent parked at its goal is not made the leader.
    """

    ALL = "all"
    AWAY = "away"


class FollowTarget(enum.Enum):
    """A follower's temporary goal (A20).

    ``TRACK``: its leader's *current* position, every step.  ``FIXED``: its
    leader's position at the assignment (Algorithm 1 read literally).
    """

    TRACK = "track"
    FIXED = "fixed"


class TriggerSpeed(enum.Enum):
    """Which "average speed" the trigger compares with u_min (A19).

    ``INSTANT``: (1/N) sum_i |v_i| of the last period, below u_min for
    ``trigger_window`` consecutive steps (the paper's quantity).  ``NET``:
    (1/N) sum_i ||p_i(t) - p_i(t - W dt)|| / (W dt) over the last
    W = ``trigger_window`` steps -- the net progress, which also catches
    agents that jitter in place at a speed above u_min (a livelock).
    """

    INSTANT = "instant"
    NET = "net"


class TieRule(enum.Enum):
    """How the leader's circle search breaks ties between equally fast probes (A21).

    ``GOAL``: the probe closest to the leader's terminal goal (greedy).
    ``RANDOM``: uniformly among the tied probes, from the planner's seeded
    ``numpy.random.Generator`` (exploration; reproducible per seed).
    ``FIRST``: the tied probe of the lowest index (the first maximum of the
    argmax, angle 0 first, counter-clockwise).
    """

    GOAL = "goal"
    RANDOM = "random"
    FIRST = "first"


class EndReason(enum.Enum):
    """Why a leader-follower mode ended (A20)."""

    TEMP_GOAL_REACHED = "temp_goal_reached"
    GOAL_REACHED = "goal_reached"
    GROUP_AT_GOALS = "group_at_goals"
    TIMEOUT = "timeout"
    SPEED_RECOVERED = "speed_recovered"  #: ModeEnd.UNTRIGGERED


@dataclass(frozen=True)
class PlannerParams:
    """Constants of Algorithm 1 (``docs/formalization.md``, A19-A21).

    Attributes
    ----------
    u_min : float
        Average-speed threshold (m/s) of the trigger.
    d_min : float
        Agents at least this far (m) from their goals get temporary goals.
    goal_tolerance : float
        m; a group whose agents are all this close to their goals never triggers.
    trigger_window : int
        Consecutive steps the group's mean speed must stay below u_min, or
        the window of the net speed (A19).
    trigger_speed : TriggerSpeed
        A19.
    dt : float
        Sampling period (s), for the net speed.
    trigger_grace : int
        No trigger before this step (the agents start at rest, A19).
    directions : int
        Number of equally spaced unit-circle probes of the leader's search (A21).
    circle_radius : float
        Radius (m) of the circle B (+) p_lead (1: the unit circle).
    leader_speed, leader_pool, follow : enums
        A20, A21.
    follow_standoff : float
        A follower drives to the point this far (m) short of its leader
        (0: the leader's position itself, as printed) (A20).
    max_mode_steps : int
        Leader-follower mode ends after this many steps (A20).
    reach_radius : float
        The leader has reached its temporary goal within this distance (m).
    speed_floor : float
        Speeds (m/s) below it count as this value in (1) (A21).
    speed_tie : float
        Probe speeds within this (m/s) of the best tie (A21).
    tie_rule : TieRule
        How ties are broken (A21).
    goal_set : GoalSet
        Circle or disc of candidate temporary goals (A21, ``reference.planner_rules``).
    rings : int
        Rings of the disc (``GoalSet.DISC``).
    follow_point : FollowPoint
        A tracking follower's target: its leader, or its leader in line of sight (A20).
    mode_end : ModeEnd
        When leader-follower mode ends (A20).
    """

    u_min: float = 0.02
    d_min: float = 0.3
    goal_tolerance: float = 0.05
    trigger_window: int = 20
    trigger_speed: TriggerSpeed = TriggerSpeed.NET
    dt: float = 0.1
    trigger_grace: int = 10
    directions: int = 16
    circle_radius: float = 1.0
    leader_speed: LeaderSpeed = LeaderSpeed.GOAL
    leader_pool: LeaderPool = LeaderPool.AWAY
    follow: FollowTarget = FollowTarget.TRACK
    follow_standoff: float = 0.0
    max_mode_steps: int = 200
    reach_radius: float = 0.1
    speed_floor: float = 1e-3
    speed_tie: float = 1e-3
    tie_rule: TieRule = TieRule.GOAL
    goal_set: GoalSet = GoalSet.CIRCLE
    rings: int = 3
    follow_point: FollowPoint = FollowPoint.LEADER
    mode_end: ModeEnd = ModeEnd.UNTRIGGERED

    def __post_init__(self) -> None:
        for name in ("u_min", "d_min", "goal_tolerance", "circle_radius", "reach_radius", "speed_floor", "dt"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name}: expected > 0, got {getattr(self, name)!r}")
        for name in ("trigger_window", "directions", "max_mode_steps", "rings"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)!r}")
        if self.trigger_grace < 0 or self.speed_tie < 0 or self.follow_standoff < 0:
            raise ValueError("trigger_grace, speed_tie and follow_standoff must be >= 0")


def group_mean_speed(speeds: np.ndarray, members: Sequence[int]) -> float:
    """(1/N) sum_i ||p_dot_i|| over the group's agents (the trigger of Algorithm 1).

    The paper computes it by average consensus over the connected graph; the
    reference uses the exact mean, the value consensus converges to (A19).
    """
    return float(np.mean(np.abs(np.asarray(speeds, dtype=float)[list(members)])))


def choose_leader(
    members: Sequence[int], dist: np.ndarray, speed: np.ndarray, floor: float, pool: Sequence[int] | None = None,
    decisions: DecisionLog | None = None, group: int = 0,
) -> int:
    """The leader by (1): argmin_i ||p_i - p_gi|| / ||p_dot_i|_{p_gi,temp}||.

    Parameters
    ----------
    members : sequence of int
    dist : ndarray, shape (N,)
        ||p_i - p_gi|| (m).
    speed : ndarray, shape (N,)
        QP speed under the goal in force (m/s); values below ``floor`` count as ``floor``.
    floor : float
    pool : sequence of int, optional
        Candidates (default ``members``).
    decisions : DecisionLog, optional
        Takes the argmin (kind ``planner.leader``); each ratio carries the
        uncertainty of its QP speed (``TieTolerances.qp_speed``).
    group : int
        Subject of the decision.

    Returns
    -------
    int
        Ties go to the smallest index.
    """
    log = decisions or DecisionLog()
    pool = sorted(int(i) for i in (members if pool is None or not len(pool) else pool))
    e = log.tolerances.qp_speed
    d = np.array([float(dist[i]) for i in pool])
    s = np.array([float(speed[i]) for i in pool])
    ratio = d / np.maximum(s, floor)
    spread = 0.5 * (d / np.maximum(s - e, floor) - d / np.maximum(s + e, floor))
    width = spread + 0.5 * log.tolerances.state(float(ratio.min()))
    return int(log.choose(DecisionKind.LEADER, (group,), "argmin", pool, ratio, uncertainty=width, units="s"))


def follower_tree(positions: np.ndarray, members: Sequence[int], leader: int,
                  decisions: DecisionLog | None = None, group: int = 0) -> tuple[tuple[int, ...], dict[int, int]]:
    """Followers by (2) and each follower's leader.

    follow_k = argmin_{j not assigned} min_{i assigned} ||p_i - p_j||, its
    leader lead_k = the assigned agent closest to it; A_lead grows by one
    agent per k (Prim's construction from ``leader``).

    Parameters
    ----------
    positions : ndarray, shape (N, 2) or (N, 3)
    members : sequence of int
    leader : int
    decisions : DecisionLog, optional
        Takes each (follow_k, lead_k) as one choice (kind
        ``planner.follower``, subject (group, k)).
    group : int

    Returns
    -------
    order : tuple of int
        follow_1, ..., follow_{n_g - 1}.
    parents : dict follower -> its leader
        A tree rooted at ``leader`` spanning ``members``.  Ties go to the
        smallest (distance, follower, leader).
    """
    log = decisions or DecisionLog()
    p = np.asarray(positions, dtype=float)[:, :2]
    members = sorted(int(v) for v in members)
    if leader not in members:
        raise ValueError(f"leader {leader} is not a member of the group {members}")
    assigned = [leader]
    rest = [v for v in members if v != leader]
    order: list[int] = []
    parents: dict[int, int] = {}
    k = 0
    while rest:
        k += 1
        options = [(j, a) for j in rest for a in sorted(assigned)]  # the tie-break order (follower, leader)
        lengths = [float(np.linalg.norm(p[j] - p[a])) for j, a in options]
        j, a = log.choose(DecisionKind.FOLLOWER, (group, k), "argmin", options, lengths, units="m")
        order.append(j)
        parents[j] = a
        rest.remove(j)
        assigned.append(j)
    return tuple(order), parents


def circle_probes(center: np.ndarray, radius: float, n: int) -> np.ndarray:
    """``n`` equally spaced points on the circle B (+) p (angles 2 pi k / n), shape (n, 2)."""
    phi = 2 * np.pi * np.arange(n) / n
    return np.asarray(center, dtype=float)[:2] + radius * np.column_stack((np.cos(phi), np.sin(phi)))


def best_probe(
    points: np.ndarray, speeds: np.ndarray, goal: np.ndarray, tie: float, rng: np.random.Generator | None = None,
    decisions: DecisionLog | None = None, agent: int = 0, indices: Sequence[int] | None = None,
    by_index: bool = False,
) -> int:
    """argmax over probes of the QP speed (Sec. III-A.2).

    Ties within ``tie`` m/s go to the probe closest to ``goal`` (the leader's
    terminal goal), then the lowest index -- or, when ``rng`` is given, to a
    uniformly drawn tied probe, or with ``by_index`` to the lowest index.

    Parameters
    ----------
    decisions : DecisionLog, optional
        Takes "probe k is tied with the fastest" (kind ``planner.temp_goal``,
        subject (agent, k), epsilon twice the QP speed accuracy) and the
        choice among the tied probes (subject (agent,)).
    agent : int
    indices : sequence of int, optional
        The circle index of each point (subjects and options); default 0..K-1.
    """
    log = decisions or DecisionLog()
    speeds = np.asarray(speeds, dtype=float)
    index = np.arange(len(speeds)) if indices is None else np.asarray(indices, dtype=int)
    subjects = np.column_stack((np.full(len(index), agent), index))
    tied = log.test_many(DecisionKind.TEMP_GOAL, subjects, "probe_tied", speeds, ">=", float(speeds.max()) - tie,
                         epsilon=2 * log.tolerances.qp_speed, units="m/s")
    top = np.flatnonzero(tied)
    if not len(top):  # every probe forced out of the tie: the fastest stays
        top = np.array([int(np.argmax(speeds))])
    if rng is not None:
        return int(top[rng.integers(len(top))])
    if by_index:
        chosen = log.choose(DecisionKind.TEMP_GOAL, (agent,), "probe", index[top].tolist(), index[top].astype(float))
        return int(np.flatnonzero(index == chosen)[0])
    d = np.linalg.norm(np.asarray(points)[top] - np.asarray(goal)[:2], axis=1)
    chosen = log.choose(DecisionKind.TEMP_GOAL, (agent,), "probe", index[top].tolist(), d, units="m")
    return int(np.flatnonzero(index == chosen)[0])


@dataclass(frozen=True)
class Assignment:
    """One run of Algorithm 1's body for one group.

    Attributes
    ----------
    group, leader, step : int
    order : tuple of int
        follow_1, follow_2, ... by (2).
    parents : mapping follower -> its leader
    temp_goals : mapping agent -> (x, y)
        Temporary goals set at the assignment: followers at least d_min from
        their goals (their leader's position) and the leader when searched.
    leader_goal : (x, y) or None
        The leader's temporary goal (circle search), None when it drives to
        its terminal goal.
    leader_far : bool
        Whether the leader was at least d_min from its goal at the assignment.
    speeds : mapping agent -> float
        The speeds used in (1).
    """

    group: int
    leader: int
    step: int
    order: tuple[int, ...]
    parents: Mapping[int, int]
    temp_goals: Mapping[int, tuple[float, float]]
    leader_goal: tuple[float, float] | None
    leader_far: bool
    speeds: Mapping[int, float] = field(default_factory=dict)

    def event(self) -> dict[str, Any]:
        """The ``planner.assign`` event (data contract)."""
        return {
            "kind": "planner.assign",
            "group": int(self.group),
            "leader": int(self.leader),
            "parents": {str(k): int(v) for k, v in self.parents.items()},
            "temp_goals": {str(k): [float(v[0]), float(v[1])] for k, v in self.temp_goals.items()},
        }


def assign(
    group: int,
    members: Sequence[int],
    positions: np.ndarray,
    terminal_goals: np.ndarray,
    goals_in_force: np.ndarray,
    measured_speeds: np.ndarray,
    probe: SpeedProbe,
    params: PlannerParams,
    step: int = 0,
    free: FreeSpace | None = None,
    rng: np.random.Generator | None = None,
    decisions: DecisionLog | None = None,
) -> Assignment:
    """The body of Algorithm 1 for one group (after the trigger).

    Parameters
    ----------
    group : int
    members : sequence of int
    positions : ndarray, shape (N, 2) or (N, 3)
    terminal_goals : ndarray, shape (N, 2)
        p_gi.
    goals_in_force : ndarray, shape (N, 2)
        The goals the QPs drive to now (p_gi,temp where one is set).
    measured_speeds : ndarray, shape (N,)
        ||p_dot_i|| (m/s), Algorithm 1's data: |v| of the last period, or
        the net speed over the trigger window when the trigger reads net
        speeds (A19).
    probe : callable(agent, goal) -> float
        QP speed |v*| of the agent under that goal.
    params : PlannerParams
    step : int
    free : callable(origin (2,), points (K, 2), agent) -> bool mask (K,), optional
        Which circle points around ``origin`` may be temporary goals (A21:
        clear of the obstacles and in line of sight); inadmissible points
        are not probed.  When no point is admissible, all are.
    decisions : DecisionLog, optional
        Takes every test and choice of Algorithm 1's body.

    Returns
    -------
    Assignment
    """
    log = decisions or DecisionLog()
    temp_goal = DecisionKind.TEMP_GOAL
    p = np.asarray(positions, dtype=float)[:, :2]
    members = sorted(int(v) for v in members)
    dist = np.linalg.norm(p - terminal_goals, axis=1)
    circles: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def circle(i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Admissible probe points around agent i, their circle indices and QP speeds."""
        if i not in circles:
            pts = goal_candidates(p[i], params.circle_radius, params.directions, params.goal_set, params.rings)
            index = np.arange(len(pts))
            if free is not None:
                ok = np.asarray(free(p[i], pts, i), dtype=bool)
                if ok.any():
                    pts, index = pts[ok], index[ok]
            circles[i] = (pts, index, np.array([abs(float(probe(i, q))) for q in pts]))
        return circles[i]

    speed = np.zeros(len(p))
    for i in members:
        if params.leader_speed is LeaderSpeed.CIRCLE:
            speed[i] = float(circle(i)[2].max())
        else:
            speed[i] = abs(float(probe(i, goals_in_force[i])))
    pool = members
    if params.leader_pool is LeaderPool.AWAY:
        pool = [i for i in members if log.test(DecisionKind.LEADER, (i,), "pool_far", dist[i], ">=", params.d_min)]
        pool = pool or members
    lead = choose_leader(members, dist, speed, params.speed_floor, pool, log, group)
    order, parents = follower_tree(p, members, lead, log, group)
    temp: dict[int, tuple[float, float]] = {}
    for k in order:
        if log.test(temp_goal, (k,), "follower_far", dist[k], ">=", params.d_min):
            q = p[parents[k]]
            temp[k] = (float(q[0]), float(q[1]))
    leader_goal = None
    leader_far = log.test(temp_goal, (lead,), "leader_far", dist[lead], ">=", params.d_min)
    if log.test(temp_goal, (lead,), "leader_slow", abs(float(measured_speeds[lead])), "<", params.u_min,
                units="m/s") and leader_far:
        pts, index, sp = circle(lead)
        if params.tie_rule is TieRule.RANDOM and rng is None:
            raise ValueError("tie_rule RANDOM needs a numpy.random.Generator")
        k = best_probe(pts, sp, terminal_goals[lead], params.speed_tie,
                       rng if params.tie_rule is TieRule.RANDOM else None, log, lead, index,
                       by_index=params.tie_rule is TieRule.FIRST)
        q = pts[k]
        leader_goal = (float(q[0]), float(q[1]))
        temp[lead] = leader_goal
    return Assignment(
        group=group, leader=lead, step=step, order=order, parents=parents, temp_goals=temp,
        leader_goal=leader_goal, leader_far=leader_far,
        speeds={i: float(speed[i]) for i in members},
    )


@dataclass(frozen=True)
class GroupState:
    """The planner's state of one group between steps."""

    group: int
    mode: GroupMode = GroupMode.FREE
    slow_steps: int = 0
    mode_steps: int = 0
    assignment: Assignment | None = None
    last_seen: Mapping[int, tuple[float, float]] = field(default_factory=dict)  # FollowPoint.SIGHT targets


@dataclass(frozen=True)
class PlanStep:
    """What the planner decides for one step.

    Attributes
    ----------
    qp_goals : ndarray, shape (N, 2)
        The goal each agent's QP drives to this step (temporary or terminal).
    leaders : ndarray of int, shape (N,)
        The agent each agent follows; -1 for none (free agents and leaders).
    modes : tuple of GroupMode
        Per group, in ``group_ids`` order.
    events : tuple of dict
        ``planner.end``, ``planner.trigger``, ``planner.assign`` events.
    """

    qp_goals: np.ndarray
    leaders: np.ndarray
    modes: tuple[GroupMode, ...]
    events: tuple[dict[str, Any], ...]


@dataclass(frozen=True)
class PlannerSnapshot:
    """The planner's state between two steps (see :meth:`Planner.snapshot`)."""

    states: Mapping[int, GroupState]
    history: tuple[np.ndarray, ...]
    rng_state: Mapping[str, Any]

    def discrete_key(self) -> tuple:
        """What decides the planner's future discrete choices (modes, trees, goals)."""
        out = []
        for g, s in sorted(self.states.items()):
            a = s.assignment
            tree = None if a is None else (a.leader, tuple(sorted(a.parents.items())), a.leader_goal,
                                           tuple(sorted(a.temp_goals.items())), a.leader_far)
            out.append((g, s.mode.value, s.slow_steps, s.mode_steps, tree))
        return tuple(out)


class Planner:
    """Algorithm 1 for every group, with the mode rules of A19-A20.

    Parameters
    ----------
    groups : ndarray of int, shape (N,)
    params : PlannerParams
    seed : int
        Seed of the planner's ``numpy.random.Generator`` (used only by
        ``TieRule.RANDOM``).
    """

    def __init__(self, groups: np.ndarray, params: PlannerParams, seed: int = 0) -> None:
        self.groups = np.asarray(groups, dtype=int)
        self.params = params
        self.rng = np.random.default_rng(seed)
        self.group_ids = tuple(sorted(set(self.groups.tolist())))
        self.members = {g: np.flatnonzero(self.groups == g).tolist() for g in self.group_ids}
        self.states = {g: GroupState(g) for g in self.group_ids}
        self.history: list[np.ndarray] = []  # positions of the last trigger_window + 1 steps

    def snapshot(self) -> PlannerSnapshot:
        """A copy of the state the next ``update`` depends on."""
        return PlannerSnapshot(dict(self.states), tuple(self.history), self.rng.bit_generator.state)

    def restore(self, snapshot: PlannerSnapshot) -> None:
        """Back to ``snapshot`` (taken from a planner of the same groups and parameters)."""
        self.states = dict(snapshot.states)
        self.history = list(snapshot.history)
        self.rng.bit_generator.state = snapshot.rng_state

    def _end_reason(self, s: GroupState, p: np.ndarray, goals: np.ndarray, speeds: np.ndarray,
                    log: DecisionLog) -> EndReason | None:
        a = s.assignment
        assert a is not None
        prm = self.params
        end = DecisionKind.MODE_END
        members = self.members[s.group]
        dist = np.linalg.norm(p[members] - goals[members], axis=1)
        near = log.test_many(end, np.asarray(members)[:, None], "at_goal", dist, "<", self.params.d_min)
        if np.all(near):
            return EndReason.GROUP_AT_GOALS
        if prm.mode_end is ModeEnd.NEVER:
            return None
        if prm.mode_end is ModeEnd.UNTRIGGERED:
            w = prm.trigger_window
            if s.mode_steps < w or len(self.history) < w:
                return None
            if prm.trigger_speed is TriggerSpeed.NET:   # history[-w]: the positions w steps ago
                mean = float(np.mean(np.linalg.norm(p[members] - self.history[-w][members], axis=1))) / (w * prm.dt)
            else:
                mean = group_mean_speed(speeds, members)
            if log.test(end, (s.group,), "speed_recovered", mean, ">=", prm.u_min, units="m/s"):
                return EndReason.SPEED_RECOVERED
            return None
        if a.leader_goal is not None:
            gap = float(np.linalg.norm(p[a.leader] - np.asarray(a.leader_goal)))
            if log.test(end, (a.leader,), "temp_goal_reached", gap, "<=", self.params.reach_radius):
                return EndReason.TEMP_GOAL_REACHED
        elif a.leader_far and log.test(end, (a.leader,), "goal_reached", float(np.linalg.norm(p[a.leader] - goals[a.leader])),
                                       "<", self.params.d_min):
            return EndReason.GOAL_REACHED
        if s.mode_steps >= self.params.max_mode_steps:
            return EndReason.TIMEOUT
        return None

    def goals_in_force(self, positions: np.ndarray, terminal_goals: np.ndarray,
                       decisions: DecisionLog | None = None, sight: Sight | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The QP goals and leaders implied by the current modes (no state change).

        ``sight`` (line of sight, ``FollowPoint.SIGHT``) defaults to "every
        leader in sight"."""
        targets, leaders = self._targets(positions, terminal_goals, decisions or DecisionLog(), sight)
        return self._goals_from(targets, positions, terminal_goals), leaders

    def _goals_from(self, targets: dict[int, tuple[np.ndarray, bool]], positions: np.ndarray,
                    terminal_goals: np.ndarray) -> np.ndarray:
        """The QP goals of :meth:`_targets`' temporary targets: a follower's short of its target by the standoff."""
        p = np.asarray(positions, dtype=float)[:, :2]
        goals = np.array(terminal_goals, dtype=float, copy=True)
        for k, (target, follower) in targets.items():
            goals[k] = _stand_off(p[k], target, self.params.follow_standoff) if follower else target
        return goals

    def _targets(self, positions: np.ndarray, terminal_goals: np.ndarray, log: DecisionLog,
                 sight: Sight | None) -> tuple[dict[int, tuple[np.ndarray, bool]], np.ndarray]:
        """Agent -> (temporary target before the standoff, is a follower), and the leaders."""
        prm = self.params
        p = np.asarray(positions, dtype=float)[:, :2]
        out: dict[int, tuple[np.ndarray, bool]] = {}
        leaders = np.full(len(p), -1, dtype=int)
        for g, s in self.states.items():
            a = s.assignment
            if s.mode is not GroupMode.LEADER_FOLLOWER or a is None:
                continue
            if a.leader_goal is not None:
                out[a.leader] = (np.asarray(a.leader_goal, dtype=float), False)
            for k, parent in a.parents.items():
                leaders[k] = parent
                if prm.follow is FollowTarget.TRACK:
                    far = float(np.linalg.norm(p[k] - terminal_goals[k]))
                    if not log.test(DecisionKind.TEMP_GOAL, (k,), "follower_far", far, ">=", prm.d_min):
                        continue
                    target = p[parent]
                    if prm.follow_point is FollowPoint.SIGHT:
                        target = sight_target(k, p[k], p[parent], s.last_seen.get(k), sight, log,
                                              log.tolerances.state(prm.d_min))
                    out[k] = (np.array(target, dtype=float), True)
                elif k in a.temp_goals:
                    out[k] = (np.asarray(a.temp_goals[k], dtype=float), True)
        return out, leaders

    def update(
        self,
        step: int,
        positions: np.ndarray,
        terminal_goals: np.ndarray,
        measured_speeds: np.ndarray,
        probe: SpeedProbe,
        free: FreeSpace | None = None,
        decisions: DecisionLog | None = None,
        sight: Sight | None = None,
    ) -> PlanStep:
        """Advance every group by one step.

        Parameters
        ----------
        step : int
        positions : ndarray, shape (N, 2) or (N, 3)
        terminal_goals : ndarray, shape (N, 2)
            Current terminal goals (after goal swaps).
        measured_speeds : ndarray, shape (N,)
            |v| applied during the last period (m/s).
        probe : callable(agent, goal) -> float
            QP speed of an agent under a goal; called only on a trigger.
        free : callable, optional
            Admissible temporary goals (see :func:`assign`).
        decisions : DecisionLog, optional
            Takes every test and choice of the step (trigger, mode end,
            assignment).
        sight : Sight, optional
            Line of sight for ``FollowPoint.SIGHT`` (default: every leader in sight).

        Returns
        -------
        PlanStep
        """
        log = decisions or DecisionLog()
        prm = self.params
        p = np.asarray(positions, dtype=float)[:, :2]
        goals = np.asarray(terminal_goals, dtype=float)
        events: list[dict[str, Any]] = []
        for g in self.group_ids:
            s = self.states[g]
            if s.mode is GroupMode.LEADER_FOLLOWER:
                s = replace(s, mode_steps=s.mode_steps + 1)
                reason = self._end_reason(s, p, goals, np.asarray(measured_speeds, dtype=float), log)
                if reason is not None:
                    events.append({"kind": "planner.end", "group": int(g), "reason": reason.value})
                    s = replace(s, mode=GroupMode.FREE, mode_steps=0, assignment=None, slow_steps=0)
            self.states[g] = s
        in_force, _ = self.goals_in_force(p, goals, log, sight)
        self.history = [*self.history[-prm.trigger_window:], p.copy()]
        for g in self.group_ids:
            s = self.states[g]
            members = self.members[g]
            at_goal = log.test_many(DecisionKind.TRIGGER, np.asarray(members)[:, None], "at_goal",
                                    np.linalg.norm(p[members] - goals[members], axis=1), "<=", prm.goal_tolerance)
            done = bool(np.all(at_goal))
            if prm.trigger_speed is TriggerSpeed.NET:
                # net speed over the window since the last trigger (slow_steps counts steps of history)
                w = min(s.slow_steps, prm.trigger_window, len(self.history) - 1)
                mean = (float(np.mean(np.linalg.norm(p[members] - self.history[-1 - w][members], axis=1)))
                        / (w * prm.dt)) if w > 0 else math.inf
                slow = s.slow_steps + 1 if not done else 0
                fire = w >= prm.trigger_window and log.test(DecisionKind.TRIGGER, (g,), "mean_speed", mean, "<",
                                                            prm.u_min, units="m/s")
                speeds_used = (np.linalg.norm(p - self.history[-1 - w], axis=1) / (w * prm.dt)
                               if w > 0 else measured_speeds)
            else:
                speeds_used = measured_speeds
                mean = group_mean_speed(measured_speeds, members)
                below = log.test(DecisionKind.TRIGGER, (g,), "mean_speed", mean, "<", prm.u_min, units="m/s")
                slow = s.slow_steps + 1 if (below and not done) else 0
                fire = slow >= prm.trigger_window
            s = replace(s, slow_steps=slow)
            if step >= prm.trigger_grace and fire:
                events.append({"kind": "planner.trigger", "group": int(g), "mean_speed": _finite(mean)})
                a = assign(g, members, p, goals, in_force, speeds_used, probe, prm, step, free, self.rng, log)
                events.append(a.event())
                s = GroupState(g, GroupMode.LEADER_FOLLOWER, 0, 0, a)
            self.states[g] = s
        # one evaluation of the targets per step: the sight tests it logs are the step's decisions
        targets, leaders = self._targets(p, goals, log, sight)
        qp_goals = self._goals_from(targets, p, goals)
        if prm.follow_point is FollowPoint.SIGHT:
            for g, s in self.states.items():
                if s.mode is GroupMode.LEADER_FOLLOWER and s.assignment is not None:
                    seen = {k: (float(t[0]), float(t[1])) for k, (t, follower) in targets.items()
                            if follower and k in s.assignment.parents}
                    self.states[g] = replace(s, last_seen=seen)
        modes = tuple(self.states[g].mode for g in self.group_ids)
        return PlanStep(qp_goals, leaders, modes, tuple(events))


def _stand_off(follower: np.ndarray, target: np.ndarray, distance: float) -> np.ndarray:
    """The point ``distance`` short of ``target`` on the way from ``follower``
    (the follower's own position when it is already that close)."""
    if distance <= 0:
        return np.asarray(target, dtype=float).copy()
    d = np.asarray(follower, dtype=float) - target
    n = float(np.linalg.norm(d))
    return np.asarray(follower, dtype=float).copy() if n <= distance else target + d * (distance / n)


def _finite(x: float) -> float:
    return float(x) if math.isfinite(x) else 0.0
