"""Is a violation an artifact of the sampled implementation?

The paper's guarantees (Problem 1, Theorem 1) are stated for the
continuous-time closed loop; the suite runs the controller at ``dt = 0.1`` s
with a held input (A1), as the paper's evaluation does.  A violation of a
safety or connectivity property that disappears when the same controller
samples ``factor`` times faster (the same scenario, ``dt / factor``,
``factor`` times as many steps, and every duration the hierarchical
controller counts in steps -- trigger window, grace, mode timeout, auction
period, swap window and cooldown -- ``factor`` times as many steps, so
that they last as long) is a **sampling artifact**: it refutes the sampled
implementation, not the continuous-time claim.  Properties judged
over windows of time (no deadlock, goal reaching) or on the QP's solution
map (continuity) are not sampling-sensitive in this sense and are not
checked.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from reference.json_numbers import json_finite, number_from_json

from ...controllers import ControllerSpec
from ...evaluate import evaluate
from ..counterexample import Counterexample

__all__ = ["SAMPLED_PROPERTIES", "SamplingCheck", "sampling_check"]

SAMPLED_PROPERTIES = ("safety.agents", "safety.obstacles", "connectivity.proximity", "connectivity.maintained")


@dataclass(frozen=True)
class SamplingCheck:
    """The counterexample re-run with a ``factor`` times shorter sampling period.

    Attributes
    ----------
    factor : int
    violated : bool
        Whether the faster-sampled run still violates the property.
    margin : float
        Its margin there.
    """

    factor: int
    violated: bool
    margin: float

    @property
    def artifact(self) -> bool:
        return not self.violated

    def describe(self) -> str:
        what = "still violated" if self.violated else "not violated: a sampling artifact"
        return f"at dt / {self.factor}: {what} (margin {self.margin:.3g})"

    def to_json(self) -> dict[str, Any]:
        return {"factor": self.factor, "violated": self.violated,
                "margin": json_finite(self.margin), "artifact": self.artifact,
                "summary": self.describe()}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "SamplingCheck":
        margin = data.get("margin")
        return cls(int(data["factor"]), bool(data["violated"]), number_from_json(margin, null=math.inf))


def _same_durations(spec: ControllerSpec, scenario: Any, factor: int) -> tuple[Any, ControllerSpec]:
    """``scenario`` and ``spec`` with every step-counted duration of the
    hierarchical controller ``factor`` times as many steps (the same time at
    ``dt / factor``), under the same readings: the readings are applied first
    (``ControllerSpec.prepare``) and their options and scenario kept, so that a
    reading that sets such a duration (``leader_max_steps``) is scaled too."""
    if spec.kind != "hierarchical":
        return scenario, spec
    from reference.hierarchical import HierarchicalOptions

    prepared = spec.prepare(scenario)
    o = HierarchicalOptions.build(prepared.scenario.params, **prepared.options)
    counted = {"trigger_window": o.planner.trigger_window, "trigger_grace": o.planner.trigger_grace,
               "leader_max_steps": o.planner.max_mode_steps, "auction_every": o.auction_every,
               "swap_window": o.swaps.window, "swap_cooldown": o.swaps.cooldown}
    scaled = {**prepared.options, **{k: v * factor for k, v in counted.items()}}
    return prepared.scenario, ControllerSpec(spec.kind, spec.solver, scaled)


def sampling_check(cex: Counterexample, *, factor: int = 10) -> SamplingCheck | None:
    """Re-run ``cex`` at ``dt / factor``; None for a property this does not apply to."""
    if cex.property not in SAMPLED_PROPERTIES or cex.controller.is_plugin:
        return None
    s, spec = _same_durations(cex.controller, cex.scenario, factor)
    steps = (cex.steps or s.params.max_steps) * factor
    finer = s.replace(params=s.params.replace(dt=s.params.dt / factor, max_steps=steps))
    run = evaluate(finer, spec, property_ids=[cex.property], steps=steps, seed=cex.seed)
    return SamplingCheck(factor, cex.property in run.violated, run.margins.get(cex.property, math.inf))
