"""Whether a counterexample is inside the premises of the claim it refutes.

Theorem 1 (continuity of the QP solution) is stated "for a convex-shaped
obstacle with a smooth boundary (i.e., defined as a level-set of a smooth
function)", where B_{l,p} and B_{l,theta} are smooth.  At a corner of a box
or polygon the heading barrier's curvature term jumps (A4: rho is the
distance to the vertex there, +inf on a face), so a continuity
counterexample whose agent has a polygonal obstacle's *vertex* as the
closest feature of an obstacle in range is outside the theorem's premises.

Goal reaching (Problem 1.3) and the absence of deadlock (Appendix I) need a
goal configuration that is itself safe and connected
(``falsify.premises``); a scenario whose goals are not breaks their
premises.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

import reference

from ..counterexample import Counterexample

__all__ = ["PremiseCheck", "theorem_premises"]


@dataclass(frozen=True)
class PremiseCheck:
    """Inside or outside the premises of the refuted theorem, and why."""

    inside: bool
    reason: str

    def to_json(self) -> dict[str, Any]:
        return {"inside": self.inside, "reason": self.reason}


def _corners_in_range(scenario: reference.Scenario, position: np.ndarray) -> list[int]:
    """Obstacles within R_s of ``position`` whose closest feature there is a vertex."""
    out = []
    for k, obstacle in enumerate(scenario.obstacles):
        if isinstance(obstacle, reference.Circle):
            continue
        point, rho = obstacle.closest_feature(position[None])
        if np.linalg.norm(point[0] - position) <= scenario.params.sensing_radius and np.isfinite(rho[0]):
            out.append(k)
    return out


def theorem_premises(cex: Counterexample, trace: reference.Trace | None = None) -> PremiseCheck | None:
    """The premises of the theorem ``cex`` refutes; None when no theorem of the
    paper has premises beyond Problem 1's for its property.

    ``trace`` is the counterexample's run (re-run when not given).
    """
    if cex.property in ("goal-reaching", "no-deadlock"):
        from ...premises import broken_premises

        broken = broken_premises(cex.scenario)
        if broken:
            return PremiseCheck(False, "; ".join(f"{b.premise.value}: {b.detail}" for b in broken))
        return PremiseCheck(True, "the goals are safe and connected with room to stop")
    if cex.property != "continuity":
        return None
    step = cex.witness.get("step")
    agents = list(cex.witness.get("agents") or [])
    if trace is None:
        from ...evaluate import simulate_spec

        trace = simulate_spec(cex.scenario, cex.controller, steps=cex.steps, seed=cex.seed)
    if not isinstance(step, int) or not agents or step >= len(trace.poses):
        return PremiseCheck(True, "no witness state to inspect")
    position = trace.poses[step, agents[0], :2]
    corners = _corners_in_range(cex.scenario, position)
    if corners:
        return PremiseCheck(False, f"agent {agents[0]} at step {step} has a vertex of obstacle(s) "
                                   f"{', '.join(map(str, corners))} as the closest feature within R_s: Theorem 1 is "
                                   "stated for smooth obstacle boundaries")
    return PremiseCheck(True, "no polygonal corner within R_s of the agent at the witness")
