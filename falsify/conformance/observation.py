"""What a candidate did at one step, and how it differs from what the reference does.

An :class:`Observation` is read off a trace (any implementation's): the
controls it applied and, where it recorded them, the terminal goals after
its goal swaps, its maintained graph after the auction, each agent's leader
and the goal each QP drove to.  :func:`differences` lists every aspect in
which a reference :class:`reference.Decision` at the same state differs.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import Any

import numpy as np

import reference

__all__ = ["Aspect", "Observation", "Difference", "observe", "control_gaps", "differences"]


class Aspect(enum.Enum):
    """A part of a step's decision that conformance compares."""

    CONTROLS = "controls"
    GOALS = "goals"
    MAINTAINED_EDGES = "maintained_edges"
    LEADERS = "leaders"
    QP_GOALS = "qp_goals"


# goals and QP goals are positions computed from the state (a leader's
# position, a circle point): equal up to the rounding of the trace's numbers
_POSITION_TOL = 1e-7


@dataclass(frozen=True, eq=False)
class Observation:
    """The candidate's step k.

    Attributes
    ----------
    step : int
    controls : ndarray, shape (N, 2)
        Applied (v m/s, omega rad/s).
    goals : ndarray, shape (N, 2)
        Terminal goals in force after the step's goal swaps (m).
    edges : frozenset of (int, int), or None
        The maintained graph after the step's auction, when recorded.
    leaders : ndarray of int, shape (N,), or None
        Each agent's leader (-1 for none), when recorded.
    qp_goals : ndarray, shape (N, 2), or None
        The goal each agent's QP drove to (``temp_goal_x``, ``temp_goal_y``), when recorded.
    events : tuple of dict
        The candidate's events of the step (``events.jsonl``), when recorded:
        they tell conformance which branch the candidate's auction took.
    """

    step: int
    controls: np.ndarray
    goals: np.ndarray
    edges: frozenset[tuple[int, int]] | None
    leaders: np.ndarray | None
    qp_goals: np.ndarray | None
    events: tuple[dict[str, Any], ...] = ()


def observe(trace: reference.Trace, k: int) -> Observation:
    """The :class:`Observation` of step ``k`` of ``trace``."""
    edges = None
    if trace.edges is not None:
        edges = frozenset((int(i), int(j)) for i, j in np.asarray(trace.edges[k]).reshape(-1, 2))
    leaders = None
    if "leader" in trace.columns:
        raw = np.asarray(trace.columns["leader"][k], dtype=float)
        leaders = np.where(np.isfinite(raw), raw, -1).astype(int)
    qp_goals = None
    if "temp_goal_x" in trace.columns and "temp_goal_y" in trace.columns:
        qp_goals = np.column_stack((trace.columns["temp_goal_x"][k], trace.columns["temp_goal_y"][k]))
        if not np.all(np.isfinite(qp_goals)):
            qp_goals = None
    events = tuple(e for e in (trace.events or ()) if e.get("step") == k)
    return Observation(k, np.asarray(trace.controls[k], dtype=float), np.asarray(trace.goals[k], dtype=float),
                       edges, leaders, qp_goals, events)


@dataclass(frozen=True)
class Difference:
    """One aspect in which the reference's decision differs from the candidate's.

    Attributes
    ----------
    aspect : Aspect
    agent : int or None
        The agent most affected (the largest control gap, the first differing
        goal or leader); None for the maintained graph.
    candidate, reference : JSON values
    gap : float
        The largest absolute difference (controls, goals), or the number of
        differing items (edges, leaders).
    items : int
        How many agents (or edges) differ in this aspect.
    """

    aspect: Aspect
    agent: int | None
    candidate: Any
    reference: Any
    gap: float
    items: int = 1

    def describe(self) -> str:
        who = "" if self.agent is None else f"agent {self.agent}: "
        return f"{self.aspect.value}: {who}candidate {self.candidate} vs reference {self.reference}"

    def to_json(self) -> dict[str, Any]:
        return {"aspect": self.aspect.value, "agent": self.agent, "candidate": self.candidate,
                "reference": self.reference, "gap": self.gap, "items": self.items}


