"""A falsification benchmark: each search engine against uniform random sampling, per simulation.

A *problem* is a black box and a property: a controller, a base scenario
whose agents' starts are perturbed within a box (``PerturbationBox``: +-0.1
m, +-0.3 rad per agent, as S-TaLiRo's benchmarks perturb initial
conditions), and the property to violate.  Every engine gets the same
budget of simulations per seed and stops at the first violation; the
figures are, per problem and engine over the seeds: the success rate, the
median number of simulations to the first violation (a seed without one
counts as never: the median is "> budget" when half the seeds fail), the
median number of agents of the counterexample shrunk by deletion
(``falsify.search.engines.shrink``) with the runs the shrink spent and whether it
is 1-minimal (removing any one agent or obstacle loses the violation), and
the median wall time.

Engines: the optimizers of :mod:`falsify.search.engines.optimizers` through the
optimizer engine (``random`` is the baseline), and ``hypothesis``: the
hypothesis engine drawing the same perturbations and targeting the same
graded robustness.

The suite (:func:`problems`) is fixed: seven problems over no-deadlock,
connectivity, safety and continuity, for the CBF-QP and the hierarchical
controller (the OSQP build); docs/search-bench.md gives each one's origin.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from reference import Agent, Box, Circle, Params, Scenario
from reference.json_numbers import json_text
from reference.schemas import SEARCH_BENCH_RUN

from ..controllers import ControllerSpec
from ..errors import FalsifyError
from ..search.engines.optimizer_engine import PerturbationBox, optimizer_search, valid_scenario
from ..search.engines.optimizers import OPTIMIZERS
from ..search.engines.result import Evaluator, RunPhase

__all__ = ["BENCH_ENGINES", "BenchProblem", "BenchRun", "EngineSummary", "problems", "perturbations", "run_one",
           "run_bench", "summarise"]

BENCH_ENGINES = (*OPTIMIZERS, "hypothesis")
SCHEMA = SEARCH_BENCH_RUN


@dataclass(frozen=True)
class BenchProblem:
    """A falsification problem: violate ``property_id`` of ``controller`` near ``base``."""

    name: str
    property_id: str
    controller: ControllerSpec
    base: Scenario
    box: PerturbationBox = PerturbationBox()
    note: str = ""

    @property
    def dim(self) -> int:
        return 3 * self.base.n_agents


def problems() -> tuple[BenchProblem, ...]:
    """The fixed suite (module docstring); each base scenario is valid with the premise margin and does not
    violate its property, and uniform sampling of the box violates it rarely (docs/search-bench.md, the probe)."""
    cbf, hier = ControllerSpec("cbfqp", "osqp"), ControllerSpec("hierarchical", "osqp")
    cbf_previous = ControllerSpec("cbfqp", "osqp", readings={"neighbour_velocity": "previous"})
    hier_previous = ControllerSpec("hierarchical", "osqp", readings={"neighbour_velocity": "previous"})
    p300, p150 = Params(max_steps=300), Params(max_steps=150)
    return (
        BenchProblem("head-on-deadlock", "no-deadlock", cbf, Scenario("head-on", p300, (
            Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0), Agent((2.0, 0.27, math.pi), (0.0, 0.27), 1))),
            note="two agents of two groups swap places head-on, 27 cm off axis: the CBF-QP's symmetric deadlock "
                 "when the perturbation brings them close to the axis"),
        BenchProblem("literal-agent-safety", "safety.agents", cbf_previous, Scenario("head-on-wide", p150, (
            Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0), Agent((2.0, 0.27, math.pi), (0.0, 0.27), 1))),
            note="A11 read literally (the neighbours' previous controls): two agents passing head-on 27 cm apart "
                 "can each count on the other's last move and collide"),
        BenchProblem("literal-box-connectivity", "connectivity.proximity", hier_previous, Scenario("box", p300, (
            Agent((0.0, 0.0, 0.0), (3.0, 0.0), 0), Agent((0.0, 0.5, 0.0), (3.0, 0.5), 0),
            Agent((0.0, -0.5, 0.0), (3.0, -0.5), 0)), (Box((1.2, -0.3), (1.8, 0.3)),)),
            note="a group of three passes a box that splits it; under A11 previous a pair can leave R_s"),
        BenchProblem("disc-ahead-deadlock", "no-deadlock", hier, Scenario("disc-ahead", p300, (
            Agent((-1.0, 0.0, 0.0), (1.5, 0.0), 0), Agent((-1.0, 0.4, 0.0), (1.5, 0.4), 0),
            Agent((-1.0, -0.4, 0.0), (1.5, -0.4), 0)), (Circle((0.3, 0.0), 0.2),)),
            note="the paper's Fig. 2: a group heading at a disc, which the planner claims to resolve"),
        BenchProblem("disc-continuity", "continuity", cbf, Scenario("disc-pair", p150, (
            Agent((0.0, 0.0, 0.0), (2.0, 0.0), 0), Agent((0.0, 0.6, 0.0), (2.0, 0.6), 0)),
            (Circle((1.0, 0.3), 0.15),)),
            note="Theorem 1: the QP solution is continuous in the state; a pair passes a disc between them"),
        BenchProblem("literal-obstacle-safety", "safety.obstacles",
                     ControllerSpec("hierarchical", "osqp", readings={"neighbour_velocity": "previous",
                                                                       "alpha_bounds": "free"}),
                     Scenario("box-pair", p150, (Agent((0.0, 0.0, 0.0), (2.5, 0.0), 0),
                                                 Agent((0.0, 0.5, 0.0), (2.5, 0.5), 0)),
                              (Box((1.0, 0.1), (1.4, 0.4)),)),
                     note="the readings that break obstacle safety (A11 neighbour velocity, A7 free alphas)"),
        BenchProblem("literal-groups-safety", "safety.agents", hier_previous, Scenario("crossing-groups", p150, (
            Agent((0.0, 0.0, 0.0), (2.4, 0.0), 0), Agent((0.0, 0.4, 0.0), (2.4, 0.4), 0),
            Agent((2.4, 0.69, math.pi), (0.0, 0.69), 1), Agent((2.4, 1.09, math.pi), (0.0, 1.09), 1))),
            note="two groups of two pass each other, their nearest members 29 cm apart; under A11 previous "
                 "the leader-follower formation can push a pair into contact"),
    )


def perturbations(problem: BenchProblem):
    """A hypothesis strategy of the problem's valid perturbed scenarios (the optimizers' box, drawn by hypothesis)."""
    from hypothesis import assume
    from hypothesis import strategies as st

    half = problem.box.half_widths(problem.base.n_agents)

    @st.composite
    def perturbed(draw) -> Scenario:
        unit = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=len(half), max_size=len(half))))
        scenario = valid_scenario(problem.base, unit * half)
        assume(scenario is not None)
        return scenario

    return perturbed()


@dataclass(frozen=True)
class BenchRun:
    """One engine on one problem for one seed.

    Attributes
    ----------
    first_violation : int or None
        The simulation (1-based) that first violated the property; None within the budget.
    shrunk_agents, shrunk_obstacles : int or None
        Of the counterexample after shrinking by deletion (None without a violation).
    shrink_runs : int
        Simulations the shrink spent (on top of the budget).
    minimal : bool or None
        Whether the shrink ended by itself (1-minimal) rather than on its run limit.
    """

    problem: str
    engine: str
    seed: int
    budget: int
    simulations: int
    first_violation: int | None
    shrunk_agents: int | None = None
    shrunk_obstacles: int | None = None
    shrink_runs: int = 0
    minimal: bool | None = None
    wall_time: float = 0.0

    @property
    def key(self) -> str:
        return f"{self.problem}/{self.engine}/{self.seed}/{self.budget}"

    def to_json(self) -> dict[str, Any]:
        return {"schema": SCHEMA, **{k: getattr(self, k) for k in self.__dataclass_fields__}}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "BenchRun":
        if data.get("schema") != SCHEMA:
            raise FalsifyError(f"search-bench run: schema: expected {SCHEMA!r}, got {data.get('schema')!r}")
        return cls(**{k: data[k] for k in cls.__dataclass_fields__})


class _CachedEvaluator:
    """The problem's black box; a scenario asked twice is simulated once."""

    def __init__(self, problem: BenchProblem, simulate: Callable[[Scenario], Any] | None = None) -> None:
        self.problem = problem
        self.simulate = simulate or self._evaluate
        self.answers: dict[str, Any] = {}

    def _evaluate(self, scenario: Scenario):
        from ..evaluate import evaluate

        return evaluate(scenario, self.problem.controller, property_ids=[self.problem.property_id])

    def __call__(self, scenario: Scenario, phase: RunPhase):
        from ..search.engines.result import scenario_key

        key = scenario_key(scenario)
        if key not in self.answers:
            self.answers[key] = self.simulate(scenario)
        return self.answers[key]


