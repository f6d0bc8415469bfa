"""Under which readings of the paper a counterexample's violation persists.

A counterexample refutes the paper only if it is not an artifact of how the
paper was read.  :func:`readings_check` re-runs it under each reading set of
:data:`CHARITABLE_SETS` -- the suite's ``default`` (the reading sweep's
charitable combination: the heading barriers (3c)/(3e) within 0.5 m only,
leader-follower mode ending when its trigger no longer holds;
docs/paper-reproduction.md), the sweep's ``runner-up`` with other planner
readings, and the ``literal`` reading -- each restricted to the readings
that concern the counterexample's controller.
It is *robust* when the property is violated under every one,
*reading-dependent* otherwise, with the sets that do not violate named.
Sets that resolve to the same selection for the controller run once; a
controller no reading concerns (the nominal one) has nothing to check.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from reference.json_numbers import json_finite
from reference.reading_apply import applies, select
from reference.readings import reading

from ...controllers import ControllerSpec
from ...evaluate import evaluate
from ..counterexample import Counterexample

__all__ = ["CHARITABLE_SETS", "ReadingOutcome", "ReadingsCheck", "readings_check"]

CHARITABLE_SETS: Mapping[str, tuple[str, Mapping[str, Any]]] = {
    "default": ("default", {}),
    "runner-up": ("runner-up", {}),
    "literal": ("literal", {}),
}
"""Label -> (named reading set, readings on top of it)."""


@dataclass(frozen=True)
class ReadingOutcome:
    """The counterexample re-run under one reading set."""

    label: str
    readings: Mapping[str, Any]
    violated: bool
    margin: float

    def to_json(self) -> dict[str, Any]:
        return {"label": self.label, "readings": dict(self.readings), "violated": self.violated,
                "margin": json_finite(self.margin)}


@dataclass(frozen=True)
class ReadingsCheck:
    """The outcome under every reading set (module docstring)."""

    property: str
    outcomes: tuple[ReadingOutcome, ...]

    @property
    def robust(self) -> bool:
        return all(o.violated for o in self.outcomes)

    @property
    def holding_under(self) -> tuple[str, ...]:
        """The sets under which the property holds (empty when robust)."""
        return tuple(o.label for o in self.outcomes if not o.violated)

    def describe(self) -> str:
        labels = ", ".join(o.label for o in self.outcomes)
        if self.robust:
            return f"robust: {self.property} violated under every reading set ({labels})"
        return (f"reading-dependent: {self.property} holds under {', '.join(self.holding_under)} "
                f"(of {labels})")

    def to_json(self) -> dict[str, Any]:
        return {"robust": self.robust, "holding_under": list(self.holding_under),
                "outcomes": [o.to_json() for o in self.outcomes], "summary": self.describe()}


def readings_check(cex: Counterexample,
                   sets: Mapping[str, tuple[str, Mapping[str, Any]]] = CHARITABLE_SETS) -> ReadingsCheck | None:
    """Re-run ``cex`` under each reading set; None when no reading concerns its controller.

    An external controller (``command``) runs under its own readings: None too.
    """
    kind = cex.controller.kind
    if kind == "command":
        return None
    selections: dict[str, dict[str, Any]] = {}
    for label, (name, overrides) in sets.items():
        concerning = {k: v for k, v in overrides.items() if applies(reading(k), kind)}
        selections[label] = select(name, concerning, kind)
    if not any(selections.values()):
        return None
    outcomes, seen = [], {}
    for label, chosen in selections.items():
        key = repr(sorted(chosen.items()))
        if key not in seen:
            spec = ControllerSpec(kind, cex.controller.solver, dict(cex.controller.options), readings=chosen)
            run = evaluate(cex.scenario, spec, property_ids=[cex.property], steps=cex.steps, seed=cex.seed)
            seen[key] = (cex.property in run.violated, run.margins.get(cex.property, math.nan))
        violated, margin = seen[key]
        outcomes.append(ReadingOutcome(label, chosen, violated, margin))
    return ReadingsCheck(cex.property, tuple(outcomes))