def _rounded(x: np.ndarray) -> list[float]:
    return [float(f"{v:.9g}") for v in np.asarray(x, dtype=float).ravel()]


def control_gaps(decision: reference.Decision, observation: Observation, params: reference.Params) -> np.ndarray:
    """Per agent, max(|dv|, |domega|) between the candidate's applied controls and
    the reference's controls clipped to the input box (3j), shape (N,)."""
    want = reference.clip_controls(np.asarray(decision.controls, dtype=float), params.v_max, params.omega_max)
    return np.abs(observation.controls - want).max(axis=1)


def differences(decision: reference.Decision, observation: Observation, params: reference.Params,
                tolerance: float, *, settled: frozenset[int] = frozenset()) -> list[Difference]:
    """Every aspect in which ``decision`` (the reference's) differs from ``observation``.

    Parameters
    ----------
    tolerance : float
        Largest allowed control difference (m/s, rad/s).
    settled : frozenset of int
        Agents whose control difference an exact re-solve has settled in the
        candidate's favour (not reported).
    """
    out: list[Difference] = []
    gaps = control_gaps(decision, observation, params)
    over = [a for a in np.flatnonzero(gaps > tolerance) if int(a) not in settled]
    if over:
        a = int(max(over, key=lambda i: gaps[i]))
        want = reference.clip_controls(np.asarray(decision.controls, dtype=float), params.v_max, params.omega_max)
        out.append(Difference(Aspect.CONTROLS, a, _rounded(observation.controls[a]), _rounded(want[a]),
                              float(gaps[a]), len(over)))
    if decision.goals is not None:
        diff = np.abs(np.asarray(decision.goals, dtype=float) - observation.goals).max(axis=1)
        bad = np.flatnonzero(diff > _POSITION_TOL * (1 + np.abs(observation.goals).max(axis=1)))
        if bad.size:
            a = int(bad[0])
            out.append(Difference(Aspect.GOALS, a, _rounded(observation.goals[a]), _rounded(decision.goals[a]),
                                  float(diff[a]), int(bad.size)))
    if observation.edges is not None and decision.maintained_edges is not None:
        ref_edges = frozenset((int(i), int(j)) for i, j in np.asarray(decision.maintained_edges).reshape(-1, 2))
        if ref_edges != observation.edges:
            only_c = sorted(observation.edges - ref_edges)
            only_r = sorted(ref_edges - observation.edges)
            out.append(Difference(Aspect.MAINTAINED_EDGES, None, [list(e) for e in only_c], [list(e) for e in only_r],
                                  float(len(only_c) + len(only_r)), len(only_c) + len(only_r)))
    if observation.leaders is not None and decision.leaders is not None:
        ref_leaders = np.asarray(decision.leaders, dtype=int)
        bad = np.flatnonzero(ref_leaders != observation.leaders)
        if bad.size:
            a = int(bad[0])
            out.append(Difference(Aspect.LEADERS, a, int(observation.leaders[a]), int(ref_leaders[a]),
                                  float(bad.size), int(bad.size)))
    columns = decision.columns or {}
    if observation.qp_goals is not None and "temp_goal_x" in columns and "temp_goal_y" in columns:
        ref_goals = np.column_stack((columns["temp_goal_x"], columns["temp_goal_y"]))
        diff = np.abs(ref_goals - observation.qp_goals).max(axis=1)
        bad = np.flatnonzero(diff > _POSITION_TOL * (1 + np.abs(ref_goals).max(axis=1)))
        if bad.size:
            a = int(bad[0])
            out.append(Difference(Aspect.QP_GOALS, a, _rounded(observation.qp_goals[a]), _rounded(ref_goals[a]),
                                  float(diff[a]), int(bad.size)))
    return out
