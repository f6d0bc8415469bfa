"""Optimizer-guided falsification (as S-TaLiRo does): minimise a property's
robustness margin over continuous perturbations of a base scenario.

The decision vector holds, for every agent, a shift of its start position
(m) and heading (rad); ``scipy.optimize.differential_evolution`` searches the
box of allowed shifts.  A candidate that breaks Problem 1's preconditions
(agents too close, disconnected group) scores a penalty above any valid
margin.  The search stops at the first violation or when the evaluation
budget is spent.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

import reference
from reference import Agent, Scenario, ScenarioError

from ..evaluate import Evaluation
from .result import Evaluator, Failure, RunPhase, SearchResult

__all__ = ["perturb", "optimizer_search"]

_PENALTY = 1e3


class _BudgetSpent(Exception):
    pass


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


def optimizer_search(
    base: Scenario,
    evaluate: Evaluator,
    *,
    property_id: str,
    budget: int,
    seed_value: int,
    max_shift: float = 0.1,
    max_turn: float = 0.3,
    stop_property_ids: Sequence[str] = (),
) -> SearchResult:
    """Minimise ``property_id``'s margin by differential evolution.

    Parameters
    ----------
    base : Scenario
        The scenario whose starts are perturbed.
    evaluate : Evaluator
        ``evaluate(scenario, phase) -> Evaluation``.
    property_id : str
        The margin to minimise.
    budget : int
        Maximum number of evaluations (simulations).
    seed_value : int
        Seed of the optimizer's generator.
    max_shift, max_turn : float
        Bounds on the position (m) and heading (rad) shifts.
    stop_property_ids : sequence of str
        Further properties whose violation is also kept as a failure.
    """
    from scipy.optimize import differential_evolution

    runs = 0
    best: dict[str, tuple[float, Scenario, Evaluation]] = {}
    watched = [property_id, *[p for p in stop_property_ids if p != property_id]]

    def objective(x: np.ndarray) -> float:
        nonlocal runs
        if runs >= budget:
            raise _BudgetSpent
        try:
            scenario = perturb(base, x)
        except ScenarioError:
            return _PENALTY
        evaluation = evaluate(scenario, RunPhase.GENERATE)
        runs += 1
        for pid in watched:
            if pid in evaluation.violated:
                margin = evaluation.margins[pid]
                if pid not in best or margin < best[pid][0]:
                    best[pid] = (margin, scenario, evaluation)
        margin = evaluation.margins.get(property_id, math.nan)
        if property_id in evaluation.violated:
            raise _BudgetSpent  # falsified: stop, as S-TaLiRo does
        return float(margin) if math.isfinite(margin) else _PENALTY

    bounds = [(-max_shift, max_shift), (-max_shift, max_shift), (-max_turn, max_turn)] * base.n_agents
    note = ""
    try:
        objective(np.zeros(3 * base.n_agents))  # the unperturbed scenario first
        differential_evolution(
            objective, bounds, seed=np.random.default_rng(seed_value), maxiter=10_000, popsize=1,
            init="latinhypercube", polish=False, tol=0.0, atol=0.0, updating="immediate",
        )
        note = "optimizer converged before the budget was spent"
    except _BudgetSpent:
        pass
    failures = tuple(Failure(pid, best[pid][1], best[pid][2]) for pid in watched if pid in best)
    return SearchResult(failures, note)
