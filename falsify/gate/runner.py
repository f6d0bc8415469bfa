"""``falsify gate``: regression-gate another implementation against the reference.

Targets (``docs/gate.md``):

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
    outcome) but the implementation violates is a regression, unless the
    implementation's trajectory conforms (then it is the specification's);
``conformance``
    the deciding differential check: along the implementation's trajectory
    the reference, fed its states and kept in step with its discrete state,
    makes the same decision at every step up to near-ties
    (``falsify.conformance``); the first step that does not conform is a
    finding;
``differential.closed-loop``
    information only: where the implementation's closed loop and the
    reference's own closed loop part ways on the generated scenarios;
``differential.qp``
    (solver targets) random local problems and the closed-loop states met
    along the gated trajectories: same status, u within ``tolerance``, and
    the implementation's solution passes the certificate;
``properties``
    generated scenarios: a property the reference satisfies on the scenario
    but the implementation violates on a trajectory that does not conform;
``containment``
    the implementation raised, returned NaN, infinities or wrong shapes,
    exceeded the per-step time limit or died -- with the case and step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

import properties
import reference
from reference.atomic import write_json_atomic
from reference.qp import LocalProblem
from reference import schemas

from ..conformance import ConformanceOptions, ConformanceReport, ConformanceStatus, check_conformance
from ..controllers import ControllerSpec
from ..errors import FalsifyError
from ..evaluate import DEFAULT_PROPERTIES
from ..search.campaign import draw_example
from ..search.counterexample import tool_versions
from ..search.strategies import FAMILIES
from .checks import CheckResult, Finding
from .containment import ContainedFault, ContainedSolver
from .corpus import CORPUS_DIR, load_corpus
from .external import ExternalCommand, contain
from .qp_check import diagnose_rows, differential_qp, sample_problems
from .regressions import bounds_finding, compare_verdicts, conformance_finding

__all__ = ["GATE_PROPERTIES", "GateTarget", "GateOptions", "run_gate", "generated_scenarios"]

SCHEMA = schemas.GATE
# Properties a regression is judged on: the paper's guarantees and the
# structural invariants, but not goal reaching or deadlock, whose outcome
# legitimately depends on tie-breaking far from the reference's states.
GATE_PROPERTIES = tuple(p for p in DEFAULT_PROPERTIES if p not in ("goal-reaching", "no-deadlock"))
# closed-loop QP instances handed to differential.qp per unit of budget
_STATES_PER_BUDGET = 10


@dataclass(frozen=True)
class GateTarget:
    """What is gated: ``kind`` is ``controller``, ``solver``, ``command`` or ``traces``."""

    kind: str
    name: str = ""
    traces: tuple[Path, ...] = ()

    def implementation(self, reference_kind: str,
                       readings: Mapping[str, Any] | None = None) -> ControllerSpec | ExternalCommand:
        """The closed-loop implementation under test (a solver runs in the
        reference controller, under the reference's ``readings``)."""
        if self.kind == "controller":
            return ControllerSpec(self.name)
        if self.kind == "command":
            return ExternalCommand.parse(self.name)
        if self.kind == "solver":
            return ControllerSpec(reference_kind, self.name, readings=readings or {})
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
    reference_readings : mapping
        Readings of the paper the reference runs under (``reference.readings``;
        empty: the default set, for which the corpus outcomes are recorded).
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
    reference_readings: Mapping[str, Any] = field(default_factory=dict)


@dataclass
class _Run:
    trace: reference.Trace | None
    fault: Any = None
    raw_controls: np.ndarray | None = None


def _run_contained(spec: ControllerSpec, scenario: reference.Scenario, steps: int | None,
                   options: GateOptions) -> _Run:
    try:
        contained = contain(spec, scenario, step_timeout=options.step_timeout)
    except ContainedFault as exc:
        return _Run(None, exc.fault)
    try:
        trace = reference.simulate(scenario, contained, steps=steps, controller_name=spec.kind, solver=spec.solver)
        return _Run(trace, None, np.asarray(contained.raw_controls))
    except ContainedFault as exc:
        return _Run(None, exc.fault)
    finally:
        contained.close()


def _verdicts(trace: reference.Trace, ids: Sequence[str]) -> dict[str, properties.Verdict]:
    return {v.property_id: v for v in properties.check_trace(trace, ids=list(ids))}


def _fault_finding(fault, case: str) -> Finding:
    return Finding("containment", fault.kind.value, case, fault.message, fault.step, {"agent": fault.agent})


@dataclass
class _Ledger:
    """What the checks of one gate run collect across cases."""

    options: GateOptions
    say: Callable[[str], None]
    solver: str | None = None  # the gated QP solver, for row diagnoses
    faults: list[Finding] = field(default_factory=list)
    cases_run: list[str] = field(default_factory=list)
    conformance_cases: list[str] = field(default_factory=list)
    nonconforming: list[Finding] = field(default_factory=list)
    inconclusive: list[Finding] = field(default_factory=list)
    conforming: list[tuple[str, str]] = field(default_factory=list)
    problems: list[Any] = field(default_factory=list)
    first_steps: list[int] = field(default_factory=list)

    @property
    def reference(self) -> ControllerSpec:
        return ControllerSpec(self.options.reference_kind, self.options.reference_solver,
                              readings=self.options.reference_readings)

    def conform(self, case: str, trace: reference.Trace) -> ConformanceReport:
        """Check ``trace`` step by step against the reference; record the verdict."""
        self.conformance_cases.append(case)

        def keep(step: int, decision: reference.Decision) -> None:
            if decision.problems is not None:
                self.problems.extend(p for p in decision.problems if p is not None)

        report = check_conformance(trace, self.reference, ConformanceOptions(tolerance=self.options.tolerance),
                                   on_step=keep if self.solver else None)
        if report.status is ConformanceStatus.NONCONFORMING:
            rows = self._rows(report)
            self.nonconforming.append(conformance_finding(report, case, rows))
            self.first_steps.append(report.first.step)
        elif report.status is ConformanceStatus.INCONCLUSIVE:
            self.inconclusive.append(Finding("conformance", "inconclusive", case, report.describe(),
                                             None if report.first is None else report.first.step))
        else:
            self.conforming.append((case, report.describe()))
        return report

    def _rows(self, report: ConformanceReport) -> list[str]:
        """For a gated QP solver: the rows of the reference's QP instance at the
        non-conforming step in which the solver's answer differs from the exact one."""
        problem_json = report.first.problem if report.first is not None else None
        if self.solver is None or problem_json is None:
            return []
        problem = LocalProblem.from_json(problem_json)
        try:
            contained = ContainedSolver(self.solver, timeout=self.options.step_timeout)
        except ContainedFault:
            return []
        try:
            got = contained.solve(problem)
        except ContainedFault:
            return []
        finally:
            contained.close()
        exact = reference.make_solver("daqp").solve(problem)
        return diagnose_rows(problem, got.z, exact.z)

    def conformance_check(self) -> CheckResult:
        note = f"{len(self.conforming)} of {len(self.conformance_cases)} trajectories conform"
        if self.inconclusive:
            note += f", {len(self.inconclusive)} inconclusive (listed as known)"
        if len(self.first_steps) >= 2 and all(k == 0 for k in self.first_steps):
            note += (f"; every non-conforming case departs at step 0: does the implementation implement the "
                     f"reference controller '{self.options.reference_kind}'? (set it with --reference)")
        return CheckResult("conformance", tuple(self.conformance_cases), tuple(self.nonconforming),
                           tuple(self.inconclusive), note, tuple(self.conforming))


def run_gate(target: GateTarget, out: str | Path, options: GateOptions = GateOptions(),
             progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run every check that applies to ``target``; write ``out/summary.json``.

    Returns the summary (``passed`` is False when any check failed).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    began = time.perf_counter()
    ledger = _Ledger(options, progress or (lambda message: None), target.name if target.kind == "solver" else None)
    checks: list[CheckResult] = []
    if target.kind == "traces":
        checks.extend(_gate_traces(target, ledger))
        checks.append(ledger.conformance_check())
    else:
        impl = target.implementation(options.reference_kind, options.reference_readings)
        corpus = _gate_corpus(impl, ledger)
        generated, closed_loop = _gate_generated(impl, ledger)
        checks.extend([corpus, ledger.conformance_check(), closed_loop, generated])
        if target.kind == "solver":
            states = sample_problems(ledger.problems, _STATES_PER_BUDGET * options.budget, options.seed)
            checks.insert(0, differential_qp(target.name, states, budget=options.budget, seed=options.seed,
                                             reference_solver=options.reference_solver, tolerance=options.tolerance,
                                             timeout=options.step_timeout, faults=ledger.faults,
                                             fault_finding=_fault_finding, say=ledger.say))
    checks.append(CheckResult("containment", tuple(ledger.cases_run), tuple(ledger.faults)))
    summary = {
        "schema": SCHEMA,
        "kind": "gate",
        "target": target.to_json(),
        "options": {"budget": options.budget, "seed": options.seed, "reference_kind": options.reference_kind,
                    "reference_solver": options.reference_solver, "tolerance": options.tolerance,
                    "step_timeout": options.step_timeout, "steps": options.steps, "families": list(options.families),
                    "reference_readings": dict(options.reference_readings)},
        "checks": [c.to_json() for c in checks],
        "passed": all(c.passed for c in checks),
        "elapsed_s": time.perf_counter() - began,
        "versions": tool_versions(),
    }
    write_json_atomic(out / "summary.json", summary)
    return summary


@dataclass
class _CaseResult:
    trace: reference.Trace | None = None
    reference_trace: reference.Trace | None = None
    findings: list[Finding] = field(default_factory=list)
    known: list[Finding] = field(default_factory=list)


def _gate_case(impl: ControllerSpec, scenario: reference.Scenario, steps: int | None, case: str, check: str,
               ledger: _Ledger, ref_verdict: Callable[[str], str | None] | None) -> _CaseResult:
    """Run one case contained, check its conformance, and judge its property
    violations; ``ref_verdict`` None: the reference's closed loop is run for them."""
    options = ledger.options
    ledger.say(case)
    ledger.cases_run.append(case)
    run = _run_contained(impl, scenario, steps, options)
    if run.fault is not None:
        ledger.faults.append(_fault_finding(run.fault, case))
    if run.trace is None:
        return _CaseResult()
    result = _CaseResult(run.trace)
    report = ledger.conform(case, run.trace)
    result.findings = [f for f in [bounds_finding(run.raw_controls, scenario, case, check)] if f is not None]
    if ref_verdict is None:
        result.reference_trace = reference.simulate(scenario, ledger.reference.build(scenario),
                                                    steps=run.trace.n_steps, stop_at_goal=False)
        ref = _verdicts(result.reference_trace, options.property_ids)
        ref_verdict = lambda pid: ref[pid].status.value if pid in ref else None  # noqa: E731
    f, result.known = compare_verdicts(_verdicts(run.trace, options.property_ids), ref_verdict, check, case,
                                       options.property_ids, report)
    result.findings += f
    return result


def _gate_corpus(impl: ControllerSpec, ledger: _Ledger) -> CheckResult:
    options = ledger.options
    version, entries = load_corpus(options.corpus_dir)
    findings, known, cases = [], [], []
    for entry in entries:
        case = f"corpus/{entry.id}"
        cases.append(case)
        # corpus entries keep their own length: the recorded outcomes are for it
        recorded = None if options.reference_readings else (  # outcomes are recorded under the default set
            lambda pid, e=entry: e.reference_verdict(options.reference_kind, pid))
        result = _gate_case(impl, entry.scenario, entry.steps, case, "corpus", ledger, recorded)
        findings += result.findings
        known += result.known
    return CheckResult("corpus", tuple(cases), tuple(findings), tuple(known), f"corpus version {version}")


def _departure(trace: reference.Trace, ref_trace: reference.Trace, tol: float = 1e-6) -> int | None:
    """First sample at which the two closed loops' positions differ by more than ``tol`` m."""
    k = min(len(trace.poses), len(ref_trace.poses))
    gap = np.abs(trace.poses[:k, :, :2] - ref_trace.poses[:k, :, :2]).max(axis=(1, 2))
    over = np.flatnonzero(gap > tol)
    return int(over[0]) if over.size else None


def generated_scenarios(options: GateOptions) -> list[tuple[str, reference.Scenario]]:
    """The gate's generated cases: ``options.budget`` scenarios dealt over
    ``options.families`` in turn, each drawn with its own seed of
    ``options.seed`` (so that every case and every gate seed is another scenario)."""
    seeds = np.random.SeedSequence(options.seed).generate_state(max(options.budget, 1), dtype=np.uint32)
    kwargs = {} if options.steps is None else {"max_steps": options.steps}
    out = []
    for k in range(options.budget):
        family = options.families[k % len(options.families)]
        out.append((f"generated/{family}/{k}", draw_example(FAMILIES[family](**kwargs), int(seeds[k]))))
    return out


def _gate_generated(impl: ControllerSpec, ledger: _Ledger) -> tuple[CheckResult, CheckResult]:
    findings, known, cases, apart = [], [], [], []
    for case, scenario in generated_scenarios(ledger.options):
        cases.append(case)
        result = _gate_case(impl, scenario, None, case, "properties", ledger, None)
        findings += result.findings
        known += result.known
        if result.trace is not None and result.reference_trace is not None:
            step = _departure(result.trace, result.reference_trace)
            apart.append((case, "same trajectory as the reference's own closed loop (to 1e-6 m)" if step is None
                          else f"parts from the reference's own closed loop at step {step}"))
    same = sum(1 for _, text in apart if text.startswith("same"))
    closed_loop = CheckResult("differential.closed-loop", tuple(c for c, _ in apart), (), (),
                              f"information only: {same} of {len(apart)} generated cases follow the reference's own "
                              "closed loop; conformance decides", tuple(apart))
    return CheckResult("properties", tuple(cases), tuple(findings), tuple(known)), closed_loop


def _gate_traces(target: GateTarget, ledger: _Ledger) -> list[CheckResult]:
    options = ledger.options
    findings, known, cases = [], [], []
    for directory in target.traces:
        case = f"traces/{Path(directory).name}"
        ledger.say(case)
        cases.append(case)
        trace = reference.read_trace(directory)  # bad input: TraceError, exit 2
        scenario = trace.scenario
        report = ledger.conform(case, trace)
        ref_trace = reference.simulate(scenario, ledger.reference.build(scenario), steps=trace.n_steps,
                                       stop_at_goal=False)
        ref = _verdicts(ref_trace, options.property_ids)
        f, kn = compare_verdicts(_verdicts(trace, options.property_ids),
                                 lambda pid: ref[pid].status.value if pid in ref else None, "properties", case,
                                 options.property_ids, report)
        findings += f
        known += kn
    return [CheckResult("properties", tuple(cases), tuple(findings), tuple(known))]
