"""``falsify gate``: regression-gate another implementation against the reference.

Targets (docs/gate.md):

``controller``
    a closed-loop implementation (built-in name or ``module:factory``);
``solver``
    a local-QP implementation, plugged into the reference planner and
    auction (the ``hierarchical`` controller);
``command``
    an external candidate in any language, a subprocess speaking
    ``step-protocol/1`` over pipes (:mod:`.external`);
``traces``
    trace directories recorded elsewhere (a ROS node, a C++ port).

Checks, each with its own verdict:

``corpus``
    the shipped regression corpus: a property the reference keeps (recorded
    outcome) but the implementation violates is a regression;
``differential.closed-loop``
    at every state the implementation visits, the reference controller's
    controls at that state (a shadow run) agree within ``tolerance``;
``differential.qp``
    (solver targets) generated local problems: same status, u within
    ``tolerance``, and the implementation's solution passes the certificate;
``properties``
    generated scenarios: a property the reference satisfies on the scenario
    but the implementation violates;
``containment``
    the implementation raised, returned NaN, infinities or wrong shapes,
    exceeded the per-step time limit or died -- with the case and step.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

import properties
import reference
from reference.atomic import write_json_atomic

from ..campaign import draw_example
from ..controllers import ControllerSpec
from ..counterexample import tool_versions
from ..errors import FalsifyError
from ..evaluate import DEFAULT_PROPERTIES
from ..strategies import FAMILIES
from .checks import CheckResult, Finding
from .containment import ContainedController, ContainedFault, ContainedSolver
from .corpus import CORPUS_DIR, CorpusEntry, load_corpus
from .external import ExternalCommand, contain

__all__ = ["GateTarget", "GateOptions", "run_gate"]

SCHEMA = "gate/1"
# Properties a regression is judged on: the paper's guarantees and the
# structural invariants, but not goal reaching or deadlock, whose outcome
# legitimately depends on tie-breaking far from the reference's states.
GATE_PROPERTIES = tuple(p for p in DEFAULT_PROPERTIES if p not in ("goal-reaching", "no-deadlock"))


@dataclass(frozen=True)
class GateTarget:
    """What is gated: ``kind`` is ``controller``, ``solver``, ``command`` or ``traces``."""

    kind: str
    name: str = ""
    traces: tuple[Path, ...] = ()

    def implementation(self, reference_kind: str) -> ControllerSpec | ExternalCommand:
        """The closed-loop implementation under test."""
        if self.kind == "controller":
            return ControllerSpec(self.name)
        if self.kind == "command":
            return ExternalCommand.parse(self.name)
        if self.kind == "solver":
            return ControllerSpec(reference_kind, self.name)
        raise FalsifyError("trace targets have no closed-loop implementation")

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "name": self.name, "traces": [str(t) for t in self.traces]}


@dataclass(frozen=True)
class GateOptions:
    """How much to check and how strictly.

    Attributes
    ----------
    budget : int
        Generated scenarios for ``properties`` (and local problems x 10 for
        ``differential.qp``).
    seed : int
    reference_kind : str
        Reference controller (``hierarchical`` or ``cbfqp``).
    reference_solver : str
        QP solver of the reference (the cvxpy oracle by default).
    tolerance : float
        Largest allowed |v - v_ref|, |omega - omega_ref| (m/s, rad/s).
    step_timeout : float
        Seconds allowed per controller step.
    corpus_dir : Path
    steps : int or None
        Override of the generated scenarios' length (corpus entries keep
        the length their outcomes were recorded for).
    families : tuple of str
    """

    budget: int = 4
    seed: int = 0
    reference_kind: str = "hierarchical"
    reference_solver: str = "cvxpy"
    tolerance: float = 1e-3
    step_timeout: float = 10.0
    corpus_dir: Path = CORPUS_DIR
    steps: int | None = None
    families: tuple[str, ...] = ("open-field", "obstacle-field", "head-on", "doorway")
    property_ids: tuple[str, ...] = GATE_PROPERTIES


class _Shadow:
    """Drives the implementation and, at each state it visits, asks the
    reference what it would do; records the differences."""

    def __init__(self, implementation: ContainedController, shadow: reference.Controller | None) -> None:
        self.implementation = implementation
        self.shadow = shadow
        self.diffs: list[float] = []
        self.first_mismatch: tuple[int, int, list[float], list[float]] | None = None
        self.tolerance = math.inf

    def step(self, state: reference.State) -> reference.Decision:
        decision = self.implementation.step(state)
        if self.shadow is not None:
            ref = np.asarray(self.shadow.step(state).controls, dtype=float)
            gap = np.abs(decision.controls - ref).max(axis=1)
            self.diffs.append(float(gap.max()))
            if self.first_mismatch is None and gap.max() > self.tolerance:
                a = int(np.argmax(gap))
                self.first_mismatch = (state.step, a, decision.controls[a].tolist(), ref[a].tolist())
        return decision


@dataclass
class _Run:
    trace: reference.Trace | None
    fault: Any = None
    raw_controls: np.ndarray | None = None
    diffs: list[float] = field(default_factory=list)
    first_mismatch: Any = None


def _run_contained(spec: ControllerSpec, scenario: reference.Scenario, steps: int | None, options: GateOptions,
                   shadow: reference.Controller | None) -> _Run:
    try:
        contained = contain(spec, scenario, step_timeout=options.step_timeout)
    except ContainedFault as exc:
        return _Run(None, exc.fault)
    driver = _Shadow(contained, shadow)
    driver.tolerance = options.tolerance
    try:
        trace = reference.simulate(scenario, driver, steps=steps, controller_name=spec.kind, solver=spec.solver)
        return _Run(trace, None, np.asarray(contained.raw_controls), driver.diffs, driver.first_mismatch)
    except ContainedFault as exc:
        return _Run(None, exc.fault, None, driver.diffs, driver.first_mismatch)
    finally:
        contained.close()


def _verdicts(trace: reference.Trace, ids: Sequence[str]) -> dict[str, properties.Verdict]:
    return {v.property_id: v for v in properties.check_trace(trace, ids=list(ids))}


def _raw_bounds_finding(run: _Run, scenario: reference.Scenario, case: str, check: str) -> Finding | None:
    """The simulator clips controls; the gate also judges what was asked for."""
    if run.raw_controls is None or not len(run.raw_controls):
        return None
    p = scenario.params
    excess = np.maximum(np.abs(run.raw_controls[..., 0]) - p.v_max, np.abs(run.raw_controls[..., 1]) - p.omega_max)
    k, a = np.unravel_index(np.argmax(excess), excess.shape)
    if excess[k, a] <= 1e-9:
        return None
    return Finding(check, "input-bounds", case, f"agent {a} asked for (v, omega) = {run.raw_controls[k, a].tolist()} "
                   f"beyond the bounds ({p.v_max}, {p.omega_max})", int(k))


def _compare(impl: dict[str, properties.Verdict], ref_verdict: Callable[[str], str | None], check: str, case: str,
             ids: Sequence[str]) -> tuple[list[Finding], list[Finding]]:
    findings, known = [], []
    for pid in ids:
        v = impl.get(pid)
        if v is None or v.status is not properties.Status.VIOLATED:
            continue
        witness = v.witness.step if v.witness is not None else None
        finding = Finding(check, pid, case, f"{v.message} (margin {v.margin:.4g} {v.units})", witness,
                          {"margin": v.margin})
        (known if ref_verdict(pid) == "violated" else findings).append(finding)
    return findings, known


def _fault_finding(fault, case: str) -> Finding:
    return Finding("containment", fault.kind.value, case, fault.message, fault.step, {"agent": fault.agent})


def run_gate(target: GateTarget, out: str | Path, options: GateOptions = GateOptions(),
             progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run every check that applies to ``target``; write ``out/summary.json``.

    Returns the summary (``passed`` is False when any check failed).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    say = progress or (lambda message: None)
    checks: list[CheckResult] = []
    faults: list[Finding] = []
    cases_run: list[str] = []
    if target.kind == "traces":
        checks.extend(_gate_traces(target, options, say))
    else:
        impl = target.implementation(options.reference_kind)
        if target.kind == "solver":
            checks.append(_differential_qp(target.name, options, faults, say))
        corpus, differential = _corpus_and_differential(impl, options, faults, cases_run, say)
        checks.extend([corpus, differential, _generated_properties(impl, options, faults, cases_run, say)])
    checks.append(CheckResult("containment", tuple(cases_run), tuple(faults)))
    summary = {
        "schema": SCHEMA,
        "kind": "gate",
        "target": target.to_json(),
        "options": {"budget": options.budget, "seed": options.seed, "reference_kind": options.reference_kind,
                    "reference_solver": options.reference_solver, "tolerance": options.tolerance,
                    "step_timeout": options.step_timeout, "steps": options.steps, "families": list(options.families)},
        "checks": [c.to_json() for c in checks],
        "passed": all(c.passed for c in checks),
        "elapsed_s": time.perf_counter() - began,
        "versions": tool_versions(),
    }
    write_json_atomic(out / "summary.json", summary)
    return summary


def _corpus_and_differential(impl: ControllerSpec, options: GateOptions, faults: list[Finding], cases_run: list[str],
                             say) -> tuple[CheckResult, CheckResult]:
    version, entries = load_corpus(options.corpus_dir)
    ref_spec = ControllerSpec(options.reference_kind, options.reference_solver)
    findings, known, mismatches, cases = [], [], [], []
    widest = 0.0
    for entry in entries:
        case = f"corpus/{entry.id}"
        say(case)
        cases.append(case)
        cases_run.append(case)
        # corpus entries keep their own length: the recorded outcomes are for it
        run = _run_contained(impl, entry.scenario, entry.steps, options, ref_spec.build(entry.scenario))
        if run.fault is not None:
            faults.append(_fault_finding(run.fault, case))
        if run.first_mismatch is not None:
            k, a, got, want = run.first_mismatch
            mismatches.append(Finding("differential.closed-loop", "control-mismatch", case,
                                      f"agent {a}: implementation {np.round(got, 6).tolist()} vs reference "
                                      f"{np.round(want, 6).tolist()} (tolerance {options.tolerance:g})", k,
                                      {"max_difference": max(run.diffs)}))
        widest = max([widest, *run.diffs])
        if run.trace is None:
            continue
        bound = _raw_bounds_finding(run, entry.scenario, case, "corpus")
        if bound is not None:
            findings.append(bound)
        f, k = _compare(_verdicts(run.trace, options.property_ids),
                        lambda pid, e=entry: e.reference_verdict(options.reference_kind, pid), "corpus", case,
                        options.property_ids)
        findings += f
        known += k
    corpus = CheckResult("corpus", tuple(cases), tuple(findings), tuple(known), f"corpus version {version}")
    differential = CheckResult("differential.closed-loop", tuple(cases), tuple(mismatches), (),
                               f"largest control difference {widest:.3g} (tolerance {options.tolerance:g})")
    return corpus, differential


def _generated_properties(impl: ControllerSpec, options: GateOptions, faults: list[Finding], cases_run: list[str],
                          say) -> CheckResult:
    ref_spec = ControllerSpec(options.reference_kind, options.reference_solver)
    seeds = np.random.SeedSequence(options.seed).generate_state(max(options.budget, 1), dtype=np.uint32)
    kwargs = {} if options.steps is None else {"max_steps": options.steps}
    findings, known, cases = [], [], []
    for k in range(options.budget):
        family = options.families[k % len(options.families)]
        scenario = draw_example(FAMILIES[family](**kwargs), int(seeds[k]))
        case = f"generated/{family}/{k}"
        say(case)
        cases.append(case)
        cases_run.append(case)
        run = _run_contained(impl, scenario, None, options, None)
        if run.fault is not None:
            faults.append(_fault_finding(run.fault, case))
            continue
        assert run.trace is not None
        bound = _raw_bounds_finding(run, scenario, case, "properties")
        if bound is not None:
            findings.append(bound)
        ref_trace = reference.simulate(scenario, ref_spec.build(scenario))
        ref = _verdicts(ref_trace, options.property_ids)
        f, kn = _compare(_verdicts(run.trace, options.property_ids),
                         lambda pid: ref[pid].status.value if pid in ref else None, "properties", case,
                         options.property_ids)
        findings += f
        known += kn
    return CheckResult("properties", tuple(cases), tuple(findings), tuple(known))


def _differential_qp(solver: str, options: GateOptions, faults: list[Finding], say) -> CheckResult:
    from hypothesis import HealthCheck, Phase, given, seed, settings

    from reference.qp.certificate import certify

    from ..qp_strategies import local_qp_problems

    say("differential.qp")
    if options.budget < 1:
        return CheckResult("differential.qp", (), (), (), "not run: --budget 0")
    reference_solver = reference.make_solver(options.reference_solver)
    try:
        contained = ContainedSolver(solver, timeout=options.step_timeout)
    except ContainedFault as exc:
        faults.append(_fault_finding(exc.fault, "differential.qp"))
        return CheckResult("differential.qp", (), (), (), "the solver could not be started")
    findings: list[Finding] = []
    count = [0]
    arbitrated = [0]
    arbiter = reference.make_solver("daqp")

    @settings(max_examples=10 * options.budget, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @seed(options.seed)
    @given(local_qp_problems())
    def probe(problem) -> None:
        count[0] += 1
        case = f"qp/{count[0]}"
        if len(findings) >= 10:
            return
        try:
            got = contained.solve(problem)
        except ContainedFault as exc:
            faults.append(_fault_finding(exc.fault, case))
            return
        want = reference_solver.solve(problem)
        if got.status.ok != want.status.ok or (want.status.ok and np.abs(got.u - want.u).max() > options.tolerance):
            # the reference itself can be inexact near a barrier: the exact
            # arbiter decides who is wrong before anything is reported
            exact = arbiter.solve(problem)
            agrees = exact.status.ok == got.status.ok and (
                not got.status.ok or float(np.abs(got.u - exact.u).max()) <= options.tolerance)
            if agrees:
                arbitrated[0] += 1
                return
        if got.status.ok != want.status.ok:
            findings.append(Finding("differential.qp", "status-mismatch", case,
                                    f"status {got.status.value} vs reference {want.status.value}", None,
                                    {"problem": problem.to_json()}))
            return
        if not want.status.ok:
            return  # neither is solved: both agents fall back (A13)
        gap = float(np.abs(got.u - want.u).max())
        if gap > options.tolerance:
            findings.append(Finding("differential.qp", "u-mismatch", case,
                                    f"u {got.u.tolist()} vs reference {want.u.tolist()} (|du| {gap:.3g})", None,
                                    {"problem": problem.to_json()}))
            return
        if got.z is not None:
            cert = certify(problem, got)
            if not cert.ok:
                findings.append(Finding("differential.qp", "certificate", case,
                                        f"solution fails the certificate check ({cert})", None,
                                        {"problem": problem.to_json()}))

    try:
        probe()
    finally:
        contained.close()
    return CheckResult("differential.qp", tuple(f"qp/{i + 1}" for i in range(count[0])), tuple(findings), (),
                       f"{arbitrated[0]} disagreements with the reference settled by the exact arbiter in the "
                       "implementation's favour")


def _gate_traces(target: GateTarget, options: GateOptions, say) -> list[CheckResult]:
    findings, known, mismatches, cases = [], [], [], []
    widest = 0.0
    for directory in target.traces:
        case = f"traces/{Path(directory).name}"
        say(case)
        cases.append(case)
        trace = reference.read_trace(directory)  # bad input: TraceError, exit 2
        scenario = trace.scenario
        ref_spec = ControllerSpec(options.reference_kind, options.reference_solver)
        shadow = ref_spec.build(scenario)
        for k in range(trace.n_steps):
            state = reference.State(k, float(trace.t[k]), trace.poses[k],
                                    trace.controls[k - 1] if k else np.zeros((scenario.n_agents, 2)))
            ref = np.asarray(shadow.step(state).controls)
            want = reference.clip_controls(ref, scenario.params.v_max, scenario.params.omega_max)
            gap = np.abs(trace.controls[k] - want).max(axis=1)
            widest = max(widest, float(gap.max()))
            if gap.max() > options.tolerance:
                a = int(np.argmax(gap))
                mismatches.append(Finding("differential.closed-loop", "control-mismatch", case,
                                          f"agent {a}: recorded {trace.controls[k, a].tolist()} vs reference "
                                          f"{want[a].tolist()}", k))
                break
        ref_trace = reference.simulate(scenario, ref_spec.build(scenario), steps=trace.n_steps, stop_at_goal=False)
        ref = _verdicts(ref_trace, options.property_ids)
        f, kn = _compare(_verdicts(trace, options.property_ids),
                         lambda pid: ref[pid].status.value if pid in ref else None, "properties", case,
                         options.property_ids)
        findings += f
        known += kn
    return [CheckResult("properties", tuple(cases), tuple(findings), tuple(known)),
            CheckResult("differential.closed-loop", tuple(cases), tuple(mismatches), (),
                        f"largest control difference {widest:.3g} (tolerance {options.tolerance:g})")]
