"""What a search is made of: the phase of each run, the record of one run, the
evaluator the engines call, and the failures they keep."""

from __future__ import annotations

import enum
import hashlib
import json
from dataclasses import dataclass, field
from typing import Any, Mapping, Protocol

import reference
from reference.json_numbers import json_number, number_from_json

from ...evaluate import Evaluation

__all__ = ["RunPhase", "RunRecord", "Evaluator", "Failure", "SearchExit", "SearchResult", "encode_margin", "decode_margin",
           "scenario_key"]


class RunPhase(str, enum.Enum):
    """Why a scenario was simulated; the three counts add up to a campaign's runs."""

    GENERATE = "generate"
    """A scenario the engine proposed (hypothesis generation or an optimizer step): the budget."""
    SHRINK = "shrink"
    """A smaller variant of a failure, tried while minimising it."""
    CONFIRM = "confirm"
    """A counterexample re-run with the cvxpy reference."""


class Evaluator(Protocol):
    """``evaluator(scenario, phase) -> Evaluation``: simulate and check (or
    answer from the checkpoint of an earlier, identical run)."""

    def __call__(self, scenario: reference.Scenario, phase: RunPhase) -> Evaluation:  # pragma: no cover - protocol
        ...


def encode_margin(value: float) -> float | str | None:
    """A margin as JSON (``reference.json_numbers``: NaN as null; older checkpoints wrote ``"nan"``)."""
    return json_number(value)


def decode_margin(value: Any) -> float:
    """The inverse of :func:`encode_margin`."""
    return number_from_json(value)


@dataclass(frozen=True)
class RunRecord:
    """One simulated scenario.

    Attributes
    ----------
    family : str
    phase : RunPhase
    key : str
        Content hash of the scenario (:func:`scenario_key`).
    agents, obstacles : int
    margins : dict of str to float
        Margin of every applicable property (negative = violated).
    violated : tuple of str
        Violated properties that count (bounded-horizon ones excluded).
    bounded : tuple of str
        Violations of ``falsify.horizon.BOUNDED_PROPERTIES`` on a run cut
        short by ``--steps``: reported, not counted.
    steps : int
        Control periods simulated.
    wall_time : float
        Seconds for simulation and checks.
    error : str or None
    robustness : dict of str to float
        Search robustness of every applicable property (what the engines climb).
    """

    family: str
    phase: RunPhase
    key: str
    agents: int
    obstacles: int
    margins: Mapping[str, float]
    violated: tuple[str, ...]
    bounded: tuple[str, ...] = ()
    steps: int = 0
    wall_time: float = 0.0
    error: str | None = None
    robustness: Mapping[str, float] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "family": self.family, "phase": self.phase.value, "key": self.key, "agents": self.agents,
            "obstacles": self.obstacles, "margins": {k: encode_margin(v) for k, v in self.margins.items()},
            "violated": list(self.violated), "bounded": list(self.bounded), "steps": self.steps,
            "wall_time": self.wall_time, "error": self.error,
            "robustness": {k: encode_margin(v) for k, v in self.robustness.items()},
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "RunRecord":
        return cls(str(data["family"]), RunPhase(data["phase"]), str(data["key"]), int(data["agents"]),
                   int(data["obstacles"]), {k: decode_margin(v) for k, v in data["margins"].items()},
                   tuple(data["violated"]), tuple(data.get("bounded", ())), int(data.get("steps", 0)),
                   float(data.get("wall_time", 0.0)), data.get("error"),
                   {k: decode_margin(v) for k, v in data.get("robustness", {}).items()})


@dataclass(frozen=True, eq=False)
class Failure:
    """The final (shrunk, for hypothesis) failing scenario of one property."""

    property: str
    scenario: reference.Scenario
    evaluation: Evaluation


class SearchExit(enum.Enum):
    """Why an engine's search ended (:attr:`SearchResult.exit`; the text for people is its ``note``)."""

    BUDGET = "budget"
    """The simulations budget was spent."""
    VIOLATION = "violation"
    """The engine's target was violated: it stops at the first violation."""
    EXHAUSTED = "exhausted"
    """Nothing new to draw (hypothesis), or the optimizer finished, before the budget was spent."""
    UNSATISFIABLE = "unsatisfiable"
    """Hypothesis could not draw enough valid scenarios (the note says why)."""
    STALLED = "stalled"
    """The optimizer kept proposing scenarios it had already simulated (the note says after how many)."""


@dataclass(frozen=True, eq=False)
class SearchResult:
    """The failures an engine kept, in priority order, and how it ended.

    Attributes
    ----------
    failures : tuple of Failure
    note : str
        Why the search ended, for people ("" when the budget was spent or a violation found).
    simulations : int
        Distinct scenarios the engine simulated (answers from a cache not counted).
    first_violation : int or None
        The simulation (1-based) that first violated the engine's target; None when none did.
    exit : SearchExit
        Why the search ended, for programs.
    """

    failures: tuple[Failure, ...]
    note: str = ""
    simulations: int = 0
    first_violation: int | None = None
    exit: SearchExit = SearchExit.BUDGET


def scenario_key(scenario: reference.Scenario) -> str:
    """Content hash of a scenario (the identity of a run within a shard)."""
    return hashlib.sha256(json.dumps(scenario.to_json(), sort_keys=True).encode()).hexdigest()[:16]
