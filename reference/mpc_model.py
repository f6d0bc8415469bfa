"""The centralized MPC baseline's nonlinear program, built once in CasADi.

Multiple shooting over a horizon of T sampling periods for all N agents.
Per step k = 1..T the decision vector holds the input applied during period
k - 1 and the pose reached at t_k; per step the constraint vector holds

====================  =====  ==================================================
block                 rows   row
====================  =====  ==================================================
dynamics              3 N    ``x_k - F(x_{k-1}, u_{k-1}) = 0`` (exact arc)
agent pairs           P      ``||p_i - p_j||^2 >= (2 d_m + margin)^2``
circles               N M_c  ``||p_i - c||^2 >= (r + d_m + margin)^2``
boxes / polygons      N M_p  ``n . p_i - b >= d_m + margin`` (half-plane)
connectivity edges    E      ``||p_i - p_j||^2 <= (R_s - margin)^2``
====================  =====  ==================================================

``F`` is the exact unicycle flow under a held input (``reference.dynamics``),
written in CasADi with a safe sinc: ``sin(s)/s`` for ``|s| >= 1e-3`` and
``1 - s^2/6 + s^4/120`` below (truncation error ``< s^6/5040 < 2e-22``), so
the predicted poses equal the simulator's to rounding.  The half-plane data
``(n, b)`` and the current state and goals are NLP parameters, constraints
are switched off by infinite bounds, so that each sampling instant only
re-solves the same NLP.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .mpc_geometry import is_polygonal
from .scenario import Scenario

__all__ = ["MPCOptions", "MPCLayout", "MPCProblem", "NLPResult", "safe_sinc", "connectivity_edges"]

_INF = np.inf


@dataclass(frozen=True)
class MPCOptions:
    """Options of the MPC baseline (``reference.make_controller("mpc", ..., **options)``).

    Attributes
    ----------
    horizon : int
        T, prediction horizon in sampling periods (Table I: 10 and 20).
    weight_goal, weight_terminal : float
        Stage and terminal weights (1/m^2) on ``||p_i,k - p_gi||^2``.
    weight_v, weight_omega : float
        Input-effort weights on ``v^2`` (s^2/m^2) and ``omega^2`` (s^2/rad^2).
    safety_margin : float
        m added to ``2 d_m`` and ``d_m`` and subtracted from ``R_s`` in the
        constraints, so that IPOPT's constraint tolerance cannot turn a
        satisfied NLP into a violated sample.
    connectivity : {"initial", "tree", "none"}
        Edges kept under ``||p_i - p_j|| <= R_s``: every edge of each group's
        proximity graph at t = 0, a minimum spanning tree of it, or none.
    prune : bool
        Switch off constraints that are unreachable within the horizon.
    warm_start : bool
        Start IPOPT from the shifted previous solution (primal and dual).
    max_iter : int
        IPOPT iteration limit per solve.
    time_limit : float
        IPOPT CPU-time limit per solve (s, IPOPT's ``max_cpu_time``: process
        CPU time, so that a loaded machine does not change the closed loop);
        a failed warm solve is repeated cold, so one sampling instant can
        take up to twice this.
    tol : float
        IPOPT convergence tolerance.
    feasibility_tol : float
        Largest constraint violation (constraint units) at which a solution
        that IPOPT did not certify optimal is still used.
    """

    horizon: int = 10
    weight_goal: float = 1.0
    weight_terminal: float = 10.0
    weight_v: float = 0.1
    weight_omega: float = 0.01
    safety_margin: float = 1e-3
    connectivity: str = "initial"
    prune: bool = True
    warm_start: bool = True
    max_iter: int = 100
    time_limit: float = 10.0
    tol: float = 1e-6
    feasibility_tol: float = 1e-6

    def __post_init__(self) -> None:
        if isinstance(self.horizon, bool) or not isinstance(self.horizon, int) or self.horizon < 1:
            raise ValueError(f"horizon: expected a positive integer, got {self.horizon!r}")
        if self.connectivity not in ("initial", "tree", "none"):
            raise ValueError(f"connectivity: expected 'initial', 'tree' or 'none', got {self.connectivity!r}")
        for name in ("weight_goal", "weight_terminal", "weight_v", "weight_omega", "safety_margin"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) < 0:
                raise ValueError(f"{name}: expected a finite non-negative number, got {getattr(self, name)!r}")
        for name in ("time_limit", "tol", "feasibility_tol"):
            if not np.isfinite(getattr(self, name)) or getattr(self, name) <= 0:
                raise ValueError(f"{name}: expected a positive number, got {getattr(self, name)!r}")
        if isinstance(self.max_iter, bool) or not isinstance(self.max_iter, int) or self.max_iter < 1:
            raise ValueError(f"max_iter: expected a positive integer, got {self.max_iter!r}")


@dataclass(frozen=True)
class MPCLayout:
    """Sizes of one horizon step's blocks (see the module docstring).

    Attributes
    ----------
    n_agents, horizon : int
    pairs : ndarray, shape (P, 2)
        All agent pairs i < j.
    circles, polygons : tuple of int
        Indices into ``scenario.obstacles``.
    edges : ndarray, shape (E, 2)
        Connectivity edges.
    """

    n_agents: int
    horizon: int
    pairs: np.ndarray
    circles: tuple[int, ...]
    polygons: tuple[int, ...]
    edges: np.ndarray

    @property
    def n_var_step(self) -> int:
        """Variables per step: v (N), omega (N), x, y, theta (N each)."""
        return 5 * self.n_agents

    @property
    def block_sizes(self) -> tuple[int, int, int, int, int]:
        n = self.n_agents
        return (3 * n, len(self.pairs), n * len(self.circles), n * len(self.polygons), len(self.edges))

    @property
    def n_con_step(self) -> int:
        return sum(self.block_sizes)

    def block(self, name: str) -> slice:
        """Row slice of block ``name`` within one step's constraints."""
        names = ("dynamics", "pairs", "circles", "polygons", "edges")
        start = sum(self.block_sizes[: names.index(name)])
        return slice(start, start + self.block_sizes[names.index(name)])


