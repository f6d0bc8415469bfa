"""Fault containment: the implementation under test runs in its own process.

The parent talks to it over a pipe with JSON messages (nothing the child
sends is unpickled), enforces a time limit on every call, and turns every
way a plug-in can fail -- raising, returning NaN, infinities or wrong shapes,
hanging, dying -- into a :class:`Fault` with the step where it happened.
The child is killed after a timeout, so the gate is never taken down by the
code it tests.
"""

from __future__ import annotations

import enum
import json
import math
import traceback
from dataclasses import dataclass
from multiprocessing import get_context
from multiprocessing.connection import Connection
from typing import Any, Callable, Mapping

import numpy as np

import reference
from reference.events import event_json
from reference.qp import LocalProblem, LocalSolution, SolveStatus

from ..controllers import ControllerSpec

__all__ = ["FaultKind", "Fault", "ContainedFault", "ContainedController", "ContainedSolver", "decision_from_json"]


class FaultKind(enum.Enum):
    """How an implementation failed; ``protocol``: an external candidate's
    answer is not a message of its protocol (not JSON, wrong type or step)."""

    RAISED = "raised"
    NOT_FINITE = "not_finite"
    BAD_SHAPE = "bad_shape"
    TIMEOUT = "timeout"
    CRASHED = "crashed"
    PROTOCOL = "protocol"


@dataclass(frozen=True)
class Fault:
    """How and where the implementation failed."""

    kind: FaultKind
    message: str
    step: int | None = None
    agent: int | None = None

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind.value, "message": self.message, "step": self.step, "agent": self.agent}


class ContainedFault(Exception):
    """Raised in the parent when the contained implementation faults."""

    def __init__(self, fault: Fault) -> None:
        super().__init__(f"{fault.kind.value} at step {fault.step}: {fault.message}")
        self.fault = fault


def _jsonable(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else {"nonfinite": repr(x)}
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, Mapping):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, enum.Enum):
        return x.value
    return x


