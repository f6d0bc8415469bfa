"""Theorem 1, continuity: the local QP's solution map has no jump at the
states the trace visits.

Theorem 1 claims that, under strict complementary slackness, the solution
z_i^* of QP (3) is continuous in the agent's state on the interior of the
safe set.  This property probes that claim on a trace, with any solver of
the QP plug-in protocol (``solve(problem) -> LocalSolution``):

1. at a seeded sample of (step, agent) points, the agent's local problem is
   rebuilt from the trace by the caller's :class:`ProblemBuilder` (the
   controller's own problem description) with the recorded poses, the
   previous controls as neighbour controls and u_prev, the goals in force
   -- the temporary goal when ``states.csv`` records one -- and the
   maintained graph the step's QPs ran on: ``edges.csv`` of the step plus
   the edge its auction removed;
2. the agent's pose is moved by ``continuity_radius`` along each of the six
   signed axes of (x, y, theta) and a few random directions; where u moves
   by more than ``max(continuity_jump, continuity_factor * L * radius)``,
   with L the local Lipschitz estimate (median finite-difference slope at
   ``continuity_resolution`` along the axes), the change is localised by
   bisection down to ``continuity_resolution``;
3. a change of u that stays above ``max(continuity_jump, continuity_factor
   * L * width)`` over a segment of width <= ``continuity_resolution`` is a
   jump: a finding, reported with whether strict complementarity held on
   either side (from the solver's duals and the caller's
   :class:`ConstraintRows`, when they can be had; "unknown" otherwise) --
   unless it lies where Theorem 1 makes no claim: on a segment through the
   agent's goal, or where the two sides have different neighbour or
   obstacle sets (counted in ``details`` as ``jumps_at_goal`` and
   ``jumps_at_neighbour_change``).

The sample always holds step 0, the state a scenario generator places
exactly (a jump there is reproducible from the scenario alone).

Margin (dimensionless): ``1 - max over probes of (change / threshold)``;
negative exactly when a jump is found.  Cheap by design (a few hundred
solves).

The property knows QP (3) only through what its caller injects (a
:class:`ProbeQP`: the problem builder, the constraint rows, the reader of
the heading-barrier scope a trace records), so that it stays independent of
the controller's QP code; ``falsify`` injects the reference's.
NOT_APPLICABLE without a solver, without a problem builder, or when the
trace records a heading-barrier scope (A38) and no reader of it was given.
"""

from __future__ import annotations

import math

from dataclasses import dataclass
from typing import Any, Callable, Mapping, Protocol, Sequence

import numpy as np

from .errors import OptionError, PropertyError
from .events import parse_events
from .options import Options
from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["ConstraintRows", "Continuity", "HeadingScopeReader", "ProbeQP", "ProblemBuilder", "strict_complementarity",
           "solver_function"]


class ProblemBuilder(Protocol):
    """Every agent's local QP (3) at one step, from the poses and controls a trace records."""

    def __call__(self, scenario: Any, poses: np.ndarray, neighbour_controls: np.ndarray, u_prev: np.ndarray,
                 goals: np.ndarray, *, connected_edges: np.ndarray | None, neighbour_velocity: str,
                 heading_scope: Any) -> Sequence[Any]:  # pragma: no cover - protocol
        """One problem per agent, in agent order (each with ``pose``, ``goal`` and the neighbour and obstacle sets)."""
        ...