@dataclass(frozen=True)
class NLPResult:
    """One IPOPT solve.

    Attributes
    ----------
    w : ndarray, shape (T, 5, N)
        Per step: v, omega (input of period k - 1), x, y, theta (pose at t_k).
    lam_x : ndarray, shape (T, 5, N)
    lam_g : ndarray, shape (T, n_con_step)
    g : ndarray, shape (T, n_con_step)
        Constraint values at ``w``.
    objective : float
    return_status : str
        IPOPT's status string.
    success : bool
        IPOPT reported success (optimal or acceptable).
    iterations : int
    solve_time : float
        Wall time of the call (s).
    max_violation : float
        Largest bound violation of ``g`` (constraint units).
    """

    w: np.ndarray
    lam_x: np.ndarray
    lam_g: np.ndarray
    g: np.ndarray
    objective: float
    return_status: str
    success: bool
    iterations: int
    solve_time: float
    max_violation: float


def safe_sinc(s: ca.SX) -> ca.SX:
    """``sin(s) / s`` with its Taylor polynomial near 0 (elementwise, smooth)."""
    return ca.if_else(ca.fabs(s) < 1e-3, 1 - s**2 / 6 + s**4 / 120, ca.sin(s) / ca.fmax(ca.fabs(s), 1e-3) * ca.sign(s))


def connectivity_edges(scenario: Scenario, mode: str) -> np.ndarray:
    """Edges (i < j) kept under the connectivity constraint, shape (E, 2).

    ``"initial"``: every same-group pair within R_s at t = 0; ``"tree"``: a
    minimum spanning tree of that graph per group; ``"none"``: no edge.
    """
    if mode == "none":
        return np.empty((0, 2), dtype=int)
    from scipy.sparse.csgraph import minimum_spanning_tree

    starts = scenario.starts[:, :2]
    radius = scenario.params.sensing_radius
    out = []
    for g in scenario.group_ids:
        members = scenario.group_members(g)
        d = np.linalg.norm(starts[members, None] - starts[None, members], axis=-1)
        adjacent = np.triu(d <= radius, 1)
        if mode == "tree":
            weights = np.where(adjacent, np.maximum(d, 1e-12), 0.0)
            adjacent = minimum_spanning_tree(weights).toarray() > 0
        a, b = np.nonzero(adjacent)
        out.extend((int(min(members[x], members[y])), int(max(members[x], members[y]))) for x, y in zip(a, b))
    return np.array(sorted(out), dtype=int).reshape(-1, 2)


def _layout(scenario: Scenario, options: MPCOptions) -> MPCLayout:
    """The block sizes of the scenario's NLP."""
    n = scenario.n_agents
    return MPCLayout(
        n_agents=n,
        horizon=options.horizon,
        pairs=np.array(list(itertools.combinations(range(n), 2)), dtype=int).reshape(-1, 2),
        circles=tuple(k for k, o in enumerate(scenario.obstacles) if not is_polygonal(o)),
        polygons=tuple(k for k, o in enumerate(scenario.obstacles) if is_polygonal(o)),
        edges=connectivity_edges(scenario, options.connectivity),
    )


