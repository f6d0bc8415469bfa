"""Step-wise conformance of a trajectory to the reference controller.

The right differential test for a closed loop with discrete decisions (after
Abbas, Hoxha, Fainekos et al., "Conformance testing as falsification for
cyber-physical systems"): along the candidate's own trajectory, the
reference is fed the candidate's state at each step, with its discrete state
(maintained graph, goals after swaps, planner modes, leaders, temporary
goals) kept in step with the candidate's, and its decision is compared with
the candidate's.  A step **conforms** when the decisions agree within the
tolerance, or when they differ only through decisions the reference marks as
near-ties and the candidate took one of the tied branches (the reference then
follows that branch; ``reference.decisions``, A37).  The first step that
does not conform is a defect of the candidate, named with its step, the
agent, both decisions and the aspect that differs.

A conforming trajectory is an execution of the controller as specified, up
to near-ties: whatever property it violates, the specification violates.
"""

from __future__ import annotations

import enum
import json
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

import reference
from reference.decisions import DecisionRecord, TieTolerances

from ..controllers import ControllerSpec
from .branches import Hypothesis, Steerable, explore
from .observation import Aspect, Difference, observe

__all__ = ["ConformanceStatus", "NearTieBranch", "NonConformance", "ConformanceReport", "ConformanceOptions",
           "check_conformance"]


class ConformanceStatus(enum.Enum):
    CONFORMS = "conforms"
    NONCONFORMING = "nonconforming"
    INCONCLUSIVE = "inconclusive"  #: the branch or hypothesis budget ran out before a verdict


@dataclass(frozen=True)
class NearTieBranch:
    """A near-tie at which the trajectory took another branch than the reference's own rule."""

    step: int
    record: DecisionRecord

    def describe(self) -> str:
        r = self.record
        subject = ",".join(str(s) for s in r.subject)
        return (f"step {self.step}: {r.kind.value}[{subject}].{r.test} took {r.chosen!r} instead of "
                f"{r.alternatives[0]!r} (margin {r.margin:.3g} <= {r.epsilon:.3g})")

    def to_json(self) -> dict[str, Any]:
        return {"step": self.step, **self.record.to_json()}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "NearTieBranch":
        return cls(int(data["step"]), DecisionRecord.from_json(data))


@dataclass(frozen=True)
class NonConformance:
    """The first step at which the candidate's decision is none of the reference's.

    Attributes
    ----------
    step : int
    differences : tuple of Difference
        How the reference's own branch differs from the candidate.
    near_ties : tuple of DecisionRecord
        The near-ties of that step (each was also tried the other way).
    branches_tried : int
    problem : dict or None
        The reference's QP (3) instance of the agent whose control differs
        (``LocalProblem.to_json``), to re-solve it elsewhere.
    following : tuple of DecisionRecord
        The near-ties the reference took the candidate's way in the branch
        closest to the candidate's decision (whose ``differences`` these are).
    """

    step: int
    differences: tuple[Difference, ...]
    near_ties: tuple[DecisionRecord, ...] = ()
    branches_tried: int = 1
    problem: Mapping[str, Any] | None = None
    following: tuple[DecisionRecord, ...] = ()

    @property
    def agent(self) -> int | None:
        return next((d.agent for d in self.differences if d.agent is not None), None)

    @property
    def aspect(self) -> str:
        return self.differences[0].aspect.value if self.differences else "controls"

    def describe(self) -> str:
        what = "; ".join(d.describe() for d in self.differences)
        ties = f" ({len(self.near_ties)} near-ties, {self.branches_tried} branches tried)" if self.near_ties else ""
        via = ""
        if self.following:
            via = " even with the reference following " + ", ".join(
                f"{r.kind.value}[{','.join(map(str, r.subject))}] -> {r.chosen!r}" for r in self.following)
        return f"step {self.step}: {what}{via}{ties}"

    def to_json(self) -> dict[str, Any]:
        return {"step": self.step, "differences": [d.to_json() for d in self.differences],
                "near_ties": [r.to_json() for r in self.near_ties], "branches_tried": self.branches_tried,
                "following": [r.to_json() for r in self.following],
                "problem": None if self.problem is None else dict(self.problem)}


