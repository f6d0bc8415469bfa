"""Verdicts of a simulated trace, as ``simulate`` prints and records them.

Safety (Problem 1.1) and connectivity (Problem 1.2) are judged here from the
headline figures at the samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import reference

__all__ = ["Verdicts", "trace_verdicts"]


@dataclass(frozen=True)
class Verdicts:
    """Which of the run's headline checks failed, and why."""

    failures: tuple[str, ...]

    @property
    def violated(self) -> bool:
        return bool(self.failures)

    def summary_fields(self) -> dict[str, Any]:
        return {"violations": list(self.failures)}

    def render(self, summary: dict[str, Any]) -> str:
        lines = [
            f"scenario            {summary['scenario']}  ({summary['agents']} agents, {summary['steps']} steps, "
            f"{summary['duration_s']:g} s)",
            f"controller          {summary['controller']}" + (f"  solver {summary['solver']}" if summary.get("solver") else ""),
            f"agents at goal      {summary['agents_at_goal']}/{summary['agents']}",
            f"min agent distance  {_fmt(summary['min_agent_distance'])} m",
            f"min obstacle dist.  {_fmt(summary['min_obstacle_distance'])} m",
            f"min lambda2         {_fmt(summary['min_lambda2'])}",
            f"ms per agent-step   {_fmt(summary['ms_per_agent_step'])}",
        ]
        lines.append("violations          " + ("; ".join(self.failures) if self.failures else "none"))
        return "\n".join(lines)


def _fmt(value: Any) -> str:
    return "n/a" if value is None else f"{value:.4g}"


def trace_verdicts(trace: reference.Trace) -> Verdicts:
    """Safety and connectivity of ``trace`` at its samples."""
    s, p = trace.summary, trace.scenario.params
    failures = []
    if s["min_agent_distance"] is not None and s["min_agent_distance"] < 2 * p.safety_distance:
        failures.append(f"safety.agents: min distance {s['min_agent_distance']:.4g} m < 2 d_m = {2 * p.safety_distance:g} m")
    if s["min_obstacle_distance"] is not None and s["min_obstacle_distance"] < p.safety_distance:
        failures.append(f"safety.obstacles: min distance {s['min_obstacle_distance']:.4g} m < d_m = {p.safety_distance:g} m")
    if s["min_lambda2"] is not None and s["min_lambda2"] <= 1e-9:
        failures.append(f"connectivity.proximity: min lambda2 {s['min_lambda2']:.4g} <= 0")
    return Verdicts(tuple(failures))