def _nlp(scenario: Scenario, options: MPCOptions, lay: MPCLayout) -> dict[str, ca.SX]:
    """The NLP's decision vector, parameters, cost and constraints (the module docstring's blocks)."""
    n, horizon = lay.n_agents, lay.horizon
    n_poly = len(lay.polygons)
    w = ca.SX.sym("w", horizon * lay.n_var_step)
    par = ca.SX.sym("p", 5 * n + horizon * n_poly * n * 3)
    x_prev = [par[0:n], par[n : 2 * n], par[2 * n : 3 * n]]
    gx, gy = par[3 * n : 4 * n], par[4 * n : 5 * n]
    hp0 = 5 * n
    dt = scenario.params.dt
    cost = 0
    rows = []
    pi_, pj_ = lay.pairs[:, 0].tolist(), lay.pairs[:, 1].tolist()
    ei, ej = lay.edges[:, 0].tolist(), lay.edges[:, 1].tolist()
    for k in range(horizon):
        base = k * lay.n_var_step
        v, om = w[base : base + n], w[base + n : base + 2 * n]
        x, y, th = w[base + 2 * n : base + 3 * n], w[base + 3 * n : base + 4 * n], w[base + 4 * n : base + 5 * n]
        half = om * (dt / 2)
        chord = v * dt * safe_sinc(half)
        heading = x_prev[2] + half
        rows.append(x - (x_prev[0] + chord * ca.cos(heading)))
        rows.append(y - (x_prev[1] + chord * ca.sin(heading)))
        rows.append(th - (x_prev[2] + om * dt))
        if len(pi_):
            rows.append((x[pi_] - x[pj_]) ** 2 + (y[pi_] - y[pj_]) ** 2)
        for m in lay.circles:
            cx, cy = scenario.obstacles[m].center
            rows.append((x - cx) ** 2 + (y - cy) ** 2)
        for q in range(n_poly):
            off = hp0 + ((k * n_poly + q) * n) * 3
            hp = ca.reshape(par[off : off + 3 * n], 3, n).T  # rows: agents; columns: n_x, n_y, b
            rows.append(hp[:, 0] * x + hp[:, 1] * y - hp[:, 2])
        if len(ei):
            rows.append((x[ei] - x[ej]) ** 2 + (y[ei] - y[ej]) ** 2)
        dist2 = ca.sumsqr(x - gx) + ca.sumsqr(y - gy)
        cost += options.weight_goal * dist2 + options.weight_v * ca.sumsqr(v) + options.weight_omega * ca.sumsqr(om)
        if k == horizon - 1:
            cost += options.weight_terminal * dist2
        x_prev = [x, y, th]
    return {"x": w, "p": par, "f": cost, "g": ca.vertcat(*rows)}


def _ipopt_options(options: MPCOptions) -> dict[str, object]:
    """IPOPT's options, the warm-start ones included when ``options.warm_start``."""
    ipopt = {
        "print_level": 0,
        "sb": "yes",
        "max_iter": options.max_iter,
        "max_cpu_time": float(options.time_limit),
        "tol": options.tol,
        "acceptable_tol": max(options.tol, 1e-4),
        "acceptable_iter": 5,
    }
    if options.warm_start:
        ipopt.update({
            "warm_start_init_point": "yes",
            "warm_start_bound_push": 1e-6,
            "warm_start_slack_bound_push": 1e-6,
            "warm_start_mult_bound_push": 1e-6,
            "mu_init": 1e-4,
            "mu_strategy": "adaptive",
        })
    return ipopt


def _constraint_bounds(scenario: Scenario, options: MPCOptions, lay: MPCLayout) -> tuple[np.ndarray, np.ndarray]:
    """The bound templates ``lbg``, ``ubg`` of the constraints, shape (T, n_con_step)."""
    p = scenario.params
    margin = options.safety_margin
    lbg = np.empty((lay.horizon, lay.n_con_step))
    ubg = np.empty((lay.horizon, lay.n_con_step))
    lbg[:, lay.block("dynamics")] = 0.0
    ubg[:, lay.block("dynamics")] = 0.0
    lbg[:, lay.block("pairs")] = (p.agent_clearance + margin) ** 2
    ubg[:, lay.block("pairs")] = _INF
    radii = np.repeat([scenario.obstacles[m].radius for m in lay.circles], lay.n_agents) if lay.circles else np.empty(0)
    lbg[:, lay.block("circles")] = (radii + p.obstacle_clearance + margin) ** 2
    ubg[:, lay.block("circles")] = _INF
    lbg[:, lay.block("polygons")] = p.obstacle_clearance + margin
    ubg[:, lay.block("polygons")] = _INF
    lbg[:, lay.block("edges")] = -_INF
    ubg[:, lay.block("edges")] = (p.sensing_radius - margin) ** 2
    return lbg, ubg


