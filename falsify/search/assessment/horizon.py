"""Is a goal-reaching counterexample only a short horizon?

Problem 1.3 is asymptotic (``||p_i - p_gi|| -> 0``); a run cut short while
the agents still make progress refutes nothing.  A ``goal-reaching``
counterexample whose run, ``factor`` times longer, brings every agent to
its goal is a **bounded-horizon** artifact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from reference.json_numbers import json_finite

from ...evaluate import evaluate
from ..counterexample import Counterexample

__all__ = ["HorizonCheck", "horizon_check"]


@dataclass(frozen=True)
class HorizonCheck:
    """The counterexample re-run ``factor`` times longer."""

    steps: int
    violated: bool
    margin: float

    @property
    def bounded(self) -> bool:
        return not self.violated

    def describe(self) -> str:
        what = "still violated" if self.violated else "holds: a bounded-horizon artifact"
        return f"over {self.steps} steps: {what} (margin {self.margin:.3g})"

    def to_json(self) -> dict[str, Any]:
        return {"steps": self.steps, "violated": self.violated,
                "margin": json_finite(self.margin), "bounded": self.bounded,
                "summary": self.describe()}


def horizon_check(cex: Counterexample, *, factor: int = 5) -> HorizonCheck | None:
    """Re-run a ``goal-reaching`` counterexample ``factor`` times longer; None for other properties."""
    if cex.property != "goal-reaching":
        return None
    steps = (cex.steps or cex.scenario.params.max_steps) * factor
    run = evaluate(cex.scenario, cex.controller, property_ids=[cex.property], steps=steps, seed=cex.seed)
    return HorizonCheck(steps, cex.property in run.violated, run.margins.get(cex.property, math.inf))
