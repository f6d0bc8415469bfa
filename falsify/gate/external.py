"""External candidates: a controller in any language, gated over pipes (``step-protocol/1``).

The candidate is a program (a C++ binary, a script, a ROS node behind a
small bridge) that the gate starts as a subprocess.  It reads one JSON
object a line on standard input -- the scenario once, then the state of
every step -- and answers one JSON object a line on standard output: a
``ready`` message, then one ``decision`` per step.  ``docs/gate.md`` gives
the messages; ``step-protocol-1.schema.json`` beside this module is their
JSON Schema.

The decisions become :class:`reference.Decision` objects, so every check of
the gate applies unchanged, and the containment is that of the in-process
plug-ins (:mod:`.containment`): a time limit on every answer, and every
way the candidate can fail -- no answer, an exit, a line that is not JSON,
a wrong shape, NaN -- is a :class:`Fault` with the step, never a hang or a
traceback of the gate.  Nothing the candidate sends is executed or
unpickled; its standard error goes to a temporary file whose last lines
are quoted when it dies.
"""

from __future__ import annotations

import json
import os
import queue
import shlex
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import weakref
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, Mapping

import numpy as np

import reference
from reference import schemas

from ..controllers import ControllerSpec
from ..errors import FalsifyError
from .containment import ContainedController, ContainedFault, Fault, FaultKind, decision_from_json

__all__ = ["PROTOCOL", "SCHEMA_FILE", "MAX_LINE", "ExternalCommand", "ExternalController", "command_controller",
           "command_spec", "contain"]

PROTOCOL = schemas.STEP_PROTOCOL
SCHEMA_FILE = Path(__file__).with_name("step-protocol-1.schema.json")
MAX_LINE = 16 * 2**20
"""Longest line (bytes) the gate reads from a candidate; a longer one is a protocol fault."""

_EOF = object()
_TOO_LONG = object()
_EXIT_GRACE = 2.0  # s a candidate has to exit after the end message or an EOF


@dataclass(frozen=True)
class ExternalCommand:
    """The command line of an external candidate.

    Attributes
    ----------
    argv : tuple of str
        Program and arguments (no shell: ``"CMD ARGS"`` is split like a
        POSIX shell would, without expansions).
    """

    argv: tuple[str, ...]
    kind: ClassVar[str] = "external"
    solver: ClassVar[None] = None

    @classmethod
    def parse(cls, text: str) -> "ExternalCommand":
        """The command ``text``, checked to name an executable program.

        Raises
        ------
        FalsifyError
            When ``text`` is empty or unbalanced, or its program cannot be found.
        """
        try:
            argv = tuple(shlex.split(text))
        except ValueError as exc:
            raise FalsifyError(f"--controller-cmd {text!r}: {exc}") from None
        if not argv:
            raise FalsifyError("--controller-cmd: expected a command, got an empty string")
        if shutil.which(argv[0]) is None:
            raise FalsifyError(f"--controller-cmd {text!r}: {argv[0]!r} is not an executable program "
                               "(not found on PATH, or not executable)")
        return cls(argv)

    @property
    def label(self) -> str:
        return shlex.join(self.argv)


