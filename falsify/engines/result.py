"""What a search returns: one record per run, and the failures it kept."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import reference

from ..evaluate import Evaluation

__all__ = ["RunRecord", "Failure", "SearchResult"]


@dataclass(frozen=True)
class RunRecord:
    """One evaluated scenario (generated, shrunk or optimizer-proposed)."""

    family: str
    agents: int
    obstacles: int
    margins: dict[str, float]
    violated: tuple[str, ...]
    wall_time: float
    error: str | None = None

    def to_json(self) -> dict[str, Any]:
        return {
            "family": self.family, "agents": self.agents, "obstacles": self.obstacles,
            "margins": {k: (v if v == v and abs(v) != float("inf") else str(v)) for k, v in self.margins.items()},
            "violated": list(self.violated), "wall_time": self.wall_time, "error": self.error,
        }

    @classmethod
    def of(cls, family: str, scenario: reference.Scenario, evaluation: Evaluation) -> "RunRecord":
        return cls(family, scenario.n_agents, len(scenario.obstacles), dict(evaluation.margins), evaluation.violated,
                   evaluation.wall_time, evaluation.error)


@dataclass(frozen=True, eq=False)
class Failure:
    """The final (shrunk, for hypothesis) failing scenario of one property."""

    property: str
    scenario: reference.Scenario
    evaluation: Evaluation


@dataclass(frozen=True, eq=False)
class SearchResult:
    runs: tuple[RunRecord, ...]
    failures: tuple[Failure, ...]
    note: str = ""