def run_one(problem: BenchProblem, engine: str, seed: int, budget: int,
            simulate: Callable[[Scenario], Any] | None = None) -> BenchRun:
    """One engine on one problem with ``budget`` simulations, then the deletion shrink of its violation.

    ``simulate(scenario) -> Evaluation`` replaces the closed-loop run (tests give a black box).
    """
    from ..search.engines import hypothesis_search
    from ..search.engines.shrink import shrink_by_deletion

    if engine not in BENCH_ENGINES:
        raise FalsifyError(f"unknown engine {engine!r} (known: {', '.join(BENCH_ENGINES)})")
    began = time.perf_counter()
    evaluator: Evaluator = _CachedEvaluator(problem, simulate)
    pid = problem.property_id
    if engine == "hypothesis":
        result = hypothesis_search(perturbations(problem), evaluator, max_examples=budget, seed_value=seed,
                                   property_ids=[pid], shrink=False, stop_at=pid)
    else:
        result = optimizer_search(problem.base, evaluator, property_id=pid, budget=budget, seed_value=seed,
                                  optimizer=engine, box=problem.box)
    failure = next((f for f in result.failures if f.property == pid), None)
    if result.first_violation is None or failure is None:
        return BenchRun(problem.name, engine, seed, budget, result.simulations, None,
                        wall_time=time.perf_counter() - began)
    before = len(evaluator.answers)
    shrunk = shrink_by_deletion(failure, evaluator)
    scenario = shrunk.failure.scenario
    return BenchRun(problem.name, engine, seed, budget, result.simulations, result.first_violation, scenario.n_agents,
                    len(scenario.obstacles), len(evaluator.answers) - before, shrunk.minimal,
                    time.perf_counter() - began)