def _decode_number(x: Any) -> Any:
    """Undo ``_jsonable``'s encoding of NaN and infinities, recursively."""
    if isinstance(x, dict):
        if set(x) == {"nonfinite"}:
            return float(x["nonfinite"])
        return {k: _decode_number(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_decode_number(v) for v in x]
    return x


def _field(d: Mapping[str, Any], name: str, dtype: type, step: int) -> np.ndarray:
    try:
        return np.asarray(d[name], dtype=dtype)
    except (TypeError, ValueError, OverflowError):
        raise ContainedFault(Fault(FaultKind.BAD_SHAPE, f"{name} is not a numeric array", step)) from None


def decision_from_json(d: Mapping[str, Any], n: int, step: int) -> reference.Decision:
    """Check a decision in its JSON form and build it.

    Parameters
    ----------
    d : mapping
        ``controls`` (N x 2, m/s and rad/s) and the optional ``goals``
        (N x 2, m), ``maintained_edges`` (E x 2), ``leaders`` (N),
        ``qp_status`` (N strings), ``qp`` (QP records), ``events``,
        ``decisions`` (decision records, ``reference.decisions``) and
        ``columns`` (name -> N numbers).
    n : int
        The number of agents N.
    step : int
        The step, for the fault's location.

    Raises
    ------
    ContainedFault
        ``bad_shape`` for missing, non-numeric or wrongly shaped arrays,
        ``not_finite`` for NaN or infinite controls.
    """
    if "controls" not in d:
        raise ContainedFault(Fault(FaultKind.BAD_SHAPE, "the decision has no controls", step))
    controls = _field(d, "controls", float, step)
    if controls.shape != (n, 2):
        raise ContainedFault(Fault(FaultKind.BAD_SHAPE, f"controls have shape {controls.shape}, expected ({n}, 2)", step))
    bad = np.flatnonzero(~np.isfinite(controls).all(axis=1))
    if bad.size:
        raise ContainedFault(Fault(FaultKind.NOT_FINITE, f"control {controls[bad[0]].tolist()} is not finite", step,
                                   int(bad[0])))
    goals = None
    if d.get("goals") is not None:
        goals = _field(d, "goals", float, step)
        if goals.shape != (n, 2) or not np.isfinite(goals).all():
            raise ContainedFault(Fault(FaultKind.BAD_SHAPE, f"goals have shape {goals.shape} or are not finite", step))
    edges = None
    if d.get("maintained_edges") is not None:
        edges = _field(d, "maintained_edges", int, step)
        if edges.size % 2:
            raise ContainedFault(Fault(FaultKind.BAD_SHAPE, f"maintained_edges have shape {edges.shape}, expected (E, 2)",
                                       step))
        edges = edges.reshape(-1, 2)
    leaders = _field(d, "leaders", int, step) if d.get("leaders") is not None else None
    status = tuple(str(s) for s in d["qp_status"]) if isinstance(d.get("qp_status"), list) else None
    records = tuple(r for r in d["qp"] if isinstance(r, dict)) if isinstance(d.get("qp"), list) else None
    events = tuple(e for e in d["events"] if isinstance(e, dict)) if isinstance(d.get("events"), list) else ()
    decisions = (tuple(r for r in d["decisions"] if isinstance(r, dict)) if isinstance(d.get("decisions"), list)
                 else ())
    columns = {}
    for name, values in (d["columns"] if isinstance(d.get("columns"), dict) else {}).items():
        values = _field({name: values}, str(name), float, step)
        if values.shape == (n,):
            columns[str(name)] = values
    return reference.Decision(controls=controls, goals=goals, maintained_edges=edges, leaders=leaders,
                              qp_status=status, qp=records, events=events, columns=columns, decisions=decisions)


def _send(conn: Connection, message: Mapping[str, Any]) -> None:
    conn.send_bytes(json.dumps(_jsonable(message)).encode())


def _error_text(exc: BaseException) -> str:
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (in {frames[-1].name}, {frames[-1].filename.rsplit('/', 1)[-1]}:{frames[-1].lineno})" if frames else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _serve(conn: Connection, build: Callable[[dict], Any], answer: Callable[[Any, dict], dict]) -> None:
    """The child's loop: ``init`` builds the implementation, every other
    message is answered by ``answer``; anything the plug-in raises is sent
    back as an error, never allowed to kill the loop silently."""
    implementation = None
    while True:
        try:
            message = json.loads(conn.recv_bytes())
        except EOFError:
            return
        try:
            if message["op"] == "init":
                implementation = build(message)
                _send(conn, {"ok": True})
            else:
                _send(conn, {"ok": True, **answer(implementation, message)})
        except BaseException as exc:  # noqa: BLE001 - the plug-in may raise anything; report it
            _send(conn, {"ok": False, "error": _error_text(exc)})


def _warmed(implementation: Any) -> Any:
    """``implementation`` after its QP solver (itself, or a controller's ``solver``) compiled what it
    compiles on first use (``warm()``, as the OSQP build's kernel): at init, under the init timeout,
    so that a cold compile cache is not taken for a step that hangs."""
    solver = getattr(implementation, "solver", implementation)
    warm = getattr(solver, "warm", None)
    if callable(warm):
        warm()
    return implementation


def _build_controller(message: dict) -> Any:
    scenario = reference.scenario_from_json(message["scenario"])
    return _warmed(ControllerSpec.from_json(message["controller"]).build(scenario))


def _controller_step(controller: Any, message: dict) -> dict:
    state = reference.State(step=message["step"], t=message["t"], poses=np.asarray(message["poses"], float),
                            controls=np.asarray(message["controls"], float))
    d = controller.step(state)
    out: dict[str, Any] = {"controls": np.asarray(d.controls, dtype=float)}
    for name in ("goals", "maintained_edges", "leaders"):
        value = getattr(d, name, None)
        if value is not None:
            out[name] = np.asarray(value)
    if getattr(d, "qp_status", None) is not None:
        out["qp_status"] = [str(s) for s in d.qp_status]
    if getattr(d, "qp", None) is not None:
        out["qp"] = [dict(r) for r in d.qp]
    out["events"] = [event_json(e) for e in getattr(d, "events", ())]
    out["decisions"] = [r.to_json() if hasattr(r, "to_json") else dict(r) for r in getattr(d, "decisions", ())]
    out["columns"] = {str(k): np.asarray(v, dtype=float) for k, v in dict(getattr(d, "columns", {})).items()}
    return {"decision": out}


def _build_solver(message: dict) -> Any:
    from ..controllers import load_factory

    name = message["solver"]
    return _warmed(load_factory(name)() if ":" in name else reference.make_solver(name))


def _solver_solve(solver: Any, message: dict) -> dict:
    s = solver.solve(LocalProblem.from_json(message["problem"]))
    return {"solution": {"u": np.asarray(s.u, float), "status": s.status.value, "objective": float(s.objective),
                         "z": None if s.z is None else np.asarray(s.z, float)}}


def _serve_controller(conn: Connection) -> None:  # runs in the child
    _serve(conn, _build_controller, _controller_step)


def _serve_solver(conn: Connection) -> None:  # runs in the child
    _serve(conn, _build_solver, _solver_solve)


class _Child:
    """A spawned worker process and the parent's end of its pipe."""

    def __init__(self, target, init: Mapping[str, Any], timeout: float) -> None:
        ctx = get_context("spawn")
        self.conn, child_conn = ctx.Pipe()
        self.process = ctx.Process(target=target, args=(child_conn,), daemon=True)
        self.process.start()
        child_conn.close()
        self.call(init, timeout=timeout, step=None)

    def call(self, message: Mapping[str, Any], *, timeout: float, step: int | None) -> dict[str, Any]:
        try:
            _send(self.conn, message)
            if not self.conn.poll(timeout):
                self.close()
                raise ContainedFault(Fault(FaultKind.TIMEOUT, f"no answer within {timeout:g} s", step))
            reply = json.loads(self.conn.recv_bytes())
        except (EOFError, BrokenPipeError, ConnectionResetError, OSError):
            code = self.process.exitcode
            self.close()
            raise ContainedFault(Fault(FaultKind.CRASHED, f"the process died (exit code {code})", step)) from None
        if not reply.get("ok"):
            raise ContainedFault(Fault(FaultKind.RAISED, reply.get("error", "unknown error"), step))
        return reply

    def close(self) -> None:
        if self.process.is_alive():
            self.process.kill()
        self.process.join(timeout=5)
        self.conn.close()


class ContainedController:
    """A controller (plug-in or built-in, docs/gate.md) running in a child process.

    Its ``step`` checks the decision (finite controls of shape (N, 2), goals
    of shape (N, 2)) and raises :class:`ContainedFault` on any failure.

    Parameters
    ----------
    spec : ControllerSpec
    scenario : reference.Scenario
    step_timeout : float
        Seconds allowed per ``step`` call.
    init_timeout : float
        Seconds allowed for importing and building the controller.
    """

    def __init__(self, spec: ControllerSpec, scenario: reference.Scenario, *, step_timeout: float = 10.0,
                 init_timeout: float = 120.0) -> None:
        self.n = scenario.n_agents
        self.step_timeout = step_timeout
        self.raw_controls: list[np.ndarray] = []
        self._child = _Child(_serve_controller, {"op": "init", "scenario": scenario.to_json(),
                                                 "controller": spec.to_json()}, init_timeout)

    def step(self, state: reference.State) -> reference.Decision:
        reply = self._child.call({"op": "step", "step": state.step, "t": state.t, "poses": state.poses,
                                  "controls": state.controls}, timeout=self.step_timeout, step=state.step)
        decision = decision_from_json(_decode_number(reply["decision"]), self.n, state.step)
        self.raw_controls.append(decision.controls.copy())
        return decision

    def close(self) -> None:
        self._child.close()


class ContainedSolver:
    """A local-QP solver (QP plug-in, docs/gate.md) running in a child process."""

    def __init__(self, name: str, *, timeout: float = 10.0, init_timeout: float = 120.0) -> None:
        self.timeout = timeout
        self._child = _Child(_serve_solver, {"op": "init", "solver": name}, init_timeout)

    def solve(self, problem: LocalProblem) -> LocalSolution:
        reply = self._child.call({"op": "solve", "problem": problem.to_json()}, timeout=self.timeout, step=None)
        s = {k: _decode_number(v) for k, v in reply["solution"].items()}
        try:
            status = SolveStatus(s["status"])
        except ValueError:
            raise ContainedFault(Fault(FaultKind.BAD_SHAPE, f"unknown status {s['status']!r}", None, problem.agent)) from None
        u = np.asarray(s["u"], dtype=float)
        if u.shape != (2,):
            raise ContainedFault(Fault(FaultKind.BAD_SHAPE, f"u has shape {u.shape}, expected (2,)", None, problem.agent))
        if status.ok and not np.isfinite(u).all():
            raise ContainedFault(Fault(FaultKind.NOT_FINITE, f"u = {u.tolist()} with status optimal", None, problem.agent))
        z = None if s.get("z") is None else np.asarray(s["z"], dtype=float)
        return LocalSolution(u=u, status=status, objective=float(s["objective"]), z=z)

    def close(self) -> None:
        self._child.close()
