"""Hypothesis as a falsification engine.

Each generated scenario is simulated and checked; ``hypothesis.target()``
receives the negated search robustness of every property
(``Verdict.robustness``, a distance or a speed that falls before the
violation; hypothesis maximises targets), so generation climbs toward
violations.  The budget counts simulations: hypothesis draws at most
``max_examples`` examples, a scenario it draws twice is answered by the
evaluator's cache and costs nothing, and generation also ends at the first
violation of ``stop_at`` when it is given.

The search runs in passes, so that its result depends on the seed and the
evaluations only -- never on how fast the machine is (hypothesis ends its
generation phase 10 s after a first bug when it reports several):

1. *generation*: ``max_examples`` scenarios, the test never fails, in
   *rounds*: seeded hypothesis runs of ``ROUND_EXAMPLES`` examples each
   (the first seeded ``seed_value``), until the budget is spent.  Below
   1000 examples hypothesis runs its one targeting pass (its hill climbing
   on ``target()``) at half of ``max_examples``: a single run of the whole
   budget would sample blind for half of it, and a round climbs from its
   10th example.  The smallest violating scenario of each property (fewest
   agents, then fewest obstacles, then the earliest) is noted with its round;
2. *one shrink pass per violated property*: that round's seeded run,
   which replays it exactly (the evaluator answers repeated
   scenarios from its cache) until that scenario, which now fails the test;
   hypothesis then shrinks it to a minimal scenario (fewer agents, fewer
   obstacles, rounder numbers), a failure counting only when it is no
   larger than the smallest one so far.

Every run of a shrink pass that is not a replay is a *shrink run* (also the
few new scenarios hypothesis generates between the start and its shrinking).
A shrink pass stops after ``max_shrink_runs`` calls and keeps the last
failure it saw, so that hypothesis's own time limit on shrinking (300 s) is
not what ends it.
"""

from __future__ import annotations

import itertools
import math
from typing import Callable, Sequence

import numpy as np

import reference

from ...evaluate import Evaluation
from ..seeded import without_local_constants
from .result import Evaluator, Failure, RunPhase, SearchExit, SearchResult, scenario_key

__all__ = ["PropertyViolation", "hypothesis_search", "MAX_SHRINK_RUNS", "ROUND_EXAMPLES"]

_TARGET_CLIP = 1e6
MAX_SHRINK_RUNS = 60
"""Calls of one shrink pass after its failure is found (per property and shard)."""
ROUND_EXAMPLES = 20
"""Examples per round of the generation (module docstring).  In the falsification benchmark
(docs/search-bench.md) one run of 150 found literal-agent-safety in 8 of 10 seeds at a median of
79.5 simulations; rounds of 20 find it in 10 of 10 at a median of 14."""


def _round_seed(seed_value: int, round_index: int) -> int:
    """The hypothesis seed of a round: ``seed_value`` for the first, so that a budget of one round
    draws what a single run did; derived ones after it, distinct from other searches' first rounds."""
    if round_index == 0:
        return seed_value
    return int(np.random.SeedSequence([seed_value, round_index]).generate_state(1)[0])


class PropertyViolation(Exception):
    """Raised inside a shrink pass when a run violates the property it shrinks."""

    def __init__(self, property_id: str, scenario: reference.Scenario, evaluation: Evaluation) -> None:
        super().__init__(f"{property_id} violated (margin {evaluation.margins.get(property_id)})")
        self.property_id = property_id
        self.scenario = scenario
        self.evaluation = evaluation


class _ShrinkCapReached(BaseException):
    """Ends a shrink pass early (a BaseException, so that hypothesis lets it through)."""


class _GenerationOver(BaseException):
    """Ends generation: the simulation budget is spent, or ``stop_at`` is violated."""


def _run_hypothesis(strategy, body: Callable[[reference.Scenario], None], *, max_examples: int, seed_value: int,
                    shrink: bool) -> str:
    """Run ``body`` as a seeded hypothesis test; returns a note ('' or why generation fell short)."""
    from hypothesis import HealthCheck, Phase, Verbosity, given, seed, settings
    from hypothesis.errors import Unsatisfiable

    phases = [Phase.generate, Phase.target] + ([Phase.shrink] if shrink else [])

    @settings(max_examples=max_examples, database=None, deadline=None, derandomize=False, phases=phases,
              suppress_health_check=list(HealthCheck), report_multiple_bugs=False, verbosity=Verbosity.quiet,
              print_blob=False)
    @seed(seed_value)
    @given(strategy)
    def probe(scenario: reference.Scenario) -> None:
        body(scenario)

    try:
        with without_local_constants():
            probe()
    except Unsatisfiable as exc:
        return f"unsatisfiable: {exc}"
    return ""


def _target(evaluation: Evaluation, priority: Sequence[str]) -> None:
    from hypothesis import target

    for pid in priority:
        value = evaluation.robustness.get(pid, evaluation.margins.get(pid))
        if value is not None and not math.isnan(value):
            target(-max(-_TARGET_CLIP, min(_TARGET_CLIP, value)), label=pid)