def _job(task: Mapping[str, Any]) -> dict[str, Any]:
    """A process-pool task: ``run_one`` of a problem of the suite, as JSON."""
    from ..threads import default_one_blas_thread

    default_one_blas_thread()
    problem = {p.name: p for p in problems()}[task["problem"]]
    return run_one(problem, task["engine"], int(task["seed"]), int(task["budget"])).to_json()


def run_bench(names: Sequence[str], engines: Sequence[str], seeds: Sequence[int], budget: int,
              out: str | Path | None = None, *, workers: int = 1,
              on_run: Callable[[BenchRun, int, int], None] | None = None) -> list[BenchRun]:
    """Every problem x engine x seed (resumed from ``out/runs.jsonl``, where each finished run is appended).

    Raises
    ------
    FalsifyError
        For an unknown problem or engine name.
    """
    from ..pool import run_pool

    known = {p.name for p in problems()}
    for name in names:
        if name not in known:
            raise FalsifyError(f"unknown problem {name!r} (known: {', '.join(sorted(known))})")
    for engine in engines:
        if engine not in BENCH_ENGINES:
            raise FalsifyError(f"unknown engine {engine!r} (known: {', '.join(BENCH_ENGINES)})")
    log = None if out is None else Path(out) / "runs.jsonl"
    done: dict[str, BenchRun] = {}
    if log is not None:
        log.parent.mkdir(parents=True, exist_ok=True)
        if log.exists():
            for line in log.read_text(encoding="utf-8").splitlines():
                try:
                    run = BenchRun.from_json(json.loads(line))
                except (ValueError, KeyError, TypeError, FalsifyError):
                    continue  # a line cut by a kill: that run is repeated
                done[run.key] = run
    tasks = {f"{p}/{e}/{s}/{budget}": {"problem": p, "engine": e, "seed": s, "budget": budget}
             for p in names for e in engines for s in seeds}  # keyed as BenchRun.key
    runs: dict[str, BenchRun | None] = {key: done.get(key) for key in tasks}
    pending = [task for key, task in tasks.items() if runs[key] is None]

    def finish(data: dict[str, Any]) -> None:
        run = BenchRun.from_json(data)
        runs[run.key] = run
        if log is not None:
            with log.open("a", encoding="utf-8") as stream:
                stream.write(json_text(run.to_json()) + "\n")
        if on_run is not None:
            on_run(run, sum(r is not None for r in runs.values()), len(runs))

    if workers <= 1:
        for task in pending:
            finish(_job(task))
    else:
        run_pool(_job, pending, workers, finish)
    return [r for r in runs.values() if r is not None]


@dataclass(frozen=True)
class EngineSummary:
    """One engine on one problem over its seeds (module docstring)."""

    problem: str
    engine: str
    seeds: int
    successes: int
    median_first: float
    median_agents: float
    median_shrink_runs: float
    minimal: int
    median_wall: float
    budget: int = 0


def _median(values: Sequence[float]) -> float:
    return float(np.median(values)) if len(values) else math.nan


def summarise(runs: Sequence[BenchRun]) -> list[EngineSummary]:
    """Per problem and engine, in the order first met."""
    groups: dict[tuple[str, str], list[BenchRun]] = {}
    for run in runs:
        groups.setdefault((run.problem, run.engine), []).append(run)
    out = []
    for (problem, engine), group in groups.items():
        found = [r for r in group if r.first_violation is not None]
        firsts = [r.first_violation if r.first_violation is not None else math.inf for r in group]
        out.append(EngineSummary(problem, engine, len(group), len(found), _median(firsts),
                                 _median([r.shrunk_agents for r in found]), _median([r.shrink_runs for r in found]),
                                 sum(bool(r.minimal) for r in found), _median([r.wall_time for r in group]),
                                 max(r.budget for r in group)))
    return out