class MPCProblem:
    """The parametric NLP of the MPC baseline and its IPOPT solver, built once.

    Parameters
    ----------
    scenario : Scenario
    options : MPCOptions
    """

    def __init__(self, scenario: Scenario, options: MPCOptions) -> None:
        self.scenario = scenario
        self.options = options
        p = scenario.params
        n, horizon = scenario.n_agents, options.horizon
        self.layout = _layout(scenario, options)
        lay = self.layout
        nlp = _nlp(scenario, options, lay)
        ipopt = _ipopt_options(options)
        self._solver_warm: ca.Function | None = None
        base_opts = {"print_time": False, "record_time": True, "error_on_fail": False}
        self._solver = ca.nlpsol("mpc_cold", "ipopt", nlp, {**base_opts, "ipopt": {k: v for k, v in ipopt.items()
                                                                                   if not k.startswith(("warm_start", "mu_"))}})
        if options.warm_start:
            self._solver_warm = ca.nlpsol("mpc_warm", "ipopt", nlp, {**base_opts, "ipopt": ipopt})
        # Bound templates.
        self.lbg, self.ubg = _constraint_bounds(scenario, options, lay)
        lbx = np.full((horizon, 5, n), -_INF)
        ubx = np.full((horizon, 5, n), _INF)
        lbx[:, 0], ubx[:, 0] = -p.v_max, p.v_max
        lbx[:, 1], ubx[:, 1] = -p.omega_max, p.omega_max
        self.lbx, self.ubx = lbx, ubx

    def solve(
        self,
        poses: np.ndarray,
        goals: np.ndarray,
        halfplanes: np.ndarray,
        active: np.ndarray,
        guess: np.ndarray,
        duals: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> NLPResult:
        """Solve the NLP once.

        Parameters
        ----------
        poses : ndarray, shape (N, 3)
            Current poses x_0.
        goals : ndarray, shape (N, 2)
        halfplanes : ndarray, shape (T, M_p, N, 3)
            ``(n_x, n_y, b)`` per step, polygonal obstacle and agent.
        active : ndarray of bool, shape (T, n_con_step)
            Rows whose bounds are enforced; the others get infinite bounds.
        guess : ndarray, shape (T, 5, N)
            Primal initial point.
        duals : (lam_x (T, 5, N), lam_g (T, n_con_step)), optional
            Dual initial point; given, the warm-start solver is used.
        """
        lay = self.layout
        par = np.concatenate((poses[:, 0], poses[:, 1], poses[:, 2], goals[:, 0], goals[:, 1],
                              np.asarray(halfplanes, dtype=float).ravel()))
        lbg = np.where(active, self.lbg, -_INF)
        ubg = np.where(active, self.ubg, _INF)
        args = dict(x0=guess.ravel(), p=par, lbx=self.lbx.ravel(), ubx=self.ubx.ravel(), lbg=lbg.ravel(), ubg=ubg.ravel())
        solver = self._solver
        if duals is not None and self._solver_warm is not None:
            solver = self._solver_warm
            args.update(lam_x0=duals[0].ravel(), lam_g0=duals[1].ravel())
        began = time.perf_counter()
        out = solver(**args)
        elapsed = time.perf_counter() - began
        stats = solver.stats()
        shape_w = (lay.horizon, 5, lay.n_agents)
        shape_g = (lay.horizon, lay.n_con_step)
        g = np.asarray(out["g"]).reshape(shape_g)
        w = np.asarray(out["x"]).reshape(shape_w)
        with np.errstate(invalid="ignore"):
            viol_g = np.maximum(np.nan_to_num(lbg - g, nan=_INF, neginf=0.0), np.nan_to_num(g - ubg, nan=_INF, neginf=0.0))
        viol_x = np.maximum(self.lbx - w, w - self.ubx)
        max_violation = float(max(np.max(viol_g, initial=0.0), np.max(np.nan_to_num(viol_x, nan=_INF, neginf=0.0), initial=0.0), 0.0))
        if not np.all(np.isfinite(w)):
            max_violation = _INF
        return NLPResult(
            w=w,
            lam_x=np.asarray(out["lam_x"]).reshape(shape_w),
            lam_g=np.asarray(out["lam_g"]).reshape(shape_g),
            g=g,
            objective=float(out["f"]),
            return_status=str(stats.get("return_status", "unknown")),
            success=bool(stats.get("success", False)),
            iterations=int(stats.get("iter_count", -1)),
            solve_time=elapsed,
            max_violation=max_violation,
        )
