"""The closed-loop controller plug-in interface (docs/gate.md).

A controller is built by a factory from a scenario and, once per sampling
period, maps the measured :class:`State` of all agents to a
:class:`Decision` carrying the controls to hold over the next period and
optional diagnostics that the simulator writes into the trace.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Protocol, Sequence, runtime_checkable

import numpy as np

__all__ = ["State", "Decision", "Controller", "ControllerFactory"]


@dataclass(frozen=True)
class State:
    """What every controller sees at the start of a sampling period.

    Attributes
    ----------
    step : int
        Index k of the period [t_k, t_k + dt).
    t : float
        t_k = k dt in s.
    poses : ndarray, shape (N, 3)
        x, y (m), theta (rad, wrapped to [-pi, pi)).
    controls : ndarray, shape (N, 2)
        The controls (v m/s, omega rad/s) applied during the previous period
        (zeros at k = 0).
    """

    step: int
    t: float
    poses: np.ndarray
    controls: np.ndarray


@dataclass(frozen=True)
class Decision:
    """What a controller returns for one sampling period.

    Attributes
    ----------
    controls : ndarray, shape (N, 2)
        v (m/s), omega (rad/s) to hold during [t_k, t_k + dt).
    goals : ndarray, shape (N, 2), optional
        Each agent's current terminal goal (after any goal swap).
    maintained_edges : ndarray, shape (E, 2), optional
        Edges (i < j) of the maintained graph, after this step's auction.
    qp_status : tuple of str, optional
        Status of each agent's QP this step.
    leaders : ndarray, shape (N,), optional
        Each agent's leader in leader-follower mode, -1 when it has none.
    qp : tuple of mapping, optional
        One record per solved QP (keys ``agent``, ``status``, ...), written
        to ``qp.csv`` with the step.
    events : tuple of Event or mapping
        The planner / auction / goal-swap events of this step: the records of
        ``reference.events``, or their JSON objects (``events.jsonl`` without
        the step), for a controller that writes them itself.
    columns : mapping of str to ndarray (N,)
        Extra per-agent columns for ``states.csv`` (e.g. temporary goals).
    decisions : tuple of DecisionRecord
        The step's discrete decisions that were near-ties or produced an
        event, with their margins (``reference.decisions``; ``decisions.csv``).
    problems : sequence of LocalProblem, optional
        In memory only: the QP (3) instance each agent's control came from
        (after any auction re-solve), for checks that re-solve it; item i is
        agent i's (a ``reference.qp.StepProblems`` makes each on first use).
    """

    controls: np.ndarray
    goals: np.ndarray | None = None
    maintained_edges: np.ndarray | None = None
    qp_status: tuple[str, ...] | None = None
    leaders: np.ndarray | None = None
    qp: tuple[Mapping[str, Any], ...] | None = None
    events: tuple[Any, ...] = field(default_factory=tuple)
    columns: Mapping[str, np.ndarray] = field(default_factory=dict)
    decisions: tuple[Any, ...] = field(default_factory=tuple)
    problems: Sequence[Any] | None = None


@runtime_checkable
class Controller(Protocol):
    """A closed-loop controller for all agents of one scenario."""

    def step(self, state: State) -> Decision:  # pragma: no cover - protocol
        ...


ControllerFactory = Callable[..., Controller]