class _Process:
    """The candidate process and the threads that carry its pipes, so that
    neither a silent nor a flooding candidate can block the gate."""

    def __init__(self, argv: tuple[str, ...]) -> None:
        self.stderr = tempfile.TemporaryFile()
        try:
            self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=self.stderr,
                                         start_new_session=os.name == "posix")
        except OSError as exc:
            self.stderr.close()
            raise ContainedFault(Fault(FaultKind.CRASHED, f"cannot start {argv[0]!r}: {exc.strerror or exc}")) from None
        self.inbox: queue.Queue = queue.Queue()
        self.outbox: queue.Queue = queue.Queue()
        self.threads = [threading.Thread(target=self._read, daemon=True),
                        threading.Thread(target=self._write, daemon=True)]
        for thread in self.threads:
            thread.start()

    def _read(self) -> None:
        stream = self.proc.stdout
        while True:
            try:
                line = stream.readline(MAX_LINE + 1)
            except (OSError, ValueError):
                line = b""
            if not line:
                self.inbox.put(_EOF)
                return
            if len(line) > MAX_LINE:
                self.inbox.put(_TOO_LONG)
                return
            self.inbox.put(line)

    def _write(self) -> None:
        stream = self.proc.stdin
        while (data := self.outbox.get()) is not None:
            try:
                stream.write(data)
                stream.flush()
            except (OSError, ValueError):
                break  # the candidate closed its input: the reader sees why
        try:
            stream.close()
        except (OSError, ValueError):
            pass

    def send(self, message: Mapping[str, Any]) -> None:
        self.outbox.put((json.dumps(message, allow_nan=False) + "\n").encode())

    def exit_code(self) -> int | None:
        try:
            return self.proc.wait(timeout=_EXIT_GRACE)
        except subprocess.TimeoutExpired:
            return None

    def stderr_tail(self, lines: int = 3) -> str:
        try:
            self.stderr.seek(max(0, self.stderr.seek(0, os.SEEK_END) - 2000))
            text = self.stderr.read().decode("utf-8", "replace").strip().splitlines()[-lines:]
        except (OSError, ValueError):
            return ""
        return "; standard error: " + " | ".join(text) if text else ""

    def close(self) -> None:
        """The ``end`` message and the end of the input, then a kill after a grace period."""
        if self.proc.poll() is None:
            self.send({"type": "end"})
            self.outbox.put(None)
            if self.exit_code() is None:
                self.kill()
        self.outbox.put(None)
        for thread in self.threads:
            thread.join(timeout=_EXIT_GRACE)
        for stream in (self.proc.stdout, self.stderr):
            try:
                stream.close()
            except (OSError, ValueError):
                pass

    def kill(self) -> None:
        """Kill the running candidate and, on POSIX, every process it started
        (its own session: the group is the candidate's while it is unreaped)."""
        try:
            if os.name == "posix":
                os.killpg(self.proc.pid, signal.SIGKILL)
            else:
                self.proc.kill()
        except (ProcessLookupError, PermissionError):
            pass
        self.proc.wait()


