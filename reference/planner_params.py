"""The constants of Algorithm 1 and the readings it leaves open (A19-A21).

:class:`PlannerParams` holds the thresholds, windows and counts of the
planner (``reference.planner``) and, as enums, the choice made where the
paper is silent: which speed the trigger reads (:class:`TriggerSpeed`),
which speed and which candidates the leader choice (1) uses
(:class:`LeaderSpeed`, :class:`LeaderPool`), what a follower drives to
(:class:`FollowTarget`) and how the leader's circle search breaks ties
(:class:`TieRule`).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from .planner_rules import FollowPoint, GoalSet, ModeEnd

__all__ = ["LeaderSpeed", "LeaderPool", "FollowTarget", "TriggerSpeed", "TieRule", "PlannerParams"]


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
