"""Shrinking by deletion: fewer agents first, then fewer obstacles.

From a violating scenario, each agent in turn is removed; a removal whose
scenario is still valid (Problem 1's preconditions: removing an agent can
disconnect its group) and still violates the property is kept, and the
pass starts again on the smaller scenario.  When no single agent can go,
the obstacles are tried the same way, and then the agents again, until
nothing can be removed or the run budget is spent.  Invalid candidates are
rejected before simulation, and so are those nearer the boundary of the
preconditions than ``PREMISE_MARGIN`` (or than the failure itself, when it
is nearer), so that the shrunk counterexample stays inside the premises as
the generated one was.  The result is *1-minimal* when the search
ends by itself: removing any one agent or obstacle loses the violation (or
the scenario's validity).  A pass costs at most (agents + obstacles) runs
per removal, so the whole shrink at most ``(n + m)(n + m + 1) / 2`` runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterator

import reference
from reference import Scenario, ScenarioError

from ...premises import PREMISE_MARGIN, least_slack
from .result import Evaluator, Failure, RunPhase

__all__ = ["MAX_DELETION_RUNS", "ShrinkResult", "shrink_by_deletion"]

MAX_DELETION_RUNS = 60
"""Runs one deletion shrink may spend (more than the worst case up to 10 agents and obstacles)."""


@dataclass(frozen=True, eq=False)
class ShrinkResult:
    """The smallest failure found, the runs spent, and whether it is 1-minimal."""

    failure: Failure
    runs: int
    minimal: bool


def _without(scenario: Scenario, floor: float) -> Iterator[Scenario]:
    """Scenarios with one agent removed (each agent in turn), then one obstacle removed, that are
    valid with at least ``floor`` of slack from Problem 1's preconditions."""
    agents, obstacles = scenario.agents, scenario.obstacles
    candidates = [dict(agents=agents[:k] + agents[k + 1:]) for k in range(len(agents))] if len(agents) > 1 else []
    candidates += [dict(obstacles=obstacles[:k] + obstacles[k + 1:]) for k in range(len(obstacles))]
    for change in candidates:
        try:
            candidate = scenario.replace(**change)
        except ScenarioError:
            continue
        if least_slack(candidate) >= floor:
            yield candidate


def shrink_by_deletion(failure: Failure, evaluate: Evaluator, *, max_runs: int = MAX_DELETION_RUNS) -> ShrinkResult:
    """Remove agents, then obstacles, while ``failure.property`` stays violated (module docstring).

    Parameters
    ----------
    failure : Failure
        A violating scenario and its evaluation.
    evaluate : Evaluator
        Called with ``RunPhase.SHRINK``; an answer from a cache costs nothing.
    max_runs : int
        Calls of ``evaluate`` allowed.
    """
    current, runs = failure, 0
    floor = min(PREMISE_MARGIN, least_slack(failure.scenario))  # no nearer the premises' boundary than the failure
    while True:
        for candidate in sorted(_without(current.scenario, floor), key=_size):
            if runs >= max_runs:
                return ShrinkResult(current, runs, False)
            runs += 1
            evaluation = evaluate(candidate, RunPhase.SHRINK)
            if failure.property in evaluation.violated:
                current = Failure(failure.property, candidate, evaluation)
                break
        else:
            return ShrinkResult(current, runs, True)


def _size(scenario: reference.Scenario) -> tuple[int, int]:
    return scenario.n_agents, len(scenario.obstacles)
