"""One falsification run: simulate a scenario with a controller, check the
properties, and reduce the outcome to margins the search can climb.

A controller that raises or returns NaN is not a crash of the suite: the run
is recorded with the pseudo-property ``controller.fault`` violated (margin
-1) and the error message, and the search goes on.
"""

from __future__ import annotations

import time
import traceback
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import properties
import reference
from reference.json_numbers import json_number

from .controllers import ControllerSpec

__all__ = ["FAULT", "CONTINUITY_SOLVER", "DEFAULT_PROPERTIES", "Evaluation", "evaluate", "simulate_spec", "verdict_json"]

FAULT = "controller.fault"
# Properties the campaigns check by default: every claim of the paper that a
# trace of the built-in controllers can carry (continuity needs extra solves
# and is run on demand).
DEFAULT_PROPERTIES = (
    "safety.agents",
    "safety.obstacles",
    "connectivity.proximity",
    "connectivity.maintained",
    "feasibility",
    "no-deadlock",
    "goal-reaching",
    "input-bounds",
    "goals.permutation",
    "planner.tree",
    "planner.trigger",
    "auction.single-removal",
)


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The outcome of one run.

    Attributes
    ----------
    margins : dict of str to float
        Margin of every applicable property (negative = violated).
    violated : tuple of str
        Ids of violated properties, in the order they were requested.
    verdicts : tuple of properties.Verdict
        Every verdict (including not-applicable ones); :func:`verdict_json`
        gives the JSON form a run log records.
    steps : int
        Control periods simulated.
    wall_time : float
        Seconds for simulation and checks.
    error : str or None
        The controller's exception, when it raised or returned garbage.
    trace : reference.Trace or None
        Kept only when asked (``keep_trace``); never serialised.
    robustness : dict of str to float
        Search robustness of every applicable property (``Verdict.robustness``).
    """

    margins: dict[str, float]
    violated: tuple[str, ...]
    verdicts: tuple[properties.Verdict, ...]
    steps: int
    wall_time: float
    error: str | None = None
    trace: reference.Trace | None = field(default=None, repr=False)
    robustness: dict[str, float] = field(default_factory=dict)

    def verdict(self, property_id: str) -> properties.Verdict | None:
        return next((v for v in self.verdicts if v.property_id == property_id), None)

    def trace_with_verdicts(self) -> reference.Trace | None:
        """The kept trace with every verdict in its summary's ``properties``
        object (as ``falsify check`` records them); None without a trace."""
        if self.trace is None:
            return None
        verdicts = {v.property_id: v.to_json() for v in self.verdicts}
        return reference.Trace(**{**self.trace.__dict__, "summary": {**self.trace.summary, "properties": verdicts}})

    def to_json(self) -> dict[str, Any]:
        return {
            "margins": {k: json_number(v) for k, v in self.margins.items()},
            "violated": list(self.violated),
            "steps": self.steps,
            "wall_time": self.wall_time,
            "error": self.error,
            "robustness": {k: json_number(v) for k, v in self.robustness.items()},
        }


def verdict_json(verdict: properties.Verdict) -> dict[str, Any]:
    """A verdict as a run log records it: ``{"property": id, **verdict.to_json()}``
    (read back by ``properties.Verdict.from_json``)."""
    return {"property": verdict.property_id, **verdict.to_json()}


def simulate_spec(scenario: reference.Scenario, spec: ControllerSpec, *, steps: int | None = None, seed: int = 0,
                  progress: Callable[[int, int], None] | None = None) -> reference.Trace:
    """Simulate ``scenario`` with the controller ``spec`` describes, under its
    readings: the trace holds the scenario with the readings' gains and
    parameters, and its summary the readings in force (``readings``) and the
    selected ones (``reading_selection``)."""
    prepared = spec.prepare(scenario)
    controller = spec.controller_for(prepared)
    trace = reference.simulate(prepared.scenario, controller, steps=steps, seed=seed, controller_name=spec.kind,
                               solver=spec.solver, progress=progress)
    summary = {**trace.summary, "readings": prepared.readings, "reading_selection": dict(spec.readings)}
    return reference.Trace(**{**trace.__dict__, "summary": summary})


CONTINUITY_SOLVER = "daqp"
"""The QP solver of the ``continuity`` probes when none is given: the exact
arbiter, so that a jump of the solution map is not solver noise."""


def _with_probe_solver(spec: ControllerSpec, scenario: reference.Scenario, property_ids: Sequence[str],
                       options: Mapping[str, Any] | None) -> Mapping[str, Any] | None:
    """``options`` with what ``continuity`` needs to rebuild the controller's
    QPs: a solver, A11 and the heading-barrier scope (A38)."""
    if "continuity" not in property_ids:
        return options
    merged = dict(options or {})
    if merged.get("qp_solver") is None:
        merged["qp_solver"] = reference.make_solver(CONTINUITY_SOLVER)
    in_force = spec.prepare(scenario).options
    if "neighbour_velocity" in in_force:
        merged.setdefault("neighbour_velocity", in_force["neighbour_velocity"])
    from reference.qp.heading_scope import HeadingScopeRule

    rule = HeadingScopeRule.from_values(in_force)
    if rule is not None:
        merged.setdefault("heading_scope", rule)
    return merged


def evaluate(
    scenario: reference.Scenario,
    spec: ControllerSpec,
    *,
    property_ids: Sequence[str] = DEFAULT_PROPERTIES,
    steps: int | None = None,
    seed: int = 0,
    keep_trace: bool = False,
    options: Mapping[str, Any] | None = None,
) -> Evaluation:
    """Simulate and check; never raises for a misbehaving controller."""
    began = time.perf_counter()
    try:
        trace = simulate_spec(scenario, spec, steps=steps, seed=seed)
    except Exception as exc:  # the controller under test may fail in any way
        message = f"{type(exc).__name__}: {exc}"
        frame = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        if frame is not None:
            message += f" (at {frame.name}, line {frame.lineno})"
        return Evaluation(
            margins={FAULT: -1.0}, violated=(FAULT,),
            verdicts=(properties.Verdict(FAULT, properties.Status.VIOLATED, -1.0, message),),
            steps=0, wall_time=time.perf_counter() - began, error=message, robustness={FAULT: -1.0},
        )
    verdicts = properties.check_trace(trace, ids=list(property_ids), options=_with_probe_solver(spec, scenario, property_ids, options))
    margins: dict[str, float] = {}
    robustness: dict[str, float] = {}
    violated = []
    for v in verdicts:
        if v.status is properties.Status.NOT_APPLICABLE:
            continue
        margins[v.property_id] = float(v.margin)
        robustness[v.property_id] = float(v.robustness)
        if v.status is properties.Status.VIOLATED:
            violated.append(v.property_id)
    return Evaluation(
        margins=margins,
        violated=tuple(violated),
        verdicts=tuple(verdicts),
        steps=trace.n_steps,
        wall_time=time.perf_counter() - began,
        trace=trace if keep_trace else None,
        robustness=robustness,
    )
