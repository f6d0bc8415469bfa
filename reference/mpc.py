"""Centralized receding-horizon MPC, the paper's second baseline (Sec. IV, Table I).

One nonlinear program over all N agents and T sampling periods
(``reference.mpc_model``), solved with CasADi + IPOPT at every sampling
instant (the paper used SNOPT, which is not freely available), warm-started
from the shifted previous solution.  Its first input is applied.

Model and constraints, at the samples t_1..t_T of the horizon:

- unicycle dynamics, the exact arc under a held input (the simulator's own
  flow, written in CasADi with a safe sinc): no discretisation error beyond
  rounding;
- input bounds ``|v| <= v_max``, ``|omega| <= omega_max`` (reversing allowed,
  as in QP (3) with A10);
- agent safety ``||p_i - p_j||^2 >= (2 d_m + margin)^2`` for every pair;
- obstacle safety: exact ``||p_i - c||^2 >= (r + d_m + margin)^2`` for
  circles; for boxes and convex polygons a separating half-plane per step,
  linearised at the previous plan (``reference.mpc_geometry``), a sound
  inner approximation of ``dist(p_i, O) >= d_m + margin``;
- connectivity: ``lambda2 > 0`` is not a smooth constraint (an eigenvalue of
  a Laplacian whose entries are indicator functions of distances), so the
  MPC keeps each group's *initial* proximity edges, ``||p_i - p_j||^2 <=
  (R_s - margin)^2``, which is sufficient (a supergraph of a connected graph
  is connected) and conservative (no edge can ever be given up).

Cost: ``sum_k w_goal ||p_i,k - p_gi||^2 + w_T ||p_i,T - p_gi||^2 + w_v v^2 +
w_omega omega^2`` over agents and steps.

Constraints that no admissible motion can reach within the horizon are
switched off (pruning, exact); all pairs stay in the NLP.  Constraints hold
at the samples only; between samples an arc can cut a corner (the
``properties`` package checks continuous time).

A solve whose result violates a constraint by more than
``feasibility_tol`` counts as failed (a failed warm-started solve is first
repeated once from the cold start); the controller then applies the first
input of the shifted previous plan, which is still feasible because the
model is exact and stopping is always admissible (zero input appended), or
zero input when no plan is left.  ``Decision.qp`` has one record per agent
and step with the solve's figures (see :data:`QP_COLUMNS`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .controller import Decision, State
from .errors import ControllerError
from .mpc_geometry import reach_steps, separating_halfplanes
from .mpc_model import MPCOptions, MPCProblem, NLPResult
from .obstacles import distances
from .scenario import Scenario

__all__ = ["MPCController", "MPCStatus", "MPCFallbackSource", "MPCSolveInfo", "QP_COLUMNS"]

QP_COLUMNS = (
    "agent", "status", "fallback", "fallback_source", "v", "omega", "objective", "solve_time", "iterations",
    "return_status", "max_violation", "horizon", "active_rows", "start",
)
"""Columns of the MPC's ``qp.csv`` records: ``status`` (:class:`MPCStatus`),
``fallback`` (1 when the applied input is not from this step's solve),
``fallback_source`` (:class:`MPCFallbackSource`: ``""``, ``"shifted_plan"`` or ``"zero"``), ``v``/``omega``
applied (m/s, rad/s), ``objective`` of the solve, ``solve_time`` (s, whole
centralized solve, repeated on each agent's row), IPOPT ``iterations`` and
``return_status``, ``max_violation`` (largest constraint violation of the
returned point, constraint units), ``horizon`` T, ``active_rows`` (rows
not pruned) and ``start`` (``"cold"``: from the held poses; ``"warm"``: from
the shifted previous primal-dual solution; ``"cold_retry"``: a failed warm
solve repeated cold, ``iterations`` and ``solve_time`` then cover both)."""

_PRUNE_SLACK = 1e-2  # m: keeps pruning exact under IPOPT's bound relaxation and rounding


class MPCStatus(str, enum.Enum):
    """Outcome of one MPC solve, as written in ``qp.csv``."""

    SOLVED = "mpc_solved"
    """IPOPT converged to its tolerance."""
    ACCEPTABLE = "mpc_acceptable"
    """IPOPT stopped at its acceptable level; the point is feasible."""
    FEASIBLE = "mpc_feasible"
    """An iteration or time limit was hit, but the point is feasible: used."""
    FAILED = "mpc_failed"
    """No feasible point: the fallback input was applied."""


class MPCFallbackSource(enum.Enum):
    """Where the applied input of one sampling instant came from, as written in ``qp.csv``."""

    NONE = ""
    """This instant's solve (no fallback)."""
    SHIFTED_PLAN = "shifted_plan"
    """The previous plan, shifted by one step."""
    ZERO = "zero"
    """Zero input: no plan left to shift."""


@dataclass(frozen=True)
class MPCSolveInfo:
    """Figures of one sampling instant's solve (also in ``qp.csv``)."""

    step: int
    status: MPCStatus
    return_status: str
    iterations: int
    solve_time: float
    objective: float
    max_violation: float
    fallback: bool
    fallback_source: MPCFallbackSource
    active_rows: int
    start: str


class MPCController:
    """Centralized MPC for all agents of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
    horizon : int
        T in sampling periods (Table I: 10 and 20).
    **options
        Any other field of :class:`reference.mpc_model.MPCOptions`
        (weights, ``safety_margin``, ``connectivity``, ``prune``,
        ``warm_start``, ``max_iter``, ``time_limit``, ``tol``,
        ``feasibility_tol``); scenario gains ``mpc_<field>`` set the weights
        and the margin when not given here.

    Attributes
    ----------
    plan : ndarray, shape (T, 5, N), or None
        The current feasible plan (v, omega, x, y, theta per step).
    history : list of MPCSolveInfo
        One entry per step.
    last_result : NLPResult or None
        The latest raw IPOPT result.

    Raises
    ------
    ControllerError
        For an unknown or invalid option.
    """

    name = "mpc"

    def __init__(self, scenario: Scenario, *, horizon: int = 10, **options: Any) -> None:
        known = {f.name for f in fields(MPCOptions)} - {"horizon"}
        unknown = sorted(set(options) - known)
        if unknown:
            raise ControllerError(f"mpc: unknown option {unknown[0]!r} (known: horizon, {', '.join(sorted(known))})")
        p = scenario.params
        for name in ("weight_goal", "weight_terminal", "weight_v", "weight_omega", "safety_margin"):
            if name not in options and f"mpc_{name}" in p.gains:
                options[name] = p.gain(f"mpc_{name}", 0.0)
        try:
            self.options = MPCOptions(horizon=horizon, **options)
        except (TypeError, ValueError) as exc:
            raise ControllerError(f"mpc: {exc}") from None
        self.scenario = scenario
        self.problem = MPCProblem(scenario, self.options)
        self.plan: np.ndarray | None = None
        self._duals: tuple[np.ndarray, np.ndarray] | None = None
        self._plan_age = 0
        self.history: list[MPCSolveInfo] = []
        self.last_result: NLPResult | None = None

    @property
    def maintained_edges(self) -> np.ndarray | None:
        """Edges (E, 2) kept under the connectivity constraint (None with ``connectivity="none"``)."""
        if self.options.connectivity == "none":
            return None
        return self.problem.layout.edges.copy()

    # -- one sampling instant ------------------------------------------------

    def _hold_guess(self, poses: np.ndarray) -> np.ndarray:
        """Zero input, every pose held: feasible whenever the current state is."""
        T, n = self.options.horizon, self.scenario.n_agents
        guess = np.zeros((T, 5, n))
        guess[:, 2:] = poses.T[None]
        return guess

    def _shifted(self, poses: np.ndarray) -> np.ndarray | None:
        """The previous plan moved one step ahead, a zero input appended,
        headings re-based on the measured (wrapped) headings."""
        if self.plan is None:
            return None
        shifted = np.concatenate((self.plan[1:], self.plan[-1:]), axis=0)
        shifted[-1, :2] = 0.0
        turns = np.round((poses[:, 2] - self.plan[0, 4]) / (2 * math.pi))
        shifted[:, 4] += 2 * math.pi * turns
        return shifted

    def _shift_duals(self) -> tuple[np.ndarray, np.ndarray] | None:
        if self._duals is None:
            return None
        return tuple(np.concatenate((d[1:], d[-1:]), axis=0) for d in self._duals)  # type: ignore[return-value]

    def _linearisation(self, points: np.ndarray) -> np.ndarray:
        """Half-planes (T, M_p, N, 3) of the polygonal obstacles at ``points`` (T, N, 2)."""
        lay = self.problem.layout
        T, n = points.shape[:2]
        out = np.zeros((T, len(lay.polygons), n, 3))
        for q, m in enumerate(lay.polygons):
            normals, offsets = separating_halfplanes(self.scenario.obstacles[m], points.reshape(-1, 2))
            out[:, q, :, :2] = normals.reshape(T, n, 2)
            out[:, q, :, 2] = offsets.reshape(T, n)
        return out

    def _active(self, poses: np.ndarray) -> np.ndarray:
        """Rows (T, n_con_step) that admissible motions can reach in the horizon."""
        lay = self.problem.layout
        T = self.options.horizon
        active = np.ones((T, lay.n_con_step), dtype=bool)
        if not self.options.prune:
            return active
        p = self.scenario.params
        step = p.v_max * p.dt  # largest displacement of one agent per period (m)
        margin = self.options.safety_margin
        pos = poses[:, :2]

        def reach(clearance: np.ndarray, agents: int) -> np.ndarray:
            return reach_steps(clearance - _PRUNE_SLACK, agents * step, T)

        if len(lay.pairs):
            d = np.linalg.norm(pos[lay.pairs[:, 0]] - pos[lay.pairs[:, 1]], axis=1)
            active[:, lay.block("pairs")] = reach(d - (p.agent_clearance + margin), 2)
        if lay.circles:
            d = np.concatenate([np.linalg.norm(pos - np.asarray(self.scenario.obstacles[m].center), axis=1)
                                - self.scenario.obstacles[m].radius for m in lay.circles])
            active[:, lay.block("circles")] = reach(d - (p.obstacle_clearance + margin), 1)
        if lay.polygons:
            d = np.concatenate([distances(self.scenario.obstacles[m], pos) for m in lay.polygons])
            active[:, lay.block("polygons")] = reach(d - (p.obstacle_clearance + margin), 1)
        if len(lay.edges):
            d = np.linalg.norm(pos[lay.edges[:, 0]] - pos[lay.edges[:, 1]], axis=1)
            active[:, lay.block("edges")] = reach((p.sensing_radius - margin) - d, 2)
        return active

    def solve(self, state: State) -> tuple[np.ndarray, MPCSolveInfo]:
        """Solve at ``state``; returns the input (N, 2) to apply and the solve's figures."""
        poses = np.asarray(state.poses, dtype=float)
        goals = self.scenario.goals
        shifted = self._shifted(poses)
        hold = self._hold_guess(poses)
        reference_plan = hold if shifted is None else shifted
        halfplanes = self._linearisation(np.transpose(reference_plan[:, 2:4], (0, 2, 1)))
        active = self._active(poses)
        warm = self.options.warm_start and shifted is not None
        duals = self._shift_duals() if warm else None
        result = self.problem.solve(poses, goals, halfplanes, active, shifted if warm else hold, duals)
        start = "warm" if warm else "cold"
        iterations, solve_time = result.iterations, result.solve_time
        if warm and result.max_violation > self.options.feasibility_tol:
            result = self.problem.solve(poses, goals, halfplanes, active, hold, None)
            start = "cold_retry"
            iterations += result.iterations
            solve_time += result.solve_time
        self.last_result = result
        feasible = result.max_violation <= self.options.feasibility_tol
        if feasible and result.return_status == "Solve_Succeeded":
            status = MPCStatus.SOLVED
        elif feasible and result.success:
            status = MPCStatus.ACCEPTABLE
        elif feasible:
            status = MPCStatus.FEASIBLE
        else:
            status = MPCStatus.FAILED
        if status is MPCStatus.FAILED:
            source = (MPCFallbackSource.SHIFTED_PLAN if shifted is not None and self._plan_age + 1 < self.options.horizon
                      else MPCFallbackSource.ZERO)
            self.plan = shifted
            self._plan_age += 1
            self._duals = self._shift_duals()
            controls = (shifted[0, :2].T.copy() if source is MPCFallbackSource.SHIFTED_PLAN
                        else np.zeros((self.scenario.n_agents, 2)))
        else:
            source = MPCFallbackSource.NONE
            self.plan = result.w.copy()
            self._plan_age = 0
            self._duals = (result.lam_x, result.lam_g)
            controls = result.w[0, :2].T.copy()
        info = MPCSolveInfo(
            step=state.step, status=status, return_status=result.return_status, iterations=iterations,
            solve_time=solve_time, objective=result.objective, max_violation=result.max_violation,
            fallback=status is MPCStatus.FAILED, fallback_source=source, active_rows=int(active.sum()), start=start,
        )
        self.history.append(info)
        return controls, info

    def step(self, state: State) -> Decision:
        """One sampling period: solve, apply the first input (or the fallback)."""
        controls, info = self.solve(state)
        p = self.scenario.params
        controls = np.column_stack((np.clip(controls[:, 0], -p.v_max, p.v_max),
                                    np.clip(controls[:, 1], -p.omega_max, p.omega_max)))
        records = tuple(
            {
                "agent": i, "status": info.status.value, "fallback": int(info.fallback),
                "fallback_source": info.fallback_source.value, "v": float(controls[i, 0]), "omega": float(controls[i, 1]),
                "objective": info.objective, "solve_time": info.solve_time, "iterations": info.iterations,
                "return_status": info.return_status, "max_violation": info.max_violation,
                "horizon": self.options.horizon, "active_rows": info.active_rows, "start": info.start,
            }
            for i in range(self.scenario.n_agents)
        )
        return Decision(
            controls=controls,
            goals=self.scenario.goals.copy(),
            maintained_edges=self.maintained_edges,
            qp_status=tuple(info.status.value for _ in range(self.scenario.n_agents)),
            qp=records,
        )
