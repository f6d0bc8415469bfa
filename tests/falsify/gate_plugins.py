"""Deliberately broken implementations for the gate's tests (plug-ins by
``module:factory``).  Each wraps the reference CBF-QP controller and breaks
one thing, the way a port can."""

from __future__ import annotations

import os
import time

import numpy as np

import reference
from reference.qp import LocalProblem

SOLVER = os.environ.get("GATE_TEST_SOLVER", "osqp")


def _inner(scenario):
    return reference.make_controller("cbfqp", scenario, solver=SOLVER)


class _Wrapper:
    def __init__(self, scenario):
        self.scenario = scenario
        self.inner = _inner(scenario)

    def step(self, state):
        return self.inner.step(state)


def faithful(scenario):
    """The reference itself, through the plug-in interface: must pass."""
    return _Wrapper(scenario)


class _FastBound(_Wrapper):
    def __init__(self, scenario):
        super().__init__(scenario)
        self.inner = _inner(scenario.replace(params=scenario.params.replace(v_max=2 * scenario.params.v_max)))


def too_fast(scenario):
    """A speed bound twice the scenario's v_max."""
    return _FastBound(scenario)


class _Stale:
    """Each robot sees its neighbours where they were two steps ago (a delayed
    link), itself where it is: one reference controller per robot."""

    def __init__(self, scenario):
        self.inner = [_inner(scenario) for _ in range(scenario.n_agents)]
        self.history = []

    def step(self, state):
        self.history.append(state.poses.copy())
        stale = self.history[-3] if len(self.history) >= 3 else self.history[0]
        controls = np.zeros((len(self.inner), 2))
        for i, controller in enumerate(self.inner):
            seen = stale.copy()
            seen[i] = state.poses[i]
            controls[i] = controller.step(reference.State(state.step, state.t, seen, state.controls)).controls[i]
        return reference.Decision(controls=controls)


def stale_neighbours(scenario):
    """Neighbour states two steps old instead of the current ones."""
    return _Stale(scenario)


class _DuplicateGoal(_Wrapper):
    def step(self, state):
        d = self.inner.step(state)
        goals = np.array(self.scenario.goals)
        if state.step >= 5 and len(goals) > 1:
            goals[1] = goals[0]
        return reference.Decision(controls=d.controls, goals=goals, qp=d.qp, qp_status=d.qp_status)


def duplicate_goal(scenario):
    """A goal swap that gives two agents the same goal."""
    return _DuplicateGoal(scenario)


class _RareCrash(_Wrapper):
    def step(self, state):
        p = state.poses[:, :2]
        if len(p) > 1:
            d = np.linalg.norm(p[:, None] - p[None], axis=-1) + np.eye(len(p)) * 1e9
            if d.min() < 0.3:
                raise ZeroDivisionError("rare state: two agents closer than 0.3 m")
        return self.inner.step(state)


def rare_crash(scenario):
    """Raises when two agents come within 0.3 m."""
    return _RareCrash(scenario)


class _Hang(_Wrapper):
    def step(self, state):
        if state.step == 3:
            time.sleep(3600)
        return self.inner.step(state)


def hang(scenario):
    """Never returns from step 3."""
    return _Hang(scenario)


class _NaN(_Wrapper):
    def step(self, state):
        d = self.inner.step(state)
        if state.step == 2:
            controls = d.controls.copy()
            controls[0, 1] = np.nan
            return reference.Decision(controls=controls)
        return d


def nan_control(scenario):
    """Returns a NaN steering input at step 2."""
    return _NaN(scenario)


class _MirroredSolver:
    """Mirrors every neighbour and obstacle point through the agent: the
    barrier gradients of (3b)-(3g) have the wrong sign."""

    def __init__(self):
        self.inner = reference.make_solver(SOLVER)

    def solve(self, problem: LocalProblem):
        import dataclasses

        mirrored = problem.neighbour_poses.copy()
        mirrored[:, :2] = 2 * problem.pose[:2] - mirrored[:, :2]
        points = 2 * problem.pose[:2] - problem.obstacle_points
        return self.inner.solve(dataclasses.replace(problem, neighbour_poses=mirrored, obstacle_points=points))


def wrong_sign_solver():
    return _MirroredSolver()


def faithful_solver():
    return reference.make_solver(SOLVER)


def faithful_hierarchical(scenario):
    """The hierarchical controller with the OSQP build, its decisions returned
    unchanged through the plug-in interface: must pass a hierarchical gate."""
    return reference.make_controller("hierarchical", scenario, solver="osqp")


def rounding_the_other_way(scenario):
    """The hierarchical controller taking the other branch at every near-tie
    of "within R_s" (as a squared-distance test does at the boundary): an
    execution of the specification, under the readings ``former-default``
    (every heading row; the stretched chain disconnects through the near-tie
    only there: under the default, leader-follower mode steers it apart)."""
    from reference.decisions import DecisionKind

    from tests.falsify.branch_candidates import Contrarian

    return Contrarian(scenario, solver="osqp", kinds=[DecisionKind.NEIGHBOUR], heading_scope="all", mode_end="reached")


class _FlippedRow:
    """The OSQP build with one assembly bug: the v coefficient of the agent-distance
    barrier row (3d) of neighbour slot 1 has the wrong sign (in the build's NumPy path, whose
    assembly is a step of its own; the compiled kernel assembles and solves in one call)."""

    def __init__(self):
        from reference.qp.osqp_build import OSQPBuildSolver

        class Flipped(OSQPBuildSolver):
            def _assemble(self, problems):
                batch = super()._assemble(problems)
                pattern = batch.pattern
                row = 2 * pattern.padding.obstacles + 1  # (3d), neighbour slot 1
                batch.A[:, pattern.pos_v[row]] *= -1.0
                return batch

        self.inner = Flipped(kernel="numpy")

    def solve(self, problem):
        return self.inner.solve(problem)

    def solve_many(self, problems):
        return self.inner.solve_many(problems)


def flipped_row_solver():
    return _FlippedRow()