class ConstraintRows(Protocol):
    """The constraint rows of a problem's QP, in the order of its solver's duals."""

    def __call__(self, problem: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:  # pragma: no cover
        """``(A, lower, upper)``, or None when they cannot be had."""
        ...


class HeadingScopeReader(Protocol):
    """The heading-barrier scope (A38) that readings in force name, for the problem builder."""

    def __call__(self, readings: Mapping[str, Any]) -> Any:  # pragma: no cover - protocol
        """The scope, or None when ``readings`` name none; ValueError or TypeError for one it does not know."""
        ...


@dataclass(frozen=True)
class ProbeQP:
    """What the probes need of QP (3) besides a solver, injected by the caller.

    Attributes
    ----------
    problems : ProblemBuilder or None
        Rebuilds the local problems; None makes the property NOT_APPLICABLE.
    rows : ConstraintRows or None
        For the strict-complementarity report; None reports it "unknown".
    heading_scope : HeadingScopeReader or None
        Reads the scope the trace's readings record; None makes the property
        NOT_APPLICABLE on a trace that records one (``options.heading_scope``
        unset).
    """

    problems: ProblemBuilder | None = None
    rows: ConstraintRows | None = None
    heading_scope: HeadingScopeReader | None = None


def solver_function(solver: Any) -> Callable[[Any], Any]:
    """``solve(problem)`` from a LocalQPSolver object or a plain callable."""
    method = getattr(solver, "solve", None)
    if callable(method):
        return method
    if callable(solver):
        return solver
    raise OptionError(f"qp_solver: expected solve(problem) or an object with .solve, got {type(solver).__name__}")


def strict_complementarity(problem: Any, solution: Any, rows: ConstraintRows | None = None,
                           active_tol: float = 1e-6, dual_tol: float = 1e-7) -> tuple[bool | None, tuple[int, ...]]:
    """Whether strict complementary slackness holds at ``solution``.

    Returns (verdict, weakly active rows): True when every active row
    (slack <= ``active_tol (1 + |bound|)``; a row with both bounds infinite,
    such as a heading row out of scope (A38), never is) has a multiplier larger than
    ``dual_tol (1 + ||y||)`` in magnitude; False with the indices of the
    active rows whose multiplier is (nearly) zero; None when the solver gave
    no z or duals or the rows are not available.
    """
    info = getattr(solution, "info", {}) or {}
    if isinstance(info.get("strict_complementarity"), bool):
        return info["strict_complementarity"], ()
    z, y = getattr(solution, "z", None), getattr(solution, "duals", None)
    if z is None or y is None:
        return None, ()
    got = rows(problem) if rows is not None else None   # no rows: unknown
    if got is None:
        return None, ()
    a, lower, upper = got
    z, y = np.asarray(z, float), np.asarray(y, float)
    if a.shape[1] != len(z) or a.shape[0] != len(y):
        return None, ()
    az = a @ z
    with np.errstate(invalid="ignore"):
        slack = np.minimum(np.where(np.isfinite(lower), az - lower, np.inf), np.where(np.isfinite(upper), upper - az, np.inf))
        scale = 1.0 + np.minimum(np.where(np.isfinite(lower), np.abs(lower), np.inf), np.where(np.isfinite(upper), np.abs(upper), np.inf))
    active = np.isfinite(slack) & (slack <= active_tol * scale)  # a row without a bound is never active
    weak = np.flatnonzero(active & (np.abs(y) <= dual_tol * (1.0 + float(np.abs(y).max(initial=0.0)))))
    return (len(weak) == 0), tuple(int(r) for r in weak)


def _excluded_jump(pa: Any, pb: Any, width: float) -> str | None:
    """Why a jump between problems ``pa`` and ``pb`` is outside Theorem 1's claim, or None.

    ``"jumps_at_goal"``: the bracket passes through the agent's goal, which
    the theorem excludes (eps_g has no limit there, A8).
    ``"jumps_at_neighbour_change"``: the two sides have different neighbour
    or obstacle sets (an agent or obstacle at the sensing radius); the
    theorem is about one QP with fixed sets, and with ``R_c = R_s`` (A5) a
    connected neighbour at the sensing radius is on the boundary of its
    connectivity set, outside the interior the theorem speaks of.
    """
    if _through_goal(pa, pb, width):
        return "jumps_at_goal"
    sets = ("neighbour_ids", "obstacle_ids", "n_connected")
    if all(hasattr(pa, a) and hasattr(pb, a) for a in sets) and any(
            not np.array_equal(np.asarray(getattr(pa, a)), np.asarray(getattr(pb, a))) for a in sets):
        return "jumps_at_neighbour_change"
    return None


def _through_goal(pa: Any, pb: Any, width: float) -> bool:
    """Whether the segment between the two problems' positions passes within ``width`` of their goal."""
    try:
        a, b = np.asarray(pa.pose, float)[:2], np.asarray(pb.pose, float)[:2]
        goal = np.asarray(pa.goal, float)
    except AttributeError:
        return False
    ab = b - a
    t = float(np.clip(np.dot(goal - a, ab) / max(float(np.dot(ab, ab)), 1e-300), 0.0, 1.0))
    return float(np.linalg.norm(a + t * ab - goal)) <= width + 1e-12


@dataclass(frozen=True)
class _Probe:
    step: int
    agent: int
    direction: tuple[float, float, float]
    offset: float  # where along the direction the change was localised (m / rad)
    width: float
    change: float
    threshold: float
    sc: tuple[bool | None, bool | None]

    @property
    def ratio(self) -> float:
        return self.change / self.threshold


class Continuity:
    """The ``continuity`` property (module docstring).

    Parameters
    ----------
    solve : callable or LocalQPSolver, optional
        The QP solver; ``options.qp_solver`` is used when not given here.
    rows : ConstraintRows, optional
        Constraint rows of QP (3) in the order of the solver's duals, for the
        strict-complementarity report; ``qp.rows`` when not given here.
    qp : ProbeQP, optional
        The problem builder, the rows and the heading-scope reader (by
        default none of them: NOT_APPLICABLE once a solver is given).
    """

    id = "continuity"
    title = "Theorem 1: the local QP's solution is continuous in the state"
    source = "Theorem 1"
    units = "1"

    def __init__(self, solve: Any = None, rows: ConstraintRows | None = None, *, qp: ProbeQP | None = None) -> None:
        self._solve = None if solve is None else solver_function(solve)
        self.qp = qp if qp is not None else ProbeQP()
        self._rows = rows if rows is not None else self.qp.rows

    def __call__(self, trace, options: Options | None = None) -> Verdict:
        return self.check(trace, options)

    def check(self, trace, options: Options | None = None) -> Verdict:
        opts = Options.from_mapping(options)
        pid = self.id
        solve = self._solve or (solver_function(opts.qp_solver) if opts.qp_solver is not None else None)
        if solve is None:
            return Verdict.not_applicable(pid, "no QP solver given (falsify check --solver NAME)", "1")
        missing = self._missing(trace, opts)
        if missing is not None:
            return Verdict.not_applicable(pid, missing, "1")
        k_steps, n = trace.n_steps, trace.n_agents
        if k_steps == 0:
            return Verdict.not_applicable(pid, "the trace has no control period", "1")
        points = self._points(trace, opts)
        probes: list[_Probe] = []
        stats = {"points": len(points), "solves": 0, "failed_solves": 0, "base_failures": 0,
                 "max_reproduction_error": 0.0}
        for k, i in points:
            self._probe_point(trace, opts, solve, k, i, probes, stats)
        if not probes:
            return Verdict.not_applicable(pid, f"no probe completed ({stats['base_failures']} base solves failed)", "1", **stats)
        worst = max(probes, key=lambda p: p.ratio)
        margin = 1.0 - worst.ratio
        jumps = [p for p in probes if p.ratio > 1.0]
        stats["probes"] = len(probes)
        stats["jumps"] = len(jumps)

        def witness(p: _Probe) -> Witness:
            sc = ", ".join("unknown" if s is None else ("holds" if s else "fails") for s in p.sc)
            note = (f"u changes by {p.change:.4g} over {p.width:.3g} along direction "
                    f"({p.direction[0]:.3g}, {p.direction[1]:.3g}, {p.direction[2]:.3g}) at offset {p.offset:.4g} "
                    f"(threshold {p.threshold:.3g}); strict complementarity on the two sides: {sc}")
            return Witness(step=p.step, t=float(trace.t[p.step]), agents=(p.agent,), value=p.change,
                           semantics=Semantics.SAMPLE, note=note)

        if jumps:
            first = min(jumps, key=lambda p: (p.step, p.agent))
            sc_known = [s for p in jumps for s in p.sc if s is not None]
            stats["jumps_with_strict_complementarity"] = sum(1 for p in jumps if all(s is True for s in p.sc))
            stats["first_jump"] = {"direction": list(first.direction), "offset": first.offset, "width": first.width,
                                   "change": first.change, "strict_complementarity": list(first.sc)}
            msg = (f"{len(jumps)} jumps of the QP solution map found; first at step {first.step}, agent {first.agent}: "
                   f"u changes by {first.change:.4g} over {first.width:.3g}"
                   + ("" if sc_known else " (strict complementarity unknown)"))
            return Verdict(pid, Status.VIOLATED, margin, msg, witness(first), witness(worst), "1", len(jumps), stats)
        at_goal, at_change = stats.get("jumps_at_goal", 0), stats.get("jumps_at_neighbour_change", 0)
        msg = (f"no jump in {len(probes)} probes at {len(points)} (step, agent) points "
               f"(largest change/threshold {worst.ratio:.3g})"
               + (f"; {at_goal} on lines through the agent's goal" if at_goal else "")
               + (f"; {at_change} where the neighbour or obstacle set changes" if at_change else "")
               + (" -- outside Theorem 1's claim" if at_goal or at_change else ""))
        return Verdict(pid, Status.HOLDS, margin, msg, witness(worst), witness(worst), "1", 0, stats)

    # -- helpers -----------------------------------------------------------------

    def _missing(self, trace, opts: Options) -> str | None:
        """What the probes need and were not given, or None."""
        if self.qp.problems is None:
            return "no QP problem builder given (the caller injects one: ProbeQP.problems)"
        recorded = _recorded_readings(trace).get("heading_scope")
        if opts.heading_scope is None and recorded is not None and self.qp.heading_scope is None:
            return (f"the trace records heading_scope={recorded!r} and no reader of it was given "
                    f"(ProbeQP.heading_scope, or option heading_scope)")
        return None

    @staticmethod
    def _points(trace, opts: Options) -> list[tuple[int, int]]:
        k_steps, n = trace.n_steps, trace.n_agents
        if opts.continuity_points:
            for k, i in opts.continuity_points:
                if not (0 <= k < k_steps and 0 <= i < n):
                    raise OptionError(f"option continuity_points: ({k}, {i}) is not a (step 0..{k_steps - 1}, "
                                      f"agent 0..{n - 1}) pair")
            return list(opts.continuity_points)
        rng = np.random.default_rng(opts.seed)
        # step 0 always: it is the state a scenario generator places exactly
        later = rng.choice(np.arange(1, k_steps), size=min(opts.continuity_steps, k_steps) - 1, replace=False)
        steps = np.sort(np.r_[0, later].astype(int))
        out = []
        for k in steps:
            for i in np.sort(rng.choice(n, size=min(opts.continuity_agents, n), replace=False)):
                out.append((int(k), int(i)))
        return out

    def problem_factory(self, trace, opts: Options, k: int) -> Callable[[np.ndarray, int], Any]:
        """``make(delta, i)``: agent i's local QP (3) at step k with its pose moved by ``delta`` (x, y, theta).

        Rebuilt from the trace as the probes do (module docstring): recorded
        poses, previous controls, the temporary goal when recorded, the
        maintained graph before the step's auction.

        Raises
        ------
        PropertyError
            When the property was given no problem builder (``qp.problems``).
        """
        local_problems = self.qp.problems
        if local_problems is None:
            raise PropertyError("continuity: no QP problem builder given (ProbeQP.problems)")
        n = trace.n_agents
        prev = np.asarray(trace.controls[k - 1], float) if k > 0 else np.zeros((n, 2))
        goals = np.asarray(trace.goals[k], float).copy()
        cols = trace.columns or {}
        if "temp_goal_x" in cols and "temp_goal_y" in cols:
            temp = np.column_stack((np.asarray(cols["temp_goal_x"])[k], np.asarray(cols["temp_goal_y"])[k]))
            have = np.all(np.isfinite(temp), axis=1)
            goals[have] = temp[have]
        edges = None
        if trace.edges is not None:
            # the QPs of step k run on the graph before the step's auction: edges.csv plus the removed edge
            edges = np.asarray(trace.edges[k], dtype=int).reshape(-1, 2)
            if trace.events is not None:
                removed = [a.removed for a in parse_events(trace, ("auction",))[0] if a.step == k and a.removed]
                if removed:
                    edges = np.vstack((edges, np.asarray(removed, dtype=int)))
        base = np.asarray(trace.poses[k], float)

        def make(delta: np.ndarray, i: int) -> Any:
            poses = base.copy()
            poses[i] = poses[i] + delta
            return local_problems(trace.scenario, poses, prev, prev, goals, connected_edges=edges,
                                  neighbour_velocity=opts.neighbour_velocity, heading_scope=heading)[i]

        heading = opts.heading_scope if opts.heading_scope is not None else self._recorded_heading_scope(trace)
        return make

    def _recorded_heading_scope(self, trace) -> Any:
        """The heading-barrier scope (A38) the trace's ``summary.json`` records
        among its readings, or None (the problem builder's default) when it has none."""
        readings = _recorded_readings(trace)
        if readings.get("heading_scope") is None or self.qp.heading_scope is None:
            return None
        try:
            return self.qp.heading_scope(readings)
        except (ValueError, TypeError):   # "custom" or a value this version does not know: the default
            return None

    def _probe_point(self, trace, opts: Options, solve, k: int, i: int, probes: list[_Probe], stats: dict) -> None:
        make = self.problem_factory(trace, opts, k)

        def u_at(delta: np.ndarray) -> tuple[np.ndarray | None, Any, Any]:
            problem = make(delta, i)
            sol = solve(problem)
            stats["solves"] += 1
            status = getattr(getattr(sol, "status", None), "ok", None)
            if status is False:
                stats["failed_solves"] += 1
                return None, problem, sol
            return np.asarray(sol.u, float), problem, sol

        u0, p0, s0 = u_at(np.zeros(3))
        if u0 is None:
            stats["base_failures"] += 1
            return
        stats["max_reproduction_error"] = max(stats["max_reproduction_error"],
                                              float(np.abs(u0 - np.asarray(trace.controls[k, i], float)).max()))
        axes = [s * e for e in np.eye(3) for s in (1.0, -1.0)]
        rng = np.random.default_rng(opts.seed + 7919 * k + i)
        rand = [d / np.linalg.norm(d) for d in rng.normal(size=(opts.continuity_random_directions, 3))]
        res, radius = opts.continuity_resolution, opts.continuity_radius
        slopes = []
        for d in axes:
            u, _, _ = u_at(res * d)
            if u is not None:
                slopes.append(float(np.linalg.norm(u - u0)) / res)
        lipschitz = float(np.median(slopes)) if slopes else 0.0
        for d in axes + rand:
            u1, p1, s1 = u_at(radius * d)
            if u1 is None:
                continue
            change = float(np.linalg.norm(u1 - u0))
            threshold = max(opts.continuity_jump, opts.continuity_factor * lipschitz * radius)
            if change <= threshold:
                probes.append(_Probe(k, i, tuple(d), radius, radius, change, threshold, (None, None)))
                continue
            a, b, ua, ub, pa, pb, sa, sb = 0.0, radius, u0, u1, p0, p1, s0, s1
            ok = True
            while b - a > res:
                m = 0.5 * (a + b)
                um, pm, sm = u_at(m * d)
                if um is None:
                    ok = False
                    break
                if np.linalg.norm(um - ua) >= np.linalg.norm(ub - um):
                    b, ub, pb, sb = m, um, pm, sm
                else:
                    a, ua, pa, sa = m, um, pm, sm
            if not ok:
                continue
            change = float(np.linalg.norm(ub - ua))
            threshold = max(opts.continuity_jump, opts.continuity_factor * lipschitz * (b - a))
            excluded = _excluded_jump(pa, pb, res) if change > threshold else None
            if excluded is not None:
                stats[excluded] = stats.get(excluded, 0) + 1
                probes.append(_Probe(k, i, tuple(d), a, b - a, change, math.inf, (None, None)))
                continue
            sc = (None, None)
            if change > threshold:
                sc = (strict_complementarity(pa, sa, self._rows)[0], strict_complementarity(pb, sb, self._rows)[0])
            probes.append(_Probe(k, i, tuple(d), a, b - a, change, threshold, sc))



def _recorded_readings(trace) -> Mapping[str, Any]:
    """The readings in force the trace's ``summary.json`` records (empty when none)."""
    readings = (trace.summary or {}).get("readings") or {}
    return readings if isinstance(readings, Mapping) else {}
