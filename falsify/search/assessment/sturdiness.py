"""Sturdiness of a counterexample: does the violation survive small perturbations?

A refutation of the paper should not rest on a configuration of measure
zero.  The sturdiness of a counterexample is the share of N small
perturbations of its scenario -- every start moved by up to ``start`` m in
each coordinate, every heading turned by up to ``heading`` rad, every goal
moved by up to ``goal`` m -- under which the same controller still violates
the same property.  Below ``threshold`` (50 % by default) the
counterexample is a **knife edge**.

Continuity (Theorem 1) is a property of the QP's solution map, not of the
trajectory: a jump on a line of the state space is a refutation however
thin the line, but a perturbed run visits other states.  For it the
perturbed run is probed at the witness's step and agent, within twice the
perturbation's size: "is there still a jump next to the witness?".
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

import reference
from reference.json_numbers import json_finite, number_from_json

from ...evaluate import evaluate
from ..counterexample import Counterexample

__all__ = ["Perturbation", "SturdinessLabel", "Sturdiness", "perturbed_scenarios", "sturdiness"]


@dataclass(frozen=True)
class Perturbation:
    """Half-widths of the uniform perturbations: starts and goals (m), headings (rad)."""

    start: float = 0.01
    heading: float = math.radians(1.0)
    goal: float = 0.01

    def to_json(self) -> dict[str, float]:
        return {"start_m": self.start, "heading_rad": self.heading, "goal_m": self.goal}


class SturdinessLabel(enum.Enum):
    STURDY = "sturdy"
    KNIFE_EDGE = "knife-edge"


@dataclass(frozen=True)
class Sturdiness:
    """How many of ``trials`` perturbed scenarios still violate the property.

    Attributes
    ----------
    trials, persisted : int
    share : float
        ``persisted / trials``.
    label : SturdinessLabel
    threshold : float
    perturbation : Perturbation
    seed : int
    worst_margin : float
        The smallest margin over the perturbed runs.
    """

    trials: int
    persisted: int
    threshold: float
    perturbation: Perturbation
    seed: int
    worst_margin: float

    @property
    def share(self) -> float:
        return self.persisted / self.trials if self.trials else 0.0

    @property
    def label(self) -> SturdinessLabel:
        return SturdinessLabel.STURDY if self.share >= self.threshold else SturdinessLabel.KNIFE_EDGE

    def describe(self) -> str:
        p = self.perturbation
        return (f"{self.label.value}: violated in {self.persisted} of {self.trials} perturbations "
                f"(starts and goals +-{p.start * 100:g} cm, headings +-{math.degrees(p.heading):g} deg; "
                f"threshold {self.threshold:.0%})")

    def to_json(self) -> dict[str, Any]:
        return {"trials": self.trials, "persisted": self.persisted, "share": self.share, "label": self.label.value,
                "threshold": self.threshold, "perturbation": self.perturbation.to_json(), "seed": self.seed,
                "worst_margin": json_finite(self.worst_margin),
                "summary": self.describe()}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Sturdiness":
        p = data["perturbation"]
        worst = data.get("worst_margin")
        return cls(int(data["trials"]), int(data["persisted"]), float(data["threshold"]),
                   Perturbation(float(p["start_m"]), float(p["heading_rad"]), float(p["goal_m"])), int(data["seed"]),
                   number_from_json(worst, null=math.inf))


def perturbed_scenarios(scenario: reference.Scenario, n: int, rng: np.random.Generator,
                        perturbation: Perturbation = Perturbation(), attempts: int = 20) -> list[reference.Scenario]:
    """``n`` valid perturbations of ``scenario`` (a draw that breaks Problem 1's
    preconditions is drawn again, up to ``attempts`` times each)."""
    out = []
    p = perturbation
    for _ in range(n):
        for _ in range(attempts):
            k = scenario.n_agents
            starts = scenario.starts + np.column_stack((rng.uniform(-p.start, p.start, (k, 2)),
                                                        rng.uniform(-p.heading, p.heading, k)))
            goals = scenario.goals + rng.uniform(-p.goal, p.goal, (k, 2))
            agents = tuple(reference.Agent(tuple(map(float, s)), tuple(map(float, g)), a.group)
                           for s, g, a in zip(starts, goals, scenario.agents))
            try:
                out.append(scenario.replace(agents=agents))
                break
            except reference.ScenarioError:
                continue
    return out


def _property_options(cex: Counterexample, perturbation: Perturbation) -> dict[str, Any] | None:
    """For continuity: probe the witness point within twice the perturbation (module docstring)."""
    step, agents = cex.witness.get("step"), cex.witness.get("agents") or []
    if cex.property != "continuity" or not isinstance(step, int) or not agents:
        return None
    return {"continuity_radius": 2 * max(perturbation.start, perturbation.heading),
            "continuity_points": ((step, int(agents[0])),)}


def sturdiness(cex: Counterexample, *, trials: int = 20, seed: int = 0, threshold: float = 0.5,
               perturbation: Perturbation = Perturbation(),
               progress: Callable[[int, int], None] | None = None) -> Sturdiness:
    """Re-run ``cex``'s controller on ``trials`` perturbations of its scenario."""
    rng = np.random.default_rng(seed)
    scenarios = perturbed_scenarios(cex.scenario, trials, rng, perturbation)
    options = _property_options(cex, perturbation)
    persisted, worst = 0, math.inf
    for k, scenario in enumerate(scenarios):
        run = evaluate(scenario, cex.controller, property_ids=[cex.property], steps=cex.steps, seed=cex.seed,
                       options=options)
        persisted += cex.property in run.violated
        worst = min(worst, run.margins.get(cex.property, math.inf))
        if progress is not None:
            progress(k + 1, len(scenarios))
    return Sturdiness(len(scenarios), persisted, threshold, perturbation, seed, worst)
