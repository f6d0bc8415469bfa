"""Optimizer-guided falsification (as S-TaLiRo does): minimise a property's
search robustness over continuous perturbations of a base scenario.

The decision vector holds, for every agent, a shift of its start position
(m) and heading (rad) within a box (:class:`PerturbationBox`); the
optimizers of :mod:`.optimizers` see it scaled to the unit cube.  The
objective is the target's graded robustness (``Verdict.robustness``: a
distance or a speed that falls before the violation), not its verdict
margin.  A point whose scenario breaks Problem 1's preconditions, or keeps
less than ``PREMISE_MARGIN`` from them, is repaired before it is simulated:
it is moved along the segment toward the base (which is valid) to the
farthest valid point, found by bisection on the geometry alone -- no
simulation is spent on an invalid scenario.  The budget counts
simulations; the search stops at the first violation of the target or
when the budget is spent, never earlier.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

import reference
from reference import Agent, Scenario, ScenarioError

from ...evaluate import Evaluation
from ...premises import PREMISE_MARGIN, least_slack
from .optimizers import DEFAULT_OPTIMIZER, make_optimizer
from .result import Evaluator, Failure, RunPhase, SearchExit, SearchResult, scenario_key

__all__ = ["PerturbationBox", "perturb", "valid_scenario", "optimizer_search"]

_PENALTY = 1e3
_REPAIR_STEPS = 8
_CALLS_PER_SIMULATION = 20
"""Objective calls allowed per unit of budget: answers from the cache are free, an optimizer that only revisits
points must still end."""


class _BudgetSpent(Exception):
    pass


@dataclass(frozen=True)
class PerturbationBox:
    """Largest shift of each agent's start: position (m) and heading (rad)."""

    max_shift: float = 0.1
    max_turn: float = 0.3

    def half_widths(self, n_agents: int) -> np.ndarray:
        """(3 n,) half-widths of the box, (dx, dy, dtheta) per agent."""
        return np.tile([self.max_shift, self.max_shift, self.max_turn], n_agents)


def perturb(base: Scenario, x: np.ndarray) -> Scenario:
    """``base`` with agent k's start shifted by ``x[3k:3k+3]`` = (dx, dy, dtheta).

    Raises
    ------
    ScenarioError
        When the perturbed scenario violates Problem 1's preconditions.
    """
    x = np.asarray(x, dtype=float).reshape(base.n_agents, 3)
    agents = tuple(
        Agent((a.start[0] + float(d[0]), a.start[1] + float(d[1]),
               float(reference.wrap_angle(a.start[2] + d[2]))), a.goal, a.group)
        for a, d in zip(base.agents, x)
    )
    return base.replace(agents=agents)


def valid_scenario(base: Scenario, shift: np.ndarray) -> Scenario | None:
    """The perturbed scenario when it is valid with ``PREMISE_MARGIN`` of slack (as the
    families' scenarios are), else None."""
    try:
        scenario = perturb(base, shift)
    except ScenarioError:
        return None
    return scenario if least_slack(scenario) >= PREMISE_MARGIN else None


