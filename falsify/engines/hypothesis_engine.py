"""Hypothesis as a falsification engine.

Each generated scenario is simulated and checked; ``hypothesis.target()``
receives the negated margin of every property (hypothesis maximises
targets), so generation climbs toward violations.  A violation raises an
exception whose *type* is specific to the property, so that hypothesis
tracks each violated property as a distinct bug and shrinks each one to a
minimal scenario (fewer agents, fewer obstacles, rounder numbers).
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

from hypothesis import HealthCheck, Phase, Verbosity, given, seed, settings, target
from hypothesis import strategies as st
from hypothesis.errors import Unsatisfiable

import reference

from ..evaluate import Evaluation
from .result import Failure, RunRecord, SearchResult

__all__ = ["PropertyViolation", "hypothesis_search"]

_TARGET_CLIP = 1e6


class PropertyViolation(Exception):
    """Raised inside the hypothesis test when a run violates a property."""

    property_id = ""

    def __init__(self, scenario: reference.Scenario, evaluation: Evaluation) -> None:
        super().__init__(f"{self.property_id} violated (margin {evaluation.margins.get(self.property_id)})")
        self.scenario = scenario
        self.evaluation = evaluation


_VIOLATION_TYPES: dict[str, type[PropertyViolation]] = {}


def _violation_type(property_id: str) -> type[PropertyViolation]:
    if property_id not in _VIOLATION_TYPES:
        name = "Violation_" + "".join(c if c.isalnum() else "_" for c in property_id)
        _VIOLATION_TYPES[property_id] = type(name, (PropertyViolation,), {"property_id": property_id})
    return _VIOLATION_TYPES[property_id]


def _leaves(exc: BaseException) -> list[BaseException]:
    if isinstance(exc, BaseExceptionGroup):
        return [leaf for sub in exc.exceptions for leaf in _leaves(sub)]
    return [exc]


def hypothesis_search(
    strategy: st.SearchStrategy[reference.Scenario],
    evaluator: Callable[[reference.Scenario], Evaluation],
    *,
    family: str,
    max_examples: int,
    seed_value: int,
    property_ids: Sequence[str],
    shrink: bool = True,
    on_run: Callable[[RunRecord], None] | None = None,
) -> SearchResult:
    """Generate, target and shrink scenarios until ``max_examples`` are tried.

    Parameters
    ----------
    strategy : SearchStrategy of Scenario
    evaluator : callable
        ``evaluator(scenario) -> Evaluation`` (simulate and check).
    family : str
        Recorded with every run.
    max_examples : int
        Generated scenarios (shrinking runs come on top).
    seed_value : int
        Hypothesis seed; with the database disabled the search is
        deterministic for a deterministic evaluator.
    property_ids : sequence of str
        Properties that count as failures (in priority order when a run
        violates several).
    shrink : bool
        Whether to minimise the failures.

    Returns
    -------
    SearchResult
        Every run, and one failure per violated property (its minimal example).
    """
    runs: list[RunRecord] = []
    priority = list(property_ids)
    phases = [Phase.explicit, Phase.reuse, Phase.generate, Phase.target] + ([Phase.shrink] if shrink else [])

    @settings(
        max_examples=max_examples, database=None, deadline=None, derandomize=False, phases=phases,
        suppress_health_check=list(HealthCheck), report_multiple_bugs=True, verbosity=Verbosity.quiet,
        print_blob=False,
    )
    @seed(seed_value)
    @given(strategy)
    def probe(scenario: reference.Scenario) -> None:
        evaluation = evaluator(scenario)
        record = RunRecord.of(family, scenario, evaluation)
        runs.append(record)
        if on_run is not None:
            on_run(record)
        for pid in priority:
            margin = evaluation.margins.get(pid)
            if margin is not None and not math.isnan(margin):
                target(-max(-_TARGET_CLIP, min(_TARGET_CLIP, margin)), label=pid)
        for pid in priority:
            if pid in evaluation.violated:
                raise _violation_type(pid)(scenario, evaluation)

    failures: dict[str, Failure] = {}
    note = ""
    try:
        probe()
    except Unsatisfiable as exc:
        note = f"unsatisfiable: {exc}"
    except BaseException as exc:  # noqa: BLE001 - sorted below; anything else is re-raised
        leaves = _leaves(exc)
        others = [e for e in leaves if not isinstance(e, PropertyViolation)]
        if others:
            raise others[0]
        for leaf in leaves:
            assert isinstance(leaf, PropertyViolation)
            failures.setdefault(leaf.property_id, Failure(leaf.property_id, leaf.scenario, leaf.evaluation))
    ordered = tuple(failures[p] for p in priority if p in failures)
    return SearchResult(tuple(runs), ordered, note)