class ExternalController:
    """An external candidate behind the controller interface (``step(state) -> Decision``).

    Parameters
    ----------
    command : ExternalCommand
    scenario : reference.Scenario
        Sent once, as the ``scenario/1`` object.
    step_timeout : float
        Seconds allowed for each decision.
    init_timeout : float
        Seconds allowed for the ``ready`` answer to the scenario.

    Attributes
    ----------
    raw_controls : list of ndarray, shape (N, 2)
        The controls as the candidate sent them (before the simulator's clip).
    records : list of tuple of dict
        The free-form decision records of every step (``records``).

    Raises
    ------
    ContainedFault
        From the constructor and from ``step``, with the step and the kind
        of failure; the process is killed first.
    """

    def __init__(self, command: ExternalCommand, scenario: reference.Scenario, *, step_timeout: float = 10.0,
                 init_timeout: float = 120.0) -> None:
        self.n = scenario.n_agents
        self.step_timeout = step_timeout
        self.raw_controls: list[np.ndarray] = []
        self.records: list[tuple[dict[str, Any], ...]] = []
        self._process = _Process(command.argv)
        self._closer = weakref.finalize(self, self._process.close)
        self._process.send({"schema": PROTOCOL, "type": "scenario", "scenario": scenario.to_json()})
        ready = self._receive(init_timeout, None, "ready")
        if ready.get("schema") != PROTOCOL:
            raise self._fault(FaultKind.PROTOCOL, f"the candidate speaks {ready.get('schema')!r}, expected {PROTOCOL!r}",
                              None)

    def step(self, state: reference.State) -> reference.Decision:
        """Send ``state``; the candidate's decision, checked."""
        self._process.send({"type": "step", "step": state.step, "t": state.t, "poses": state.poses.tolist(),
                            "controls": state.controls.tolist()})
        answer = self._receive(self.step_timeout, state.step, "decision")
        if answer.get("step") != state.step:
            raise self._fault(FaultKind.PROTOCOL, f"answered step {answer.get('step')!r} to step {state.step}",
                              state.step)
        try:
            decision = decision_from_json(answer, self.n, state.step)
        except ContainedFault:
            self._stop()
            raise
        raw = answer.get("records")
        self.records.append(tuple(r for r in raw if isinstance(r, dict)) if isinstance(raw, list) else ())
        self.raw_controls.append(decision.controls.copy())
        return decision

    def close(self) -> None:
        """End the candidate: the ``end`` message, then a kill after a grace period."""
        self._closer()

    def _stop(self) -> None:
        """Kill the candidate without the grace of :meth:`close`: after a fault it is out of step."""
        if self._process.proc.poll() is None:
            self._process.kill()
        self.close()

    def _fault(self, kind: FaultKind, message: str, step: int | None) -> ContainedFault:
        """The fault to raise, the candidate stopped first."""
        self._stop()
        return ContainedFault(Fault(kind, message, step))

    def _receive(self, timeout: float, step: int | None, expected: str) -> dict[str, Any]:
        """The next message, of type ``expected`` (blank lines are skipped)."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                line = self._process.inbox.get(timeout=max(deadline - time.monotonic(), 0.0))
            except queue.Empty:
                raise self._fault(FaultKind.TIMEOUT, f"no answer within {timeout:g} s", step) from None
            if line is _EOF:
                how = _ending(self._process.exit_code())
                raise self._fault(FaultKind.CRASHED, f"the candidate {how} before its {expected} answer"
                                  + self._process.stderr_tail(), step)
            if line is _TOO_LONG:
                raise self._fault(FaultKind.PROTOCOL, f"an answer line is longer than {MAX_LINE} bytes", step)
            if line.strip():
                break
        try:
            message = json.loads(line)
        except (UnicodeDecodeError, json.JSONDecodeError):
            text = line.decode("utf-8", "replace").strip()
            raise self._fault(FaultKind.PROTOCOL, f"not a JSON line: {text[:80]!r}" + ("..." if len(text) > 80 else ""),
                              step) from None
        if not isinstance(message, dict):
            raise self._fault(FaultKind.PROTOCOL, f"expected a JSON object, got {type(message).__name__}", step)
        if message.get("type") == "error":
            raise self._fault(FaultKind.RAISED, str(message.get("message", "the candidate reported an error")), step)
        if message.get("type") != expected:
            raise self._fault(FaultKind.PROTOCOL, f"expected a {expected!r} message, got type {message.get('type')!r}",
                              step)
        return message


def _ending(code: int | None) -> str:
    if code is None:
        return "closed its output"
    if code < 0:
        try:
            return f"was killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"was killed by signal {-code}"
    return f"exited with code {code}"


def contain(implementation: ControllerSpec | ExternalCommand, scenario: reference.Scenario, *,
            step_timeout: float) -> ContainedController | ExternalController:
    """The contained form of ``implementation``: a child process either way."""
    if isinstance(implementation, ExternalCommand):
        return ExternalController(implementation, scenario, step_timeout=step_timeout)
    return ContainedController(implementation, scenario, step_timeout=step_timeout)


def command_controller(scenario: reference.Scenario, *, command: list[str] | tuple[str, ...],
                       step_timeout: float = 10.0) -> ExternalController:
    """Plug-in factory of an external candidate, for :class:`ControllerSpec`
    (``falsify search --controller-cmd``): its faults raise, and a campaign
    records them as ``controller.fault``."""
    return ExternalController(ExternalCommand(tuple(command)), scenario, step_timeout=step_timeout)


def command_spec(text: str, *, step_timeout: float = 10.0) -> ControllerSpec:
    """The :class:`ControllerSpec` (plain data) of the external candidate ``text``."""
    command = ExternalCommand.parse(text)
    return ControllerSpec(f"{__name__}:command_controller", None,
                          {"command": list(command.argv), "step_timeout": step_timeout})