@dataclass(frozen=True)
class ConformanceReport:
    """Step-wise conformance of one trajectory.

    Attributes
    ----------
    status : ConformanceStatus
    reference : str
        The reference controller (``ControllerSpec.label``).
    steps : int
        Steps checked (up to and including a non-conforming one).
    first : NonConformance or None
    taken : tuple of NearTieBranch
        The near-ties where the trajectory left the reference's own branch.
    near_ties : int
        Near-tie decisions met along the trajectory.
    settled : int
        Agent-steps whose control difference an exact re-solve of the
        reference's QP settled in the candidate's favour.
    max_control_gap : float
        Largest control difference at the conforming steps (m/s, rad/s).
    max_hypotheses : int
        Most reference branches kept side by side (branches the trace could
        not tell apart yet).
    note : str
    """

    status: ConformanceStatus
    reference: str
    steps: int
    first: NonConformance | None = None
    taken: tuple[NearTieBranch, ...] = ()
    near_ties: int = 0
    settled: int = 0
    max_control_gap: float = 0.0
    max_hypotheses: int = 1
    note: str = ""

    @property
    def conforms(self) -> bool:
        return self.status is ConformanceStatus.CONFORMS

    def describe(self) -> str:
        if self.status is ConformanceStatus.NONCONFORMING and self.first is not None:
            return f"does not conform to {self.reference} at {self.first.describe()}"
        if self.status is ConformanceStatus.INCONCLUSIVE:
            return f"inconclusive against {self.reference} after {self.steps} steps: {self.note}"
        via = ""
        if self.taken:
            steps = sorted({b.step for b in self.taken})
            shown = ", ".join(str(k) for k in steps[:5]) + (", ..." if len(steps) > 5 else "")
            via = f", through {len(self.taken)} near-tie(s) at step(s) {shown}"
        return (f"conforms to {self.reference} at all {self.steps} steps{via} "
                f"(largest control difference {self.max_control_gap:.3g})")

    def to_json(self) -> dict[str, Any]:
        return {"status": self.status.value, "reference": self.reference, "steps": self.steps,
                "first": None if self.first is None else self.first.to_json(),
                "taken": [b.to_json() for b in self.taken], "near_ties": self.near_ties, "settled": self.settled,
                "max_control_gap": self.max_control_gap, "max_hypotheses": self.max_hypotheses, "note": self.note,
                "summary": self.describe()}


@dataclass(frozen=True)
class ConformanceOptions:
    """How strictly and how far conformance searches.

    Attributes
    ----------
    tolerance : float
        Largest allowed |v - v_ref|, |omega - omega_ref| (m/s, rad/s).
    tolerances : TieTolerances
        Near-tie epsilons (A37).
    arbiter : bool
        Settle control differences by an exact re-solve of the reference's QP.
    max_runs : int
        Reference runs per hypothesis and step (the default and its branches).
    max_hypotheses : int
        Reference branches kept side by side.
    """

    tolerance: float = 1e-3
    tolerances: TieTolerances = TieTolerances()
    arbiter: bool = True
    max_runs: int = 32
    max_hypotheses: int = 8


def _hidden(trace: reference.Trace) -> bool:
    """Whether the trace leaves some discrete output of the hierarchical
    controller unrecorded (then branches are kept until the trajectory
    separates them)."""
    return trace.edges is None or "leader" not in trace.columns or "temp_goal_x" not in trace.columns


def _problem_json(decision: reference.Decision, agent: int | None) -> Mapping[str, Any] | None:
    if agent is None or decision.problems is None or decision.problems[agent] is None:
        return None
    return json.loads(json.dumps(decision.problems[agent].to_json()))


