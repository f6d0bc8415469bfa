"""The local QP of one agent at one step: problem data and solution records.

This is the *problem description* shared by every QP implementation (the
cvxpy reference, the OSQP build, the exact arbiter, third-party plug-ins).
It holds numbers only -- poses, velocities, closest obstacle points -- and
no constraint rows: each implementation assembles QP (3) from these numbers
with its own code (docs/architecture.md, independent oracles), following ``docs/formalization.md``.

Decision vector of QP (3), in this order (``VariableLayout``)::

    z = (v, omega,
         alpha_obs_p[0..m), alpha_obs_theta[0..m),      (3b), (3c)
         alpha_agent_p[0..n), alpha_agent_theta[0..n),  (3d), (3e)
         alpha_conn_p[0..c), alpha_conn_theta[0..c),    (3f), (3g)
         delta_p, delta_theta)                          (3h), (3i)

with m obstacles in range, n neighbours in range and c <= n of them under
connectivity constraints (the first c neighbours, see ``LocalProblem``).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol, runtime_checkable

import numpy as np

from ..json_numbers import json_number, number_from_json
from ..params import Params

__all__ = [
    "QPParams",
    "LocalProblem",
    "SolveStatus",
    "LocalSolution",
    "VariableLayout",
    "LocalQPSolver",
]


@dataclass(frozen=True)
class QPParams:
    """Constants of QP (3) (``docs/formalization.md``, assumptions A1-A14).

    Attributes
    ----------
    safety_distance : float
        d_m (m); r_obs = d_m (A2) and agents keep 2 d_m (A3).
    connect_radius : float
        Distance (m) the connectivity barrier keeps between connected
        neighbours (A5, default R_s).
    v_max, omega_max : float
        Input box (3j): |v| <= v_max (m/s), |omega| <= omega_max (rad/s) (A10).
    v_min : float
        Lower speed bound (m/s); -v_max allows reversing (A10).
    lambda_p, lambda_theta : float
        CLF rates of (3h), (3i) (1/s) (A8).
    theta_threshold : float
        theta_threshold of B_{l,theta} and B_{ij,theta} (rad) (A4).
    theta_goal_threshold : float
        theta_{g,thresh} of V_theta (rad) (A8).
    theta_connect_threshold : float
        Half-width (rad) of the heading cone of the connectivity barrier
        B~_{ij,theta} (A6).  Default 2 pi: above pi the cone is every
        heading, so (3g) does not forbid a neighbour behind the agent (with
        pi/2 a group of three or more starts outside the safe set and the
        CBF-QP deadlocks at t = 0, docs/formalization.md A6).
    weight_v, weight_omega, weight_alpha, weight_delta : float
        Diagonal of Q (A9).
    alpha_min, alpha_max : float
        Bounds on every alpha (A7; default -inf, +inf: the paper's alpha in R).
    """

    safety_distance: float = 0.1
    connect_radius: float = 1.7
    v_max: float = 0.3
    omega_max: float = 2.0
    v_min: float = -0.3
    lambda_p: float = 1.0
    lambda_theta: float = 1.0
    theta_threshold: float = math.pi / 6
    theta_goal_threshold: float = 0.05
    theta_connect_threshold: float = 2 * math.pi
    weight_v: float = 1.0
    weight_omega: float = 1.0
    weight_alpha: float = 1.0
    weight_delta: float = 1.0
    alpha_min: float = -math.inf
    alpha_max: float = math.inf

    @classmethod
    def from_params(cls, params: Params) -> "QPParams":
        """QP constants from a scenario's parameters and gains (defaults above)."""
        d = cls()
        g = params.gain
        return cls(
            safety_distance=params.safety_distance,
            connect_radius=g("connect_radius", params.sensing_radius),
            v_max=params.v_max,
            omega_max=params.omega_max,
            v_min=g("v_min", -params.v_max),
            lambda_p=g("lambda_p", d.lambda_p),
            lambda_theta=g("lambda_theta", d.lambda_theta),
            theta_threshold=g("theta_threshold", d.theta_threshold),
            theta_goal_threshold=g("theta_goal_threshold", d.theta_goal_threshold),
            theta_connect_threshold=g("theta_connect_threshold", d.theta_connect_threshold),
            weight_v=g("weight_v", d.weight_v),
            weight_omega=g("weight_omega", d.weight_omega),
            weight_alpha=g("weight_alpha", d.weight_alpha),
            weight_delta=g("weight_delta", d.weight_delta),
            alpha_min=g("alpha_min", d.alpha_min),
            alpha_max=g("alpha_max", d.alpha_max),
        )


@dataclass(frozen=True, eq=False)
class LocalProblem:
    """One agent's QP (3) instance at one step (the QP plug-in's input).

    Attributes
    ----------
    agent : int
        Index i of the agent.
    pose : ndarray, shape (3,)
        x_i = (x, y, theta) in (m, m, rad).
    goal : ndarray, shape (2,)
        The goal the CLFs drive to (terminal or temporary), m.
    u_prev : ndarray, shape (2,)
        u_{i,prev}, the agent's last computed input (v, omega); enters F.
    neighbour_ids : ndarray of int, shape (n,)
        Agents within R_s (the set N_i), connected ones first.
    neighbour_poses : ndarray, shape (n, 3)
    neighbour_controls : ndarray, shape (n, 2)
        (v_j, omega_j) used for the neighbour term dB/dx_j x_j' (A11).
    n_connected : int
        c: the first c neighbours form N~_i, under (3f)-(3g).
    obstacle_ids : ndarray of int, shape (m,)
        Obstacles within R_s (the set M_i).
    obstacle_points : ndarray, shape (m, 2)
        Closest point p_o of each obstacle to p_i, m.
    obstacle_curvature : ndarray, shape (m,)
        Distance (m) from p_i to the centre of curvature of the obstacle
        boundary at p_o: ||p_i - c|| for a circle of centre c, ||p_i - p_o||
        at a polygon vertex, +inf on a flat face.  It gives the rate of
        theta_o (A4): grad theta_o = (d_y, -d_x) / (||d|| rho), d = p_o - p_i.
    params : QPParams
    obstacle_heading_active : ndarray of bool, shape (m,), optional
        Which heading rows (3c) are imposed (A38, the heading-barrier scope);
        default all.  An inactive row stays in the layout of z and of the
        duals: it has no bounds (its dual is 0, its alpha takes its free value).
    agent_heading_active : ndarray of bool, shape (n,), optional
        Likewise for the heading rows (3e), in ``neighbour_ids`` order.
    """

    agent: int
    pose: np.ndarray
    goal: np.ndarray
    u_prev: np.ndarray
    neighbour_ids: np.ndarray
    neighbour_poses: np.ndarray
    neighbour_controls: np.ndarray
    n_connected: int
    obstacle_ids: np.ndarray
    obstacle_points: np.ndarray
    obstacle_curvature: np.ndarray
    params: QPParams = field(default_factory=QPParams)
    obstacle_heading_active: np.ndarray | None = None
    agent_heading_active: np.ndarray | None = None

    def __post_init__(self) -> None:
        for name, size in (("obstacle_heading_active", len(self.obstacle_ids)),
                           ("agent_heading_active", len(self.neighbour_ids))):
            value = getattr(self, name)
            if isinstance(value, np.ndarray) and value.dtype == np.bool_ and value.shape == (size,):
                continue  # already a mask of the right size (the step's sensing hands out such slices)
            mask = np.ones(size, dtype=bool) if value is None else np.asarray(value, dtype=bool).reshape(-1)
            if mask.shape != (size,):
                raise ValueError(f"{name}: expected {size} entries, got {mask.size}")
            object.__setattr__(self, name, mask)

    @property
    def heading_masked(self) -> bool:
        """Whether some heading row (3c) or (3e) is inactive."""
        return not (self.obstacle_heading_active.all() and self.agent_heading_active.all())

    @property
    def n_neighbours(self) -> int:
        return int(len(self.neighbour_ids))

    @property
    def n_obstacles(self) -> int:
        return int(len(self.obstacle_ids))

    @property
    def layout(self) -> "VariableLayout":
        return VariableLayout(self.n_obstacles, self.n_neighbours, self.n_connected)

    def without_connection(self, k: int) -> "LocalProblem":
        """QP(N~_i minus j): the same instance with connected neighbour ``k``
        (0 <= k < c) moved out of N~_i (used by the bids (4a)-(4b))."""
        if not 0 <= k < self.n_connected:
            raise IndexError(f"connected neighbour {k} out of range 0..{self.n_connected - 1}")
        order = np.r_[np.delete(np.arange(self.n_connected), k), k, np.arange(self.n_connected, self.n_neighbours)]
        return LocalProblem(
            agent=self.agent, pose=self.pose, goal=self.goal, u_prev=self.u_prev,
            neighbour_ids=self.neighbour_ids[order], neighbour_poses=self.neighbour_poses[order],
            neighbour_controls=self.neighbour_controls[order], n_connected=self.n_connected - 1,
            obstacle_ids=self.obstacle_ids, obstacle_points=self.obstacle_points,
            obstacle_curvature=self.obstacle_curvature, params=self.params,
            obstacle_heading_active=self.obstacle_heading_active, agent_heading_active=self.agent_heading_active[order],
        )

    def with_goal(self, goal: np.ndarray) -> "LocalProblem":
        """The same instance driving toward ``goal`` (for temporary-goal probes).

        A copy with the goal replaced: the other fields were checked when this
        instance was made, and the goal takes part in no check.
        """
        twin = object.__new__(type(self))
        twin.__dict__.update(self.__dict__, goal=np.asarray(goal, dtype=float))
        return twin

    def to_json(self) -> dict[str, Any]:
        """A JSON object that :meth:`from_json` reads back exactly (the heading
        masks only when some row is inactive)."""
        import dataclasses

        return {
            "agent": self.agent,
            "pose": self.pose.tolist(),
            "goal": self.goal.tolist(),
            "u_prev": self.u_prev.tolist(),
            "neighbour_ids": self.neighbour_ids.tolist(),
            "neighbour_poses": self.neighbour_poses.tolist(),
            "neighbour_controls": self.neighbour_controls.tolist(),
            "n_connected": self.n_connected,
            "obstacle_ids": self.obstacle_ids.tolist(),
            "obstacle_points": self.obstacle_points.tolist(),
            "obstacle_curvature": [json_number(x) for x in self.obstacle_curvature.tolist()],
            "params": {k: json_number(v) for k, v in dataclasses.asdict(self.params).items()},
            **({"obstacle_heading_active": self.obstacle_heading_active.tolist(),
                "agent_heading_active": self.agent_heading_active.tolist()} if self.heading_masked else {}),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "LocalProblem":
        return cls(
            agent=int(data["agent"]),
            pose=np.asarray(data["pose"], dtype=float),
            goal=np.asarray(data["goal"], dtype=float),
            u_prev=np.asarray(data["u_prev"], dtype=float),
            neighbour_ids=np.asarray(data["neighbour_ids"], dtype=int).reshape(-1),
            neighbour_poses=np.asarray(data["neighbour_poses"], dtype=float).reshape(-1, 3),
            neighbour_controls=np.asarray(data["neighbour_controls"], dtype=float).reshape(-1, 2),
            n_connected=int(data["n_connected"]),
            obstacle_ids=np.asarray(data["obstacle_ids"], dtype=int).reshape(-1),
            obstacle_points=np.asarray(data["obstacle_points"], dtype=float).reshape(-1, 2),
            obstacle_curvature=np.asarray([number_from_json(x) for x in data["obstacle_curvature"]], dtype=float),
            params=QPParams(**{k: number_from_json(v) for k, v in data["params"].items()}),
            obstacle_heading_active=data.get("obstacle_heading_active"),
            agent_heading_active=data.get("agent_heading_active"),
        )


@dataclass(frozen=True)
class VariableLayout:
    """Index ranges of the blocks of z for m obstacles, n neighbours, c connected."""

    m: int
    n: int
    c: int

    _ORDER = ("u", "alpha_obs_p", "alpha_obs_theta", "alpha_agent_p", "alpha_agent_theta",
              "alpha_conn_p", "alpha_conn_theta", "delta")

    def _sizes(self) -> dict[str, int]:
        return {"u": 2, "alpha_obs_p": self.m, "alpha_obs_theta": self.m, "alpha_agent_p": self.n,
                "alpha_agent_theta": self.n, "alpha_conn_p": self.c, "alpha_conn_theta": self.c, "delta": 2}

    @property
    def size(self) -> int:
        return sum(self._sizes().values())

    def block(self, name: str) -> slice:
        """Slice of z for block ``name`` (``u``, ``alpha_obs_p``, ..., ``delta``)."""
        sizes = self._sizes()
        if name not in sizes:
            raise KeyError(name)
        start = 0
        for block in self._ORDER:
            if block == name:
                return slice(start, start + sizes[name])
            start += sizes[block]
        raise AssertionError("unreachable")

    @property
    def alphas(self) -> slice:
        """All alpha variables (they are contiguous)."""
        return slice(2, self.size - 2)


class SolveStatus(enum.Enum):
    """Outcome of one local QP solve.

    ``OPTIMAL`` is claimed only when the solution passes the certificate
    check; a solver's own "solved" with large residuals is ``INACCURATE``.
    """

    OPTIMAL = "optimal"
    INACCURATE = "inaccurate"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"
    MAX_ITER = "max_iter"
    ERROR = "error"

    @property
    def ok(self) -> bool:
        return self is SolveStatus.OPTIMAL


@dataclass(frozen=True, eq=False)
class LocalSolution:
    """A solver's answer to a :class:`LocalProblem` (the QP plug-in's output).

    Attributes
    ----------
    u : ndarray, shape (2,)
        (v, omega); meaningful when ``status`` is OPTIMAL or INACCURATE.
    status : SolveStatus
    objective : float
        (1/2) z^T Q z + F^T z at z (NaN when there is no z).
    z : ndarray, shape (layout.size,), or None
        The whole decision vector (u, every alpha, both deltas).
    duals : ndarray or None
        Multipliers of the constraint rows in the order of
        ``docs/formalization.md`` §QP (3) when the solver provides them.
    solve_time : float
        Wall time of the solve in s.
    info : mapping
        Solver-specific details (iterations, residuals, message).
    """

    u: np.ndarray
    status: SolveStatus
    objective: float = math.nan
    z: np.ndarray | None = None
    duals: np.ndarray | None = None
    solve_time: float = 0.0
    info: Mapping[str, Any] = field(default_factory=dict)

    def block(self, layout: VariableLayout, name: str) -> np.ndarray:
        """The values of block ``name`` of z (empty when z is missing)."""
        if self.z is None:
            return np.full(layout.block(name).stop - layout.block(name).start, np.nan)
        return self.z[layout.block(name)]


@runtime_checkable
class LocalQPSolver(Protocol):
    """The QP plug-in (docs/gate.md): ``factory() -> solver``."""

    def solve(self, problem: LocalProblem) -> LocalSolution:  # pragma: no cover - protocol
        ...
