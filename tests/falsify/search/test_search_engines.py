"""The engines' accounting and shrinking, on black boxes whose answers the tests choose.

The evaluators here simulate nothing: they answer from the scenario's
geometry, so that the number of simulations, the validity of what is
simulated and the shrunk result can be checked exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from reference import Agent, Circle, Params, Scenario
from reference.scenario import premise_slack

from falsify.evaluate import Evaluation
from falsify.premises import PREMISE_MARGIN
from falsify.search.engines import hypothesis_search, optimizer_search
from falsify.search.engines import staliro_peers
from falsify.search.engines.optimizer_engine import _exit
from falsify.search.engines.optimizers import OPTIMIZERS
from falsify.search.engines.result import Failure, RunPhase, SearchExit
from falsify.search.engines.shrink import shrink_by_deletion
from falsify.search.shard import scenario_key
from falsify.search.strategies import FAMILIES

P = Params()  # d_m = 0.1 m, R_s = 1.7 m
PID = "safety.agents"


def _evaluation(robustness: float) -> Evaluation:
    violated = (PID,) if robustness < 0 else ()
    return Evaluation(margins={PID: robustness}, violated=violated, verdicts=(), steps=1, wall_time=0.0,
                      robustness={PID: robustness})


class _BlackBox:
    """Counts the distinct scenarios it is asked about and what phase asked."""

    def __init__(self, robustness) -> None:
        self.robustness = robustness
        self.asked: list[tuple[str, RunPhase, Scenario]] = []

    def __call__(self, scenario: Scenario, phase: RunPhase) -> Evaluation:
        self.asked.append((scenario_key(scenario), phase, scenario))
        return _evaluation(self.robustness(scenario))

    @property
    def distinct(self) -> int:
        return len({key for key, _, _ in self.asked})


def _row(xs, *, y: float = 0.0, obstacles=()) -> Scenario:
    agents = tuple(Agent((x, y, 0.0), (x, y + 3.0), 0) for x in xs)
    return Scenario("row", P, agents, tuple(obstacles))


# -- the optimizer engine ----------------------------------------------------------------------------------

TIGHT = _row([0.0, 0.25, 0.5])  # 0.25 m apart: a shift of 0.1 m can bring two starts within 2 d_m + margin


@pytest.mark.parametrize("optimizer", list(OPTIMIZERS))
def test_the_optimizer_engine_simulates_its_budget_of_valid_distinct_scenarios(optimizer: str) -> None:
    box = _BlackBox(lambda s: 1.0 + float(np.linalg.norm(s.starts[:, :2] - TIGHT.starts[:, :2])))
    result = optimizer_search(TIGHT, box, property_id=PID, budget=40, seed_value=1, optimizer=optimizer)
    assert result.simulations == 40 == box.distinct == len(box.asked)  # nothing asked twice
    assert result.first_violation is None and result.failures == () and result.note == ""
    assert result.exit is SearchExit.BUDGET
    for _, phase, scenario in box.asked:
        assert phase is RunPhase.GENERATE
        assert min(premise_slack(scenario).values()) >= PREMISE_MARGIN - 1e-12
        shift = scenario.starts - TIGHT.starts
        assert np.abs(shift[:, :2]).max() <= 0.1 + 1e-12 and np.abs(shift[:, 2]).max() <= 0.3 + 1e-12


def _first_violations(optimizer: str, robustness, budget: int, seeds=range(5)) -> list[float]:
    found = []
    for seed in seeds:
        box = _BlackBox(robustness)
        result = optimizer_search(TIGHT, box, property_id=PID, budget=budget, seed_value=seed, optimizer=optimizer)
        assert result.simulations == box.distinct <= budget
        if result.first_violation is not None:
            assert result.first_violation == result.simulations  # it stopped there
            assert result.exit is SearchExit.VIOLATION
            (failure,) = result.failures
            assert failure.property == PID and failure.evaluation.robustness[PID] < 0
        found.append(math.inf if result.first_violation is None else result.first_violation)
    return found


# psy-taliro's peers are measured beside ours (docs/search-bench.md), not held to climbing here
@pytest.mark.parametrize("optimizer", [n for n in OPTIMIZERS if n != "random" and n not in staliro_peers.PEERS])
def test_the_optimizer_engine_climbs_the_robustness_and_stops_at_the_violation(optimizer: str) -> None:
    # violated when agent 2's start comes within 2 mm of a corner of its 20 cm box: uniform sampling
    # of agent 2's shift needs about 3,200 draws on average
    corner = TIGHT.starts[2, :2] + [0.09, 0.09]
    robustness = lambda s: float(np.linalg.norm(s.starts[2, :2] - corner)) - 0.002
    climbed = np.median(_first_violations(optimizer, robustness, 600))
    assert climbed < 600
    assert np.median(_first_violations("random", robustness, 600)) == math.inf


def test_an_unknown_optimizer_is_refused_before_any_simulation() -> None:
    box = _BlackBox(lambda s: 1.0)
    with pytest.raises(KeyError, match="unknown optimizer"):
        optimizer_search(TIGHT, box, property_id=PID, budget=5, seed_value=0, optimizer="newton")
    assert box.asked == []


# -- shrinking by deletion ---------------------------------------------------------------------------------

def _has_start(scenario: Scenario, x: float) -> bool:
    return bool(np.any(np.isclose(scenario.starts[:, 0], x)))


def test_shrinking_removes_every_agent_and_obstacle_the_violation_does_not_need() -> None:
    discs = (Circle((0.5, 1.5), 0.2), Circle((1.5, 1.5), 0.2))
    start = _row([0.0, 0.5, 1.0, 1.5, 2.0], obstacles=discs)
    needs = lambda s: _has_start(s, 0.5) and _has_start(s, 1.5) and any(o.center[0] == 1.5 for o in s.obstacles)
    box = _BlackBox(lambda s: -1.0 if needs(s) else 1.0)
    shrunk = shrink_by_deletion(Failure(PID, start, _evaluation(-1.0)), box)
    assert shrunk.minimal
    assert sorted(shrunk.failure.scenario.starts[:, 0]) == [0.5, 1.5] and len(shrunk.failure.scenario.obstacles) == 1
    n = start.n_agents + len(start.obstacles)
    assert shrunk.runs == len(box.asked) <= n * (n + 1) // 2
    assert all(phase is RunPhase.SHRINK for _, phase, _ in box.asked)


def test_shrinking_keeps_an_agent_whose_removal_disconnects_its_group() -> None:
    # 1.6 m hops: without the middle agent the ends are 3.2 m > R_s apart, an invalid scenario
    start = _row([0.0, 1.6, 3.2])
    box = _BlackBox(lambda s: -1.0 if _has_start(s, 0.0) and _has_start(s, 3.2) else 1.0)
    shrunk = shrink_by_deletion(Failure(PID, start, _evaluation(-1.0)), box)
    assert shrunk.minimal and shrunk.failure.scenario.n_agents == 3
    assert len(box.asked) == 2  # only the two removals of an end agent were simulated


def test_shrinking_never_moves_nearer_the_premises_boundary_than_the_margin() -> None:
    # without agent 1 the group needs a 1.69 m hop: valid, but 1 cm from R_s, inside the 2 cm margin
    start = _row([0.0, 0.9, 1.69])
    box = _BlackBox(lambda s: -1.0 if _has_start(s, 0.0) and _has_start(s, 1.69) else 1.0)
    shrunk = shrink_by_deletion(Failure(PID, start, _evaluation(-1.0)), box)
    kept = shrunk.failure.scenario
    assert min(premise_slack(kept).values()) >= PREMISE_MARGIN
    assert kept.n_agents == 3 and shrunk.minimal
    assert len(box.asked) == 2  # the removal of agent 1 was rejected before simulation


def test_a_shrink_out_of_runs_says_it_is_not_minimal() -> None:
    start = _row([0.0, 0.5, 1.0, 1.5, 2.0])
    box = _BlackBox(lambda s: -1.0 if s.n_agents >= 2 else 1.0)
    shrunk = shrink_by_deletion(Failure(PID, start, _evaluation(-1.0)), box, max_runs=2)
    assert not shrunk.minimal and shrunk.runs == 2 == len(box.asked)
    assert shrunk.failure.scenario.n_agents == 3


@pytest.mark.parametrize("first, calls, simulated, exit", [
    (3, 10, 3, SearchExit.VIOLATION), (None, 10_000, 4, SearchExit.STALLED), (None, 12, 10, SearchExit.BUDGET),
    (None, 12, 6, SearchExit.EXHAUSTED)])
def test_the_optimizer_engine_says_why_it_ended(first, calls, simulated, exit) -> None:
    from types import SimpleNamespace

    search = SimpleNamespace(first_violation=first, calls=calls, values=dict.fromkeys(range(simulated), 1.0))
    assert _exit(search, 10) is exit


# -- the hypothesis engine ---------------------------------------------------------------------------------

def test_the_hypothesis_engine_counts_its_budget_in_distinct_simulations() -> None:
    box = _BlackBox(lambda s: 1.0 + s.n_agents)
    result = hypothesis_search(FAMILIES["open-field"](max_steps=5), box, max_examples=25, seed_value=3,
                               property_ids=[PID], shrink=False)
    assert result.simulations == 25 == box.distinct
    assert result.first_violation is None and result.failures == () and result.exit is SearchExit.BUDGET


def test_the_hypothesis_engine_stops_at_the_first_violation_of_its_target() -> None:
    box = _BlackBox(lambda s: -1.0 if s.n_agents >= 3 else 1.0)
    result = hypothesis_search(FAMILIES["open-field"](max_steps=5), box, max_examples=200, seed_value=3,
                               property_ids=[PID], shrink=False, stop_at=PID)
    assert result.first_violation == result.simulations == box.distinct and result.exit is SearchExit.VIOLATION
    keys = list(dict.fromkeys(key for key, _, _ in box.asked))
    last = next(s for key, _, s in box.asked if key == keys[-1])
    assert last.n_agents >= 3 and result.failures[0].scenario.n_agents >= 3
    assert math.isfinite(result.failures[0].evaluation.robustness[PID])


def test_the_hypothesis_engine_climbs_from_the_first_round_where_one_run_samples_blind_for_half_its_budget() -> None:
    """Hypothesis runs its targeting pass at half of a run's max_examples: in rounds of 20 the climb starts
    at the 10th example.  The black box: a pair 0.5 m apart laterally that violates when the perturbation
    closes the gap to under 0.33 m (about 1 % of uniform samples), its robustness the gap's excess."""
    from falsify.controllers import ControllerSpec
    from falsify.experiments.search_bench import BenchProblem, perturbations

    base = Scenario("pair", P, (Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0), Agent((2.0, 0.5, math.pi), (0.0, 0.5), 1)))
    problem = BenchProblem("pair", PID, ControllerSpec("cbfqp", "osqp"), base)

    def gap(scenario: Scenario, phase: RunPhase) -> Evaluation:
        return _evaluation(float(scenario.starts[1, 1] - scenario.starts[0, 1]) - 0.33)

    def firsts(round_examples: int) -> list[float]:
        return [hypothesis_search(perturbations(problem), gap, max_examples=150, seed_value=seed, property_ids=[PID],
                                  shrink=False, stop_at=PID, round_examples=round_examples).first_violation or math.inf
                for seed in range(10)]

    rounds, one_run = firsts(20), firsts(150)
    assert sum(math.isfinite(f) for f in rounds) >= 8 and float(np.median(rounds)) <= 40, rounds
    assert sum(math.isfinite(f) for f in one_run) <= 5, one_run