def _size(scenario: reference.Scenario) -> tuple[int, int]:
    return scenario.n_agents, len(scenario.obstacles)


def _shrink(strategy, evaluate: Evaluator, start: Failure, priority: Sequence[str], *, max_examples: int,
            seed_value: int, max_shrink_runs: int) -> Failure | None:
    """One shrink pass from ``start`` (module docstring); None if the replay never reaches it."""
    pid = start.property
    found: Failure | None = None
    calls = 0

    def body(scenario: reference.Scenario) -> None:
        nonlocal found, calls
        if found is not None:
            if calls >= max_shrink_runs:
                raise _ShrinkCapReached
            calls += 1
        evaluation = evaluate(scenario, RunPhase.SHRINK)
        _target(evaluation, priority)
        if pid not in evaluation.violated:
            return
        # Before the start: nothing fails, as in the first pass.  After it, only
        # scenarios no larger than the smallest failure so far: hypothesis goes on
        # generating for a while before it shrinks, and must not wander to bigger ones.
        if scenario == start.scenario if found is None else _size(scenario) <= _size(found.scenario):
            found = Failure(pid, scenario, evaluation)
            raise PropertyViolation(pid, scenario, evaluation)

    try:
        _run_hypothesis(strategy, body, max_examples=max_examples, seed_value=seed_value, shrink=True)
    except PropertyViolation as minimal:
        return Failure(pid, minimal.scenario, minimal.evaluation)
    except _ShrinkCapReached:
        return found
    return None


def hypothesis_search(
    strategy,
    evaluate: Evaluator,
    *,
    max_examples: int,
    seed_value: int,
    property_ids: Sequence[str],
    shrink: bool = True,
    max_shrink_runs: int = MAX_SHRINK_RUNS,
    stop_at: str | None = None,
    round_examples: int = ROUND_EXAMPLES,
) -> SearchResult:
    """Generate ``max_examples`` scenarios, then shrink each violated property's smallest failure.

    Parameters
    ----------
    strategy : SearchStrategy of Scenario
    evaluate : Evaluator
        ``evaluate(scenario, phase) -> Evaluation``; it must answer a repeated
        scenario as it did the first time (the shrink passes replay).
    max_examples : int
        Simulations of the generation (shrinking runs come on top).
    seed_value : int
        Hypothesis seed; with the database disabled the search is
        deterministic for a deterministic evaluator.
    property_ids : sequence of str
        Properties that count as failures, in priority order.
    shrink : bool
        Whether to minimise the failures (else each is its smallest generated violating scenario).
    max_shrink_runs : int
    stop_at : str, optional
        End generation at the first violation of this property.
    round_examples : int
        Examples per round of the generation (module docstring).

    Returns
    -------
    SearchResult
        One failure per violated property, in priority order.
    """
    priority = list(property_ids)
    smallest: dict[str, tuple[Failure, int]] = {}  # with the round that found it
    seen: set[str] = set()
    first: list[int] = []
    # hypothesis sizes its examples by its progress through a run's max_examples: a larger setting cut
    # short would draw other (smaller) scenarios than a round of this size
    round_size = min(round_examples, max_examples)
    round_index = 0

    def generate(scenario: reference.Scenario) -> None:
        key = scenario_key(scenario)
        if key not in seen and len(seen) >= max_examples:
            raise _GenerationOver
        seen.add(key)
        evaluation = evaluate(scenario, RunPhase.GENERATE)
        _target(evaluation, priority)
        for pid in priority:
            if pid in evaluation.violated and (pid not in smallest or _size(scenario) < _size(smallest[pid][0].scenario)):
                smallest[pid] = (Failure(pid, scenario, evaluation), round_index)
        if stop_at is not None and stop_at in evaluation.violated:
            first.append(len(seen))
            raise _GenerationOver

    note = ""
    try:
        for round_index in itertools.count():
            before = len(seen)
            note = _run_hypothesis(strategy, generate, max_examples=round_size,
                                   seed_value=_round_seed(seed_value, round_index), shrink=False)
            if note or len(seen) == before or len(seen) >= max_examples:
                break  # unsatisfiable, or nothing new to draw, or the budget spent
    except _GenerationOver:
        note = ""
    failures = []
    for pid in (p for p in priority if p in smallest):
        found, found_round = smallest[pid]
        shrunk = None
        if shrink:
            shrunk = _shrink(strategy, evaluate, found, priority, max_examples=round_size,
                             seed_value=_round_seed(seed_value, found_round), max_shrink_runs=max_shrink_runs)
        failures.append(shrunk or found)
    return SearchResult(tuple(failures), note, len(seen), first[0] if first else None,
                        SearchExit.VIOLATION if first else SearchExit.UNSATISFIABLE if note
                        else SearchExit.BUDGET if len(seen) >= max_examples else SearchExit.EXHAUSTED)
