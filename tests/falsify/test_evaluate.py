"""``falsify.evaluate``: the continuity probes get the exact solver, and find the wrap-around jump."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import properties
import reference
from falsify.controllers import ControllerSpec
from falsify.evaluate import FAULT, evaluate, verdict_json
from reference.json_numbers import json_text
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
    assert verdict.property_id == "continuity" and verdict.violated
    assert verdict.witness.step == 0 and verdict.witness.value > 1.0       # |du| over a micrometre
    assert verdict.details["jumps_with_strict_complementarity"] >= 1       # Theorem 1's hypothesis holds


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
    assert verdict.details["jumps_at_goal"] >= 1 and "outside Theorem 1's claim" in verdict.message


def test_verdicts_are_records_and_their_json_reads_back_unchanged():
    run = evaluate(_one_agent(math.pi), ControllerSpec("cbfqp"), steps=20,
                   property_ids=("continuity", "safety.agents", "safety.obstacles", "goal-reaching", "input-bounds"))
    assert [v.property_id for v in run.verdicts] == ["continuity", "safety.agents", "safety.obstacles", "goal-reaching",
                                                     "input-bounds"]
    assert all(isinstance(v, properties.Verdict) for v in run.verdicts)
    assert run.verdict("safety.obstacles").status is properties.Status.NOT_APPLICABLE
    assert run.verdict("continuity").violated and run.verdict("no-such") is None
    for v in run.verdicts:
        text = json_text(verdict_json(v))
        data = json.loads(text)
        assert data["property"] == v.property_id and data["verdict"] == v.status.value
        back = properties.Verdict.from_json(data)
        assert json_text(verdict_json(back)) == text
        assert (back.status, back.units, back.count, back.message) == (v.status, v.units, v.count, v.message)
        assert back.witness == v.witness and back.worst == v.worst
    assert run.trace_with_verdicts() is None  # no trace kept
    kept = evaluate(_one_agent(0.0), ControllerSpec("cbfqp"), steps=5, property_ids=("input-bounds",), keep_trace=True)
    recorded = kept.trace_with_verdicts().summary["properties"]
    assert recorded == {"input-bounds": kept.verdicts[0].to_json()}


def test_a_faulting_controller_is_one_violated_verdict():
    run = evaluate(reference.builtin_scenario("crossing"), ControllerSpec("tests.falsify.gate_plugins:nan_control"),
                   steps=5, property_ids=("safety.agents",))
    (fault,) = run.verdicts
    assert run.violated == (FAULT,) and fault.property_id == FAULT and fault.violated
    assert fault.margin == -1.0 and fault.robustness == -1.0 and fault.witness is None
    assert fault.message == run.error and "step 2" in fault.message
    data = json.loads(json_text(verdict_json(fault)))
    assert (data["property"], data["verdict"], data["margin"], data["witness"]) == (FAULT, "violated", -1.0, None)
    back = properties.Verdict.from_json(data)
    assert back.violated and back.message == fault.message and back.margin == -1.0
    # the shorter record earlier run logs hold reads too
    old = properties.Verdict.from_json({"property": FAULT, "verdict": "violated", "margin": -1.0, "message": "boom",
                                        "witness": None})
    assert (old.property_id, old.robustness, old.units, old.count, old.witness) == (FAULT, -1.0, "", 0, None)
