"""``falsify.evaluate``: the continuity probes get the exact solver, and find the wrap-around jump."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from falsify.controllers import ControllerSpec
from falsify.evaluate import evaluate
from reference import Agent, Params, Scenario
from reference.qp.arbiter import DAQPArbiter
from reference.qp.build import local_problems


def _one_agent(heading: float) -> Scenario:
    return Scenario("turn", Params(max_steps=40), (Agent((0.0, 0.0, heading), (2.0, 0.0), 0),), ())


def test_the_heading_error_wrap_makes_omega_jump():
    # goal straight behind: eps_g = +-pi on the two sides of y = 0 (A15), and the
    # heading CLF (3i) turns the agent the opposite way on each side
    s = _one_agent(math.pi)
    zero = np.zeros((1, 2))
    omegas = []
    for dy in (-1e-7, 1e-7):
        problem = local_problems(s, np.array([[0.0, dy, math.pi]]), zero, zero, s.goals)[0]
        sol = DAQPArbiter().solve(problem)
        assert sol.status is reference.qp.SolveStatus.OPTIMAL
        omegas.append(sol.u[1])
    assert omegas[0] * omegas[1] < 0 and abs(omegas[0] - omegas[1]) > 1.0


@pytest.mark.parametrize("kind", ["cbfqp", "hierarchical"])
def test_continuity_is_violated_at_the_reversal_with_strict_complementarity(kind):
    run = evaluate(_one_agent(math.pi), ControllerSpec(kind), property_ids=("continuity",), steps=20)
    verdict = run.verdicts[0]
    assert run.violated == ("continuity",)
    assert verdict["step"] == 0 and verdict["value"] > 1.0                 # |du| over a micrometre
    assert verdict["details"]["jumps_with_strict_complementarity"] >= 1     # Theorem 1's hypothesis holds


def test_continuity_holds_when_the_agent_faces_its_goal():
    run = evaluate(_one_agent(0.0), ControllerSpec("cbfqp"), property_ids=("continuity",), steps=20)
    assert run.violated == () and run.margins["continuity"] > 0.5


def test_a_given_probe_solver_is_used():
    calls = []

    def solve(problem):
        calls.append(problem.agent)
        return DAQPArbiter().solve(problem)

    evaluate(_one_agent(0.0), ControllerSpec("cbfqp"), property_ids=("continuity",), steps=5,
             options={"qp_solver": solve})
    assert calls and set(calls) == {0}


def test_a_jump_on_a_line_through_the_goal_is_excluded():
    # from a campaign: agent 0 starts on its goal; moving it along x crosses x_g, where
    # eps_g switches between 0 and pi -- a point Theorem 1 excludes
    s = Scenario("at-goal", Params(max_steps=40), (Agent((0.0, 0.0, 0.0), (0.0, 0.0), 0),
                                                   Agent((0.3, 0.0, 2.44685437739309), (0.0, 0.25), 0)), ())
    run = evaluate(s, ControllerSpec("hierarchical"), property_ids=("continuity",), steps=40)
    verdict = run.verdicts[0]
    assert run.violated == ()
    assert verdict["details"]["jumps_at_goal"] >= 1 and "outside Theorem 1's claim" in verdict["message"]