def check_conformance(trace: reference.Trace, spec: ControllerSpec, options: ConformanceOptions = ConformanceOptions(),
                      *, steps: int | None = None, progress: Callable[[int, int], None] | None = None,
                      on_step: Callable[[int, reference.Decision], None] | None = None) -> ConformanceReport:
    """Check ``trace`` step by step against the reference controller ``spec``.

    Parameters
    ----------
    trace : reference.Trace
        The candidate's trajectory (any implementation's trace directory).
    spec : ControllerSpec
        The reference (a built-in controller, its solver and options).
    options : ConformanceOptions
    steps : int, optional
        Check only the first ``steps`` steps (default: all of the trace).
    progress : callable(done, total), optional
    on_step : callable(step, decision), optional
        Called with the reference's decision of every step checked (the
        branch the candidate took; at a non-conforming step the closest
        one), e.g. to collect its QP instances.

    Returns
    -------
    ConformanceReport
    """
    if spec.is_plugin:
        raise ValueError(f"conformance needs a built-in reference controller, got {spec.kind!r}")
    scenario = trace.scenario
    params = scenario.params
    steerable = Steerable(spec.build(scenario))
    arbiter = reference.make_solver("daqp") if options.arbiter and spec.uses_solver else None
    hidden = _hidden(trace) and steerable.stateful
    hypotheses = [Hypothesis(steerable.snapshot())]
    near_ties = settled = 0
    widest = 0.0
    most = 1
    truncated = ""  # why branches the candidate may have taken were not all followed
    total = trace.n_steps if steps is None else min(int(steps), trace.n_steps)
    for k in range(total):
        state = reference.State(k, float(trace.t[k]), trace.poses[k],
                                trace.controls[k - 1] if k else np.zeros((scenario.n_agents, 2)))
        observation = observe(trace, k)
        steerable.new_step()
        successors: dict[Any, Hypothesis] = {}
        first_search = None
        exhausted = False
        for h in hypotheses:
            search = explore(steerable, h, state, observation, params=params, tolerance=options.tolerance,
                             tolerances=options.tolerances, arbiter=arbiter, max_runs=options.max_runs,
                             hidden=hidden)
            first_search = first_search or search
            exhausted |= search.exhausted
            for branch in search.matches:
                key = steerable.key(branch.snapshot)
                if key in successors:
                    continue
                taken = tuple((k, r) for r in branch.records if r.forced)
                successors[key] = Hypothesis(branch.snapshot, h.taken + taken)
        assert first_search is not None
        near_ties += len([r for r in first_search.default.records if r.near_tie])
        if exhausted and successors and hidden and not truncated:
            truncated = (f"the branch budget ({options.max_runs} runs) ran out at step {k}, and the trace does not "
                         "record enough of the discrete state to tell which branch it took")
        if not successors:
            closest = first_search.closest or first_search.default
            if on_step is not None:
                on_step(k, closest.decision)
            first = NonConformance(k, closest.differences,
                                   tuple(r for r in first_search.default.records if r.near_tie), first_search.runs,
                                   _problem_json(closest.decision, next(
                                       (d.agent for d in closest.differences if d.aspect is Aspect.CONTROLS), None)),
                                   tuple(r for r in closest.records if r.forced))
            if exhausted or truncated:
                why = truncated or f"the branch budget ({options.max_runs} runs) ran out at step {k}"
                return ConformanceReport(ConformanceStatus.INCONCLUSIVE, spec.label, k + 1, first,
                                         tuple(_branches(hypotheses[0])), near_ties,
                                         settled, widest, most, why)
            return ConformanceReport(ConformanceStatus.NONCONFORMING, spec.label, k + 1, first,
                                     tuple(_branches(hypotheses[0])), near_ties, settled, widest, most)
        ranked = sorted(successors.values(), key=lambda h: len(h.taken))
        if len(ranked) > options.max_hypotheses:
            truncated = (f"more than {options.max_hypotheses} reference branches fit the trace at step {k} "
                         "(it does not record enough of the discrete state to tell them apart)")
        hypotheses = ranked[: options.max_hypotheses]
        most = max(most, len(hypotheses))
        best = first_search.matches[0] if first_search.matches else None
        if best is not None:
            settled += len(best.settled)
            gaps = np.abs(observation.controls - reference.clip_controls(
                np.asarray(best.decision.controls, dtype=float), params.v_max, params.omega_max)).max(axis=1)
            gaps[list(best.settled)] = 0.0
            widest = max(widest, float(gaps.max()) if gaps.size else 0.0)
            if on_step is not None:
                on_step(k, best.decision)
        if progress is not None:
            progress(k + 1, total)
    return ConformanceReport(ConformanceStatus.CONFORMS, spec.label, total, None,
                             tuple(_branches(hypotheses[0])), near_ties, settled, widest, most)


def _branches(h: Hypothesis) -> list[NearTieBranch]:
    return [NearTieBranch(k, r) for k, r in h.taken]
