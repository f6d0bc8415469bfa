"""The high-level planner of Sec. III-A: Algorithm 1, run per group.

When a group's average speed stays below u_min (the trigger, A19), the
planner enters *leader-follower mode*: it picks a leader by (1), builds the
follower tree by (2), gives every agent at least d_min from its goal its
leader's position as temporary goal, and -- when the leader itself is slow
and away from its goal -- gives the leader the point of the unit circle
around it that maximises its QP speed (Sec. III-A.2, A21).  The mode ends by
the rules of A20.

This module holds the modes: the trigger, the end of a mode and the goals
in force.  Algorithm 1's constants and readings are in
``reference.planner_params``, its body (run on a trigger) in
``reference.planner_assignment``, the argmin and argmax choices of that
body in ``reference.planner_choices`` and the further rules of A20-A21 in
``reference.planner_rules``; the public names of the first three are
importable from here as well.

Speeds "under a goal" (||p_dot_i|_p|| in (1) and in the leader's search) are
the speed |v*| of a QP (3) solve of agent i with that goal; they come in
through a ``probe(agent, goal) -> speed`` callable, so this module is pure
and testable with any probe.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping, Sequence

import numpy as np

from .decisions import DecisionKind, DecisionLog
from .events import AssignEvent, EndReason, ModeEndEvent, TriggerEvent
from .planner_assignment import Assignment, FreeSpace, SpeedProbe, assign
from .planner_choices import best_probe, choose_leader, circle_probes, follower_tree
from .planner_params import FollowTarget, LeaderPool, LeaderSpeed, PlannerParams, TieRule, TriggerSpeed
from .planner_rules import FollowPoint, ModeEnd, Sight, sight_target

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


class GroupMode(enum.Enum):
    """A group is driven to its terminal goals (FREE) or in leader-follower mode."""

    FREE = "free"
    LEADER_FOLLOWER = "leader_follower"



def group_mean_speed(speeds: np.ndarray, members: Sequence[int]) -> float:
    """(1/N) sum_i ||p_dot_i|| over the group's agents (the trigger of Algorithm 1).

    The paper computes it by average consensus over the connected graph; the
    reference uses the exact mean, the value consensus converges to (A19).
    """
    return float(np.mean(np.abs(np.asarray(speeds, dtype=float)[list(members)])))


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
    events : tuple of ModeEndEvent, TriggerEvent, AssignEvent
        ``planner.end``, ``planner.trigger``, ``planner.assign`` events (``reference.events``).
    """

    qp_goals: np.ndarray
    leaders: np.ndarray
    modes: tuple[GroupMode, ...]
    events: tuple[ModeEndEvent | TriggerEvent | AssignEvent, ...]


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

    def _end_reason(self, s: GroupState, p: np.ndarray, to_goal: np.ndarray, speeds: np.ndarray,
                    log: DecisionLog) -> EndReason | None:
        """Why group ``s``'s leader-follower mode ends this step (A20), if it does; ``to_goal``: each
        agent's distance to its terminal goal."""
        a = s.assignment
        assert a is not None
        prm = self.params
        end = DecisionKind.MODE_END
        members = self.members[s.group]
        near = log.test_many(end, np.asarray(members)[:, None], "at_goal", to_goal[members], "<", self.params.d_min)
        if near.all():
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
        elif a.leader_far and log.test(end, (a.leader,), "goal_reached", float(to_goal[a.leader]), "<",
                                       self.params.d_min):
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
                 sight: Sight | None, to_goal: np.ndarray | None = None
                 ) -> tuple[dict[int, tuple[np.ndarray, bool]], np.ndarray]:
        """Agent -> (temporary target before the standoff, is a follower), and the leaders
        (``to_goal``: each agent's distance to its terminal goal, when the caller has it)."""
        prm = self.params
        p = np.asarray(positions, dtype=float)[:, :2]
        out: dict[int, tuple[np.ndarray, bool]] = {}
        leaders = np.full(len(p), -1, dtype=int)
        to_goal = np.linalg.norm(p - terminal_goals, axis=1) if to_goal is None else to_goal
        for g, s in self.states.items():
            a = s.assignment
            if s.mode is not GroupMode.LEADER_FOLLOWER or a is None:
                continue
            if a.leader_goal is not None:
                out[a.leader] = (np.asarray(a.leader_goal, dtype=float), False)
            for k, parent in a.parents.items():
                leaders[k] = parent
                if prm.follow is FollowTarget.TRACK:
                    if not log.test(DecisionKind.TEMP_GOAL, (k,), "follower_far", float(to_goal[k]), ">=", prm.d_min):
                        continue
                    target = p[parent]
                    if prm.follow_point is FollowPoint.SIGHT:
                        target = sight_target(k, p[k], p[parent], s.last_seen.get(k), sight, log,
                                              log.tolerances.state(prm.d_min))
                    out[k] = (np.array(target, dtype=float), True)
                elif k in a.temp_goals:
                    out[k] = (np.asarray(a.temp_goals[k], dtype=float), True)
        return out, leaders

    def _trigger(self, s: GroupState, p: np.ndarray, to_goal: np.ndarray, measured_speeds: np.ndarray,
                 log: DecisionLog) -> tuple[int, bool, float, int]:
        """The trigger of group ``s`` this step (A19), on the history that ends with ``p``.

        Returns the new count of slow steps, whether the trigger fires, the
        mean speed it compared with u_min and the window of the speeds
        Algorithm 1 reads (:meth:`_speeds`).
        """
        prm = self.params
        g = s.group
        members = self.members[g]
        at_goal = log.test_many(DecisionKind.TRIGGER, np.asarray(members)[:, None], "at_goal", to_goal[members], "<=",
                                prm.goal_tolerance)
        done = bool(at_goal.all())
        if prm.trigger_speed is TriggerSpeed.NET:
            # net speed over the window since the last trigger (slow_steps counts steps of history)
            w = min(s.slow_steps, prm.trigger_window, len(self.history) - 1)
            mean = (float(np.mean(np.linalg.norm(p[members] - self.history[-1 - w][members], axis=1)))
                    / (w * prm.dt)) if w > 0 else math.inf
            slow = s.slow_steps + 1 if not done else 0
            fire = w >= prm.trigger_window and log.test(DecisionKind.TRIGGER, (g,), "mean_speed", mean, "<",
                                                        prm.u_min, units="m/s")
            return slow, fire, mean, w
        mean = group_mean_speed(measured_speeds, members)
        below = log.test(DecisionKind.TRIGGER, (g,), "mean_speed", mean, "<", prm.u_min, units="m/s")
        slow = s.slow_steps + 1 if (below and not done) else 0
        return slow, slow >= prm.trigger_window, mean, 0

    def _speeds(self, p: np.ndarray, window: int, measured_speeds: np.ndarray) -> np.ndarray:
        """The speeds Algorithm 1 reads: the net speeds over the trigger's ``window`` (steps of history),
        or the measured speeds when it is 0."""
        if window > 0:
            return np.linalg.norm(p - self.history[-1 - window], axis=1) / (window * self.params.dt)
        return measured_speeds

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
        to_goal = np.linalg.norm(p - goals, axis=1)     # each agent's distance to its terminal goal
        events: list[ModeEndEvent | TriggerEvent | AssignEvent] = []
        for g in self.group_ids:
            s = self.states[g]
            if s.mode is GroupMode.LEADER_FOLLOWER:
                s = replace(s, mode_steps=s.mode_steps + 1)
                reason = self._end_reason(s, p, to_goal, np.asarray(measured_speeds, dtype=float), log)
                if reason is not None:
                    events.append(ModeEndEvent(int(g), reason))
                    s = replace(s, mode=GroupMode.FREE, mode_steps=0, assignment=None, slow_steps=0)
            self.states[g] = s
        targets, leaders = self._targets(p, goals, log, sight, to_goal)
        in_force = self._goals_from(targets, p, goals)
        self.history = [*self.history[-prm.trigger_window:], p.copy()]
        assigned = False
        for g in self.group_ids:
            s = self.states[g]
            members = self.members[g]
            slow, fire, mean, window = self._trigger(s, p, to_goal, measured_speeds, log)
            s = replace(s, slow_steps=slow)
            if step >= prm.trigger_grace and fire:
                events.append(TriggerEvent(int(g), float(mean)))
                a = assign(g, members, p, goals, in_force, self._speeds(p, window, measured_speeds), probe, prm,
                           step, free, self.rng, log)
                events.append(a.event())
                s = GroupState(g, GroupMode.LEADER_FOLLOWER, 0, 0, a)
                assigned = True
            self.states[g] = s
        # the targets depend only on the modes and assignments: only a new assignment changes them
        # (the sight tests they log are the step's decisions, each recorded once)
        qp_goals = in_force
        if assigned:
            targets, leaders = self._targets(p, goals, log, sight, to_goal)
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
