"""The step protocol (``falsify.gate.external``): an external candidate behind
the controller interface, and every way it can misbehave as a fault with the
step -- never a hang or a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import numpy as np
import pytest

import reference
from falsify.errors import FalsifyError
from falsify.gate import ContainedFault, ExternalCommand, ExternalController, FaultKind
from falsify.gate import external

ROOT = Path(__file__).resolve().parents[3]
CANDIDATE = ROOT / "examples" / "external" / "python" / "cbfqp_candidate.py"
MISBEHAVING = Path(__file__).with_name("protocol_candidates.py")
PROTOCOL_SCHEMA = json.loads(external.SCHEMA_FILE.read_text())


def two_agents() -> reference.Scenario:
    """Two agents of one group side by side, goals 2 m ahead."""
    return reference.scenario_from_json({
        "schema": "scenario/1", "name": "pair",
        "agents": [{"start": [0.0, 0.0, 0.0], "goal": [2.0, 0.0]}, {"start": [0.0, 0.5, 0.0], "goal": [2.0, 0.5]}],
    })


def python_candidate(*faults: str) -> ExternalCommand:
    return ExternalCommand((sys.executable, str(CANDIDATE), *(a for f in faults for a in ("--fault", f))))


def misbehaving(mode: str, *extra: str) -> ExternalCommand:
    return ExternalCommand((sys.executable, str(MISBEHAVING), mode, *extra))


def run(command: ExternalCommand, scenario: reference.Scenario, steps: int, **timeouts) -> reference.Trace:
    controller = ExternalController(command, scenario, **timeouts)
    try:
        return reference.simulate(scenario, controller, steps=steps, stop_at_goal=False)
    finally:
        controller.close()


def fault_of(command: ExternalCommand, scenario: reference.Scenario, steps: int = 10, **timeouts):
    with pytest.raises(ContainedFault) as caught:
        run(command, scenario, steps, **timeouts)
    return caught.value.fault


def test_the_python_example_computes_the_reference_cbfqp_controls() -> None:
    scenario = reference.builtin_scenario("apartment")
    trace = run(python_candidate(), scenario, 40)
    expected = reference.simulate(scenario, reference.make_controller("cbfqp", scenario, solver="osqp"), steps=40,
                                  stop_at_goal=False)
    assert trace.n_steps == 40
    assert np.abs(trace.controls - expected.controls).max() < 1e-9
    assert np.abs(trace.controls).max() > 0.1  # the agents do move


@pytest.mark.parametrize("fault,kind,step,words", [
    ("crash:4", FaultKind.CRASHED, 4, "exited with code 3 before its decision answer; standard error: planted crash"),
    ("exit:6", FaultKind.CRASHED, 6, "exited with code 0"),
    ("garbage:3", FaultKind.PROTOCOL, 3, "not a JSON line: 'this is not JSON'"),
    ("nan:2", FaultKind.NOT_FINITE, 2, "is not finite"),
])
def test_a_planted_fault_is_caught_at_its_step(fault, kind, step, words) -> None:
    found = fault_of(python_candidate(fault), two_agents())
    assert (found.kind, found.step) == (kind, step)
    assert words in found.message


def test_a_hanging_candidate_is_killed_after_the_step_timeout() -> None:
    found = fault_of(python_candidate("hang:3"), two_agents(), step_timeout=3.0)
    assert (found.kind, found.step, found.message) == (FaultKind.TIMEOUT, 3, "no answer within 3 s")


@pytest.mark.parametrize("mode,kind,step,words", [
    ("old-version", FaultKind.PROTOCOL, None, "speaks 'step-protocol/0', expected 'step-protocol/1'"),
    ("wrong-step", FaultKind.PROTOCOL, 0, "answered step 1 to step 0"),
    ("array", FaultKind.PROTOCOL, 0, "expected a JSON object, got list"),
    ("error", FaultKind.RAISED, 0, "no licence for the solver"),
    ("bad-shape", FaultKind.BAD_SHAPE, 0, "controls have shape (2, 3), expected (2, 2)"),
    ("bad-goals", FaultKind.BAD_SHAPE, 0, "goals is not a numeric array"),
])
def test_a_message_outside_the_protocol_is_a_fault(mode, kind, step, words) -> None:
    found = fault_of(misbehaving(mode), two_agents())
    assert (found.kind, found.step) == (kind, step)
    assert words in found.message


def test_no_ready_answer_is_a_timeout_before_step_zero() -> None:
    found = fault_of(misbehaving("silent"), two_agents(), init_timeout=1.0)
    assert (found.kind, found.step) == (FaultKind.TIMEOUT, None)


def test_a_line_without_end_is_cut_at_the_line_limit(monkeypatch) -> None:
    monkeypatch.setattr(external, "MAX_LINE", 1000)
    found = fault_of(misbehaving("flood"), two_agents())
    assert (found.kind, found.step) == (FaultKind.PROTOCOL, 0)
    assert "longer than 1000 bytes" in found.message


def test_blank_lines_between_answers_are_allowed() -> None:
    assert run(misbehaving("blank-lines"), two_agents(), 3).n_steps == 3


def test_a_candidate_that_ignores_the_end_is_killed() -> None:
    controller = ExternalController(misbehaving("stubborn"), two_agents())
    reference.simulate(two_agents(), controller, steps=2, stop_at_goal=False)
    process = controller._process.proc
    controller.close()
    assert process.poll() is not None  # killed after the grace period, not left running


def test_what_the_gate_sends_is_step_protocol(tmp_path) -> None:
    log = tmp_path / "received.jsonl"
    run(misbehaving("record", str(log)), two_agents(), 3)
    messages = [json.loads(line) for line in log.read_text().splitlines()]
    assert [m["type"] for m in messages] == ["scenario", "step", "step", "step", "end"]
    for message in messages:
        jsonschema.validate(message, {"$ref": "#/$defs/to_candidate", **PROTOCOL_SCHEMA})
    reference.scenario_from_json(messages[0]["scenario"])  # a valid scenario/1 object
    assert [m["step"] for m in messages[1:4]] == [0, 1, 2]


def test_what_the_python_example_answers_is_step_protocol() -> None:
    scenario = two_agents().to_json()
    lines = [{"schema": "step-protocol/1", "type": "scenario", "scenario": scenario},
             {"type": "step", "step": 0, "t": 0.0, "poses": [[0.0, 0.0, 0.0], [0.0, 0.5, 0.0]],
              "controls": [[0.0, 0.0], [0.0, 0.0]]},
             {"type": "end"}]
    result = subprocess.run([sys.executable, str(CANDIDATE)], input="".join(json.dumps(m) + "\n" for m in lines),
                            capture_output=True, text=True, timeout=60)
    answers = [json.loads(line) for line in result.stdout.splitlines()]
    assert result.returncode == 0 and [a["type"] for a in answers] == ["ready", "decision"]
    for answer in answers:
        jsonschema.validate(answer, {"$ref": "#/$defs/from_candidate", **PROTOCOL_SCHEMA})
    # both agents face their goals 2 m ahead: full speed, no turn
    assert answers[1]["controls"] == [[0.3, 0.0], [0.3, 0.0]]


@pytest.mark.parametrize("text,words", [
    ("", "expected a command"),
    ("'unbalanced", "No closing quotation"),
    ("no-such-program-here --flag", "'no-such-program-here' is not an executable program"),
])
def test_a_bad_command_is_bad_usage(text, words) -> None:
    with pytest.raises(FalsifyError, match=words):
        ExternalCommand.parse(text)


def test_the_command_line_says_what_is_wrong_with_the_command(tmp_path) -> None:
    result = subprocess.run([sys.executable, "-m", "falsify", "gate", "--controller-cmd", "no-such-program-here",
                             "--out", str(tmp_path / "g")], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 2
    assert "'no-such-program-here' is not an executable program" in result.stderr
    assert "Traceback" not in result.stderr


def test_a_campaign_runs_an_external_candidate_as_plain_data() -> None:
    from falsify.controllers import ControllerSpec
    from falsify.evaluate import FAULT, evaluate

    spec = external.command_spec(f"{sys.executable} {CANDIDATE}")
    assert ControllerSpec.from_json(json.loads(json.dumps(spec.to_json()))) == spec  # what shards carry
    scenario = two_agents()
    ids = ["safety.agents", "input-bounds"]
    ours = evaluate(scenario, spec, property_ids=ids, steps=20)
    theirs = evaluate(scenario, ControllerSpec("cbfqp", "osqp"), property_ids=ids, steps=20)
    assert ours.error is None and ours.violated == ()
    assert ours.margins == pytest.approx(theirs.margins, abs=1e-9)
    crashed = evaluate(scenario, external.command_spec(f"{sys.executable} {CANDIDATE} --fault crash:4"), steps=20)
    assert crashed.violated == (FAULT,) and "crashed at step 4" in crashed.error


def test_search_takes_a_command_or_a_controller_not_both(tmp_path) -> None:
    result = subprocess.run([sys.executable, "-m", "falsify", "search", "--controller-cmd", f"{sys.executable} x.py",
                             "--controller", "cbfqp", "--out", str(tmp_path / "s")], capture_output=True, text=True,
                            cwd=ROOT)
    assert result.returncode == 2
    assert "--controller-cmd: an external candidate takes neither --controller nor --solver" in result.stderr
