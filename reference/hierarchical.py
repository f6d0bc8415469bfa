"""The hierarchical controller of the paper (Fig. 1): Algorithm 1 planner,
terminal goal swaps, the maintained graph, the edge-deletion auction
(Sec. III-C) and the CBF-CLF QP (3) per agent, with any local-QP solver.

One step, at t_k (``docs/formalization.md``, "Hierarchical controller"):

1. the maintained graph takes in the pairs that joined (A23);
2. goal swaps (A22) update the terminal goals;
3. the planner (Algorithm 1, A19-A21) updates each group's mode and the goal
   each QP drives to; its speed probes are QP (3) solves with a probe goal;
4. every agent solves QP(N~_i) (3) with N~_i from the maintained graph
   (``reference.qp.solve_all``: certificate check and fallback, A13);
5. on auction steps (A24), each group runs the auction; the winner's edge
   leaves the maintained graph and (by default) the two agents of that edge
   apply their QP solution without it this very step.

The options of the controller, one per reading of A19-A29, are in
``reference.hierarchical_options`` (importable from here too).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np

from .auction import run_auction
from .controller import Decision, State
from .decisions import DecisionKind, DecisionLog
from .dynamics import integrate
from .errors import ControllerError
from .events import Event, JoinEvent, TriggerEvent
from .goal_swap import apply_swaps, find_swaps, swap_event
from .hierarchical_options import AuctionSchedule, HierarchicalOptions, ProbeHeading, TempGoalFilter
from .hierarchical_options import OPTION_NAMES  # noqa: F401 -- read as reference.hierarchical.OPTION_NAMES
from .maintained_graph import MaintainedGraph
from .planner import Planner, PlannerSnapshot
from .probes import ProbeRule, free_space_speed, rollout_speed
from .qp.apply import Fallback, qp_record, solve_all
from .qp.build import local_problems
from .qp.problem import LocalProblem, LocalQPSolver, LocalSolution, QPParams
from .scenario import Scenario
from .sight import clearance, segment_slack

__all__ = ["AuctionSchedule", "ProbeHeading", "TempGoalFilter", "HierarchicalOptions", "HierarchicalSnapshot",
           "HierarchicalController"]


@dataclass(frozen=True, eq=False)
class HierarchicalSnapshot:
    """The controller's state between two steps (:meth:`HierarchicalController.snapshot`)."""

    graph: MaintainedGraph
    goals: np.ndarray
    planner: PlannerSnapshot
    slow_steps: np.ndarray
    last_swap: np.ndarray
    previous_positions: np.ndarray | None
    u_prev: np.ndarray

    def discrete_key(self) -> tuple:
        """What decides the controller's future discrete choices: the maintained
        graph, the terminal goals, the planner's modes and the swap timers."""
        return (self.graph.edges.tobytes(), self.goals.tobytes(), self.planner.discrete_key(),
                self.slow_steps.tobytes(), self.last_swap.tobytes())


def _resolve_solver(solver: Any) -> LocalQPSolver:
    if isinstance(solver, str):
        from .registry import make_solver

        return make_solver(solver)
    if not callable(getattr(solver, "solve", None)):
        raise ControllerError(f"hierarchical: solver {solver!r} has no solve(problem) method")
    return solver