class _Search:
    """The optimizers' :class:`~.optimizer_protocol.SearchProblem`: repair, simulate, count, keep failures."""

    def __init__(self, base: Scenario, evaluate: Evaluator, target: str, watched: Sequence[str], budget: int,
                 box: PerturbationBox) -> None:
        self.base, self.evaluate, self.target, self.watched = base, evaluate, target, list(watched)
        self.budget, self.half = budget, box.half_widths(base.n_agents)
        self.dim = len(self.half)
        self.values: dict[str, float] = {}  # scenario key -> objective value: a revisited point costs nothing
        self.calls = 0
        self.first_violation: int | None = None
        self.best: dict[str, tuple[float, Scenario, Evaluation]] = {}

    def _scenario(self, x: np.ndarray) -> Scenario | None:
        return valid_scenario(self.base, (2.0 * np.asarray(x, float) - 1.0) * self.half)

    def valid(self, x: np.ndarray) -> bool:
        return self._scenario(x) is not None

    def repaired(self, x: np.ndarray) -> Scenario:
        """The scenario at ``x``, or at the farthest valid point toward the base (the cube's centre)."""
        scenario = self._scenario(x)
        if scenario is not None:
            return scenario
        centre = np.full(self.dim, 0.5)
        lo, hi, found = 0.0, 1.0, self.base
        for _ in range(_REPAIR_STEPS):
            mid = 0.5 * (lo + hi)
            candidate = self._scenario(centre + mid * (np.asarray(x, float) - centre))
            if candidate is None:
                hi = mid
            else:
                lo, found = mid, candidate
        return found

    def objective(self, x: np.ndarray) -> float:
        self.calls += 1
        if self.calls > _CALLS_PER_SIMULATION * self.budget:
            raise _BudgetSpent
        scenario = self.repaired(x)
        key = scenario_key(scenario)
        if key not in self.values:
            if len(self.values) >= self.budget:
                raise _BudgetSpent
            self.values[key] = self._simulate(scenario)
        return self.values[key]

    def _simulate(self, scenario: Scenario) -> float:
        evaluation = self.evaluate(scenario, RunPhase.GENERATE)
        for pid in self.watched:
            if pid in evaluation.violated:
                margin = evaluation.margins[pid]
                if pid not in self.best or margin < self.best[pid][0]:
                    self.best[pid] = (margin, scenario, evaluation)
        if self.target in evaluation.violated:
            self.first_violation = len(self.values) + 1
            raise _BudgetSpent  # falsified: stop, as S-TaLiRo does
        value = evaluation.robustness.get(self.target, evaluation.margins.get(self.target, math.nan))
        return float(value) if math.isfinite(value) else _PENALTY

    @property
    def simulations(self) -> int:
        return len(self.values) + (self.first_violation is not None)


def optimizer_search(
    base: Scenario,
    evaluate: Evaluator,
    *,
    property_id: str,
    budget: int,
    seed_value: int,
    optimizer: str = DEFAULT_OPTIMIZER,
    box: PerturbationBox = PerturbationBox(),
    stop_property_ids: Sequence[str] = (),
) -> SearchResult:
    """Minimise ``property_id``'s search robustness with the named optimizer.

    Parameters
    ----------
    base : Scenario
        The scenario whose starts are perturbed (valid, with ``PREMISE_MARGIN``).
    evaluate : Evaluator
        ``evaluate(scenario, phase) -> Evaluation``.
    property_id : str
        The robustness to minimise; its violation ends the search.
    budget : int
        Simulations (distinct scenarios).
    seed_value : int
        Seed of the optimizer's generator.
    optimizer : str
        A name of :data:`.optimizers.OPTIMIZERS`.
    box : PerturbationBox
    stop_property_ids : sequence of str
        Further properties whose violation is also kept as a failure.
    """
    watched = [property_id, *[p for p in stop_property_ids if p != property_id]]
    search = _Search(base, evaluate, property_id, watched, budget, box)
    try:
        make_optimizer(optimizer).run(search, np.random.default_rng(seed_value))
    except _BudgetSpent:
        pass
    note = ""
    if search.calls > _CALLS_PER_SIMULATION * budget:
        note = f"{optimizer} stopped proposing new scenarios after {search.simulations} of {budget} simulations"
    failures = tuple(Failure(pid, search.best[pid][1], search.best[pid][2]) for pid in watched if pid in search.best)
    return SearchResult(failures, note, search.simulations, search.first_violation, _exit(search, budget))


def _exit(search: _Search, budget: int) -> SearchExit:
    """Why the optimizer's search ended."""
    if search.first_violation is not None:
        return SearchExit.VIOLATION
    if search.calls > _CALLS_PER_SIMULATION * budget:
        return SearchExit.STALLED
    return SearchExit.BUDGET if len(search.values) >= budget else SearchExit.EXHAUSTED
