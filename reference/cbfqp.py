"""The CBF-QP baseline of Sec. IV: QP (3) alone, no planner, no auction.

At every step each agent solves its local QP (3) toward its terminal goal,
with connectivity constraints (3f)-(3g) to every same-group neighbour within
R_s (``connected_edges=None`` in :func:`reference.qp.local_problems`, A12).
Failed solves get the documented fallback input (A13).  The paper reports
that this controller stalls behind obstacles (Figs. 3-5); it is the
comparison point of the hierarchical controller.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .controller import Decision, State
from .decisions import DecisionLog
from .errors import ControllerError
from .qp.apply import FALLBACKS, Fallback, solve_all
from .qp.build import NEIGHBOUR_VELOCITIES, NeighbourVelocity, local_problems
from .qp.heading_scope import HeadingScope, HeadingScopeRule
from .qp.problem import QPParams
from .registry import make_solver
from .scenario import Scenario

__all__ = ["CBFQPController", "CBFQP_OPTION_NAMES"]

CBFQP_OPTION_NAMES = ("fallback", "heading_cone", "heading_radius", "heading_scope", "neighbour_velocity", "qp_params")
"""Keyword options of :class:`CBFQPController` besides ``solver``."""


class CBFQPController:
    """QP (3) per agent toward the terminal goals (the paper's CBF-QP baseline).

    Parameters
    ----------
    scenario : Scenario
    solver : str or object with ``solve(problem) -> LocalSolution``
        A registered solver name (built with :func:`reference.make_solver`)
        or a solver object (QP plug-in, docs/gate.md).
    neighbour_velocity : NeighbourVelocity or its value, {"previous", "zero"}
        A11: neighbours' last applied controls, or neighbours taken as still.
    fallback : Fallback or its value, {"stop", "previous"}
        A13: input of an agent whose solve is not certified optimal.
    qp_params : QPParams, optional
        Defaults to ``QPParams.from_params(scenario.params)``.
    heading_scope : {"all", "radius", "cone"} or HeadingScope
        Which heading rows (3c), (3e) are imposed (A38).
    heading_radius, heading_cone : float
        Activation radius (m) and cone half-width (rad) of the heading scope.

    Notes
    -----
    ``u_prev`` of (3a) is each agent's last computed input (the control this
    controller returned at the previous step, fallback included; zeros at
    step 0).  Neighbour controls are ``state.controls`` (the last applied).
    """

    name = "cbfqp"

    def __init__(
        self,
        scenario: Scenario,
        *,
        solver: Any = "osqp",
        neighbour_velocity: NeighbourVelocity | str = NeighbourVelocity.ZERO,
        fallback: Fallback | str = Fallback.STOP,
        qp_params: QPParams | None = None,
        heading_scope: str | HeadingScope = HeadingScope.RADIUS,
        heading_radius: float = 0.5,
        heading_cone: float = math.pi / 2,
    ) -> None:
        if neighbour_velocity not in NEIGHBOUR_VELOCITIES:
            raise ControllerError(f"neighbour_velocity: expected one of {NEIGHBOUR_VELOCITIES}, got {neighbour_velocity!r}")
        if fallback not in FALLBACKS:
            raise ControllerError(f"fallback: expected one of {FALLBACKS}, got {fallback!r}")
        try:
            self.heading = HeadingScopeRule(HeadingScope(heading_scope), float(heading_radius), float(heading_cone))
        except (ValueError, TypeError) as exc:
            known = ", ".join(m.value for m in HeadingScope)
            raise ControllerError(f"heading scope: {exc} (heading_scope one of {known})") from None
        self.scenario = scenario
        self.solver = make_solver(solver) if isinstance(solver, str) else solver
        if not callable(getattr(self.solver, "solve", None)):
            raise ControllerError(f"solver: {type(self.solver).__name__} has no solve(problem) method")
        self.neighbour_velocity = NeighbourVelocity(neighbour_velocity)
        self.fallback = Fallback(fallback)
        self.qp_params = qp_params or QPParams.from_params(scenario.params)
        self._u_prev = np.zeros((scenario.n_agents, 2))

    def snapshot(self) -> np.ndarray:
        """The state the next step depends on besides ``state``: u_prev."""
        return self._u_prev.copy()

    def restore(self, snapshot: np.ndarray) -> None:
        self._u_prev = np.array(snapshot, dtype=float, copy=True)

    def align(self, state: State) -> None:
        """Take ``state.controls`` as every agent's last computed input u_prev."""
        if state.step > 0:
            self._u_prev = np.array(state.controls, dtype=float, copy=True)

    def step(self, state: State, decisions: DecisionLog | None = None) -> Decision:
        """Solve every agent's QP (3) at ``state`` and return the controls.

        ``decisions`` takes the neighbour and obstacle tests (near-ties are
        returned in ``Decision.decisions``).
        """
        log = decisions if decisions is not None else DecisionLog()
        if state.step == 0:
            self._u_prev = np.zeros((self.scenario.n_agents, 2))
        goals = self.scenario.goals
        problems = local_problems(
            self.scenario, state.poses, state.controls, self._u_prev, goals,
            connected_edges=None, qp_params=self.qp_params, neighbour_velocity=self.neighbour_velocity,
            decisions=log, heading_scope=self.heading,
        )
        controls, _solutions, records = solve_all(self.solver, problems, fallback=self.fallback)
        self._u_prev = controls.copy()
        return Decision(
            controls=controls,
            goals=goals.copy(),
            qp=records,
            qp_status=tuple(r["status"] for r in records),
            decisions=tuple(log.records),
            problems=problems,
        )