class HierarchicalController:
    """Hierarchical deadlock-resolving controller (Sec. III), registered as
    ``"hierarchical"``.

    Parameters
    ----------
    scenario : Scenario
    solver : str or LocalQPSolver
        A registered solver name (``reference.solver_names()``) or any object
        with ``solve(problem) -> LocalSolution`` (the QP plug-in).
    **options
        See :class:`HierarchicalOptions` and ``OPTION_NAMES``.

    Notes
    -----
    ``u_prev`` of (3a) is each agent's last computed input (this controller's
    previous output, fallback and auction re-solves included; zeros at step
    0), as in the CBF-QP baseline; neighbour controls are ``state.controls``
    (A11).  The controller keeps state between steps (graph, goals, modes) and
    resets it when it sees step 0.
    """

    name = "hierarchical"

    def __init__(self, scenario: Scenario, *, solver: Any = "osqp", **options: Any) -> None:
        self.scenario = scenario
        self.options = HierarchicalOptions.build(scenario.params, **options)
        self.solver = _resolve_solver(solver)
        self.qp_params = QPParams.from_params(scenario.params)
        self.groups = scenario.groups
        self.join_radius = scenario.params.sensing_radius - self.options.join_margin
        self.extra_solves = 0
        self.reset()

    def reset(self, decisions: DecisionLog | None = None) -> None:
        """Back to t = 0: the initial maintained graph, the scenario's goals,
        every group FREE (called automatically at step 0)."""
        s = self.scenario
        n = s.n_agents
        self.graph = MaintainedGraph.initial(s.starts, self.groups, s.params.sensing_radius, decisions)
        self.goals = s.goals.copy()
        self.planner = Planner(self.groups, self.options.planner, self.options.seed)
        self.slow_steps = np.zeros(n, dtype=int)
        self.last_swap = np.full(n, -(10**9), dtype=int)
        self.previous_positions: np.ndarray | None = None
        self.u_prev = np.zeros((n, 2))

    # -- step-wise conformance ------------------------------------------------------
    def snapshot(self) -> HierarchicalSnapshot:
        """A copy of everything the next step depends on besides the state."""
        prev = None if self.previous_positions is None else self.previous_positions.copy()
        return HierarchicalSnapshot(self.graph, self.goals.copy(), self.planner.snapshot(), self.slow_steps.copy(),
                                    self.last_swap.copy(), prev, self.u_prev.copy())

    def restore(self, snapshot: HierarchicalSnapshot) -> None:
        """Back to ``snapshot`` (taken from this controller)."""
        self.graph = snapshot.graph
        self.goals = snapshot.goals.copy()
        self.planner.restore(snapshot.planner)
        self.slow_steps = snapshot.slow_steps.copy()
        self.last_swap = snapshot.last_swap.copy()
        self.previous_positions = None if snapshot.previous_positions is None else snapshot.previous_positions.copy()
        self.u_prev = snapshot.u_prev.copy()

    def align(self, state: State) -> None:
        """Take ``state.controls`` (another implementation's applied controls) as
        every agent's last computed input u_prev of (3a)."""
        if state.step > 0:
            self.u_prev = np.array(state.controls, dtype=float, copy=True)

    # -- QP helpers ---------------------------------------------------------------
    def _solve(self, problem: LocalProblem) -> tuple[np.ndarray, LocalSolution, bool]:
        """One solve; the input the agent would apply (A13 fallback) and whether it failed."""
        self.extra_solves += 1
        return self._applied(problem, self.solver.solve(problem))

    def _solve_together(self, problems: list[LocalProblem]) -> list[tuple[np.ndarray, LocalSolution, bool]]:
        """:meth:`_solve` of each problem, in one call of the solver's ``solve_many`` when it has one."""
        many = getattr(self.solver, "solve_many", None)
        if not callable(many) or not problems:
            return [self._solve(p) for p in problems]
        self.extra_solves += len(problems)
        return [self._applied(p, sol) for p, sol in zip(problems, many(problems))]

    def _applied(self, problem: LocalProblem, sol: LocalSolution) -> tuple[np.ndarray, LocalSolution, bool]:
        """The input the agent would apply under ``sol`` (A13 fallback), ``sol``, and whether it failed."""
        if sol.status.ok:
            return np.asarray(sol.u, dtype=float), sol, False
        u = problem.u_prev if self.options.fallback == Fallback.PREVIOUS else np.zeros(2)
        return np.asarray(u, dtype=float), sol, True

    def _probe(self, base: Sequence[LocalProblem], log: DecisionLog):
        """The speed probe ||p_dot_i|_p|| of Algorithm 1 under the reading in force (A21)."""
        opt = self.options
        aligned = opt.probe_heading is ProbeHeading.ALIGNED
        s = self.scenario
        calls: dict[int, int] = {}

        def probe(i: int, goal: np.ndarray) -> float:
            problem = base[i].with_goal(np.asarray(goal, dtype=float))
            if opt.probe_rule is ProbeRule.FREE_SPACE:
                calls[i] = calls.get(i, -1) + 1
                return free_space_speed(i, calls[i], problem.pose[:2], problem.goal, s.obstacles,
                                        problem.neighbour_poses[:, :2], s.params, log)
            if aligned:
                d = problem.goal - problem.pose[:2]
                if np.any(d):
                    pose = problem.pose.copy()
                    pose[2] = math.atan2(d[1], d[0])
                    problem = dataclasses.replace(problem, pose=pose)
            if opt.probe_rule is ProbeRule.ROLLOUT:
                return rollout_speed(problem, lambda pr: self._solve(pr)[0], s.obstacles, opt.probe_steps,
                                     s.params.dt)
            u, _, _ = self._solve(problem)
            return abs(float(u[0]))

        return probe

    def _free(self, origin: np.ndarray, points: np.ndarray, agent: int = 0, log: DecisionLog | None = None) -> np.ndarray:
        """Circle points admissible as temporary goals (A21): at least
        ``probe_clearance`` from every obstacle, and in line of sight from
        ``origin`` (``reference.sight``); every point with ``temp_goal_filter="none"``."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        ok = np.ones(len(points), dtype=bool)
        if not self.scenario.obstacles or self.options.temp_goal_filter is TempGoalFilter.NONE:
            return ok
        d_m = self.scenario.params.safety_distance
        log = log or DecisionLog()
        sight = segment_slack(self.scenario.obstacles, origin, points, self.scenario.params.obstacle_clearance)
        subjects = np.column_stack((np.full(len(points), agent), np.arange(len(points))))
        ok &= log.test_many(DecisionKind.TEMP_GOAL, subjects, "probe_clearance", clearance(self.scenario.obstacles, points),
                            ">=", self.options.probe_clearance)
        ok &= log.test_many(DecisionKind.TEMP_GOAL, subjects, "line_of_sight", sight, ">=", 0.0,
                            epsilon=log.tolerances.state(d_m))
        return ok

    def _sight(self, origin: np.ndarray, points: np.ndarray, _agent: int) -> np.ndarray:
        return segment_slack(self.scenario.obstacles, origin, points, self.scenario.params.obstacle_clearance)

    def _auction_groups(self, step: int, triggered: set[int]) -> list[int]:
        sched = self.options.auction_schedule
        periodic = step % self.options.auction_every == 0
        out = []
        for g in self.scenario.group_ids:
            if sched is AuctionSchedule.NEVER:
                continue
            if sched is AuctionSchedule.PERIODIC and not periodic:
                continue
            if sched is AuctionSchedule.ON_TRIGGER and g not in triggered:
                continue
            if sched is AuctionSchedule.BOTH and not (periodic or g in triggered):
                continue
            out.append(g)
        return out

    # -- the step -----------------------------------------------------------------
    def step(self, state: State, decisions: DecisionLog | None = None) -> Decision:
        """One sampling period of the hierarchical controller (see the module docstring).

        ``decisions`` takes every discrete decision of the step (a fresh log
        by default); its records are returned in ``Decision.decisions``.
        """
        opt = self.options
        log = decisions if decisions is not None else DecisionLog()
        if state.step == 0:
            self.reset(log)
        poses = np.asarray(state.poses, dtype=float)
        pos = poses[:, :2]
        applied = np.asarray(state.controls, dtype=float)
        speeds = np.abs(applied[:, 0])
        events: list[Event] = []

        # 1. joins (A23)
        if self.previous_positions is not None:
            self.graph, added = self.graph.joined(self.previous_positions, pos, self.groups, self.join_radius,
                                                  opt.join_rule, log)
            if len(added):
                events.append(JoinEvent(tuple((i, j) for i, j in added.tolist())))
        self.previous_positions = pos.copy()

        # 2. goal swaps (A22)
        slow = log.test_many(DecisionKind.SWAP, np.arange(len(speeds))[:, None], "slow", speeds, "<",
                             opt.swaps.slow_speed, units="m/s")
        self.slow_steps = np.where(slow, self.slow_steps + 1, 0)
        swaps = find_swaps(pos, self.goals, self.groups, self.slow_steps, self.last_swap, state.step, opt.swaps, log)
        if swaps:
            self.goals = apply_swaps(self.goals, swaps)
            for i, j in swaps:
                self.last_swap[[i, j]] = state.step
                self.slow_steps[[i, j]] = 0
                events.append(swap_event(i, j, self.goals))

        # 3. planner (Algorithm 1)
        base = local_problems(self.scenario, poses, applied, self.u_prev, self.goals, connected_edges=self.graph.edges,
                              qp_params=self.qp_params, neighbour_velocity=opt.neighbour_velocity, decisions=log,
                              heading_scope=opt.heading)
        plan = self.planner.update(state.step, pos, self.goals, speeds, self._probe(base, log),
                                   lambda origin, points, agent: self._free(origin, points, agent, log), log,
                                   sight=self._sight if self.scenario.obstacles else None)
        events.extend(plan.events)
        triggered = {e.group for e in plan.events if isinstance(e, TriggerEvent)}

        # 4. QP(N~_i) for every agent
        problems = base.with_goals(plan.qp_goals)
        controls, _solutions, records_t = solve_all(self.solver, problems, fallback=opt.fallback)
        records = list(records_t)
        replaced: dict[int, LocalProblem] = {}   # the problems whose auction answer is applied

        # 5. auctions (Sec. III-C)
        for g in self._auction_groups(state.step, triggered):
            controls, records = self._auction(g, problems, controls, records, plan.qp_goals, events, log,
                                              replaced)

        self.u_prev = controls.copy()
        return Decision(
            controls=controls,
            goals=self.goals.copy(),
            maintained_edges=self.graph.edges.copy(),
            qp_status=tuple(r["status"] for r in records),
            leaders=plan.leaders.copy(),
            qp=tuple(records),
            events=tuple(events),
            columns={"temp_goal_x": plan.qp_goals[:, 0].copy(), "temp_goal_y": plan.qp_goals[:, 1].copy()},
            decisions=tuple(log.records),
            problems=tuple(replaced.get(i, p) for i, p in enumerate(problems)) if replaced else problems,
        )

    def _auction(
        self,
        group: int,
        problems: Sequence[LocalProblem],
        controls: np.ndarray,
        records: list[Mapping[str, Any]],
        qp_goals: np.ndarray,
        events: list[Event],
        log: DecisionLog,
        replaced: dict[int, LocalProblem],
    ) -> tuple[np.ndarray, list[Mapping[str, Any]]]:
        dt = self.scenario.params.dt
        members = self.scenario.group_members(group).tolist()
        adj = self.graph.adjacency
        cache: dict[tuple[int, int], tuple[LocalProblem, LocalSolution, np.ndarray, bool]] = {}

        def dropped(i: int, j: int) -> int | None:
            """The place of j among i's connected neighbours; None when j is out of range (no
            constraint to drop, A12)."""
            pr = problems[i]
            connected = pr.neighbour_ids[: pr.n_connected].tolist()
            return connected.index(j) if j in connected else None

        def prepare(pairs: list[tuple[int, int]]) -> None:
            """Solve QP(N~_i minus j) of every pair the auction evaluates, together."""
            todo = [(i, j, k) for i, j in pairs if (i, j) not in cache and (k := dropped(i, j)) is not None]
            subs = [problems[i].without_connection(k) for i, _, k in todo]
            for (i, j, _), sub, (u, sol, failed) in zip(todo, subs, self._solve_together(subs)):
                cache[(i, j)] = (sub, sol, u, failed)

        def without(i: int, j: int) -> tuple[LocalProblem, LocalSolution | None, np.ndarray, bool]:
            """QP(N~_i minus j): its problem, solution, the input applied, failed."""
            if dropped(i, j) is None:
                return problems[i], None, controls[i], False
            prepare([(i, j)])
            return cache[(i, j)]

        def evaluate(i: int, j: int) -> tuple[float, float]:
            _, _, u, _ = without(i, j)
            nxt = integrate(problems[i].pose[None], u[None], dt)[0, :2]
            return float(np.linalg.norm(nxt - qp_goals[i])), abs(float(u[0]))

        d_now = {i: float(np.linalg.norm(problems[i].pose[:2] - qp_goals[i])) for i in members}
        speed_with = {i: abs(float(controls[i, 0])) for i in members}
        # one-step distances carry the QP speed accuracy over one period (A37)
        outcome = run_auction(adj, members, d_now, speed_with, evaluate, self.options.auction, group=group,
                              decisions=log, position_uncertainty=2 * dt * log.tolerances.qp_speed, prepare=prepare)
        events.append(outcome.event())
        if outcome.removed is None:
            return controls, records
        i, j = outcome.removed
        self.graph = self.graph.without(i, j)
        if self.options.apply_auction_now:
            controls = controls.copy()
            for a, b in ((i, j), (j, i)):
                sub, sol, u, failed = without(a, b)
                if sol is not None:
                    controls[a] = u
                    records[a] = qp_record(sub, sol, u, failed)
                    replaced[a] = sub
        return controls, records
