"""The falsification benchmark: its suite, one run's accounting, resumption, the table."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from falsify.controllers import ControllerSpec
from falsify.evaluate import Evaluation
from falsify.experiments import search_bench
from falsify.experiments.search_bench import BenchProblem, BenchRun, problems, run_bench, run_one, summarise
from falsify.premises import PREMISE_MARGIN, least_slack
from reports.search_bench_text import render_search_bench
from reference import Agent, Box, Params, Scenario

FALSIFY = [sys.executable, "-m", "falsify"]


def test_the_suite_has_seven_valid_problems_over_four_property_families_and_both_controllers() -> None:
    suite = problems()
    assert len(suite) == 7 and len({p.name for p in suite}) == 7
    assert {p.property_id.split(".")[0] for p in suite} == {"no-deadlock", "connectivity", "safety", "continuity"}
    assert {p.controller.kind for p in suite} == {"cbfqp", "hierarchical"}
    for problem in suite:
        assert least_slack(problem.base) >= PREMISE_MARGIN, problem.name


def test_no_base_scenario_violates_its_property() -> None:
    """A search must move away from the base to find a violation (the first
    hypothesis example is the base itself)."""
    from falsify.evaluate import evaluate

    for problem in problems():
        run = evaluate(problem.base, problem.controller, property_ids=[problem.property_id])
        assert problem.property_id not in run.violated and run.robustness[problem.property_id] > 0, problem.name


def _doorway() -> BenchProblem:
    """Two agents crossing through a doorway between two walls."""
    return BenchProblem("doorway", "no-deadlock", ControllerSpec("cbfqp", "osqp"), Scenario("doorway", Params(), (
        Agent((0.0, 0.3, 0.0), (2.5, -0.3), 0), Agent((0.0, -0.3, 0.0), (2.5, 0.3), 0)),
        (Box((1.0, 0.55), (1.2, 2.0)), Box((1.0, -2.0), (1.2, -0.55)))))


def _box_problem():
    """The doorway's geometry with a black box: violated when agent 0 starts within 3 cm of a corner
    of its box while another agent is there too; the walls do not matter."""
    problem = _doorway()
    corner = problem.base.starts[0, :2] + [0.09, -0.09]  # 0.41 m or more from agent 1's box

    def simulate(scenario):
        near = float(np.linalg.norm(scenario.starts[:, :2] - corner, axis=1).min()) - 0.03
        value = near if scenario.n_agents >= 2 else 1.0
        pid = problem.property_id
        return Evaluation(margins={pid: value}, violated=(pid,) if value < 0 else (), verdicts=(), steps=1,
                          wall_time=0.0, robustness={pid: value})

    return problem, simulate


@pytest.mark.parametrize("engine", ["de", "hypothesis"])
def test_one_run_counts_its_simulations_and_shrinks_its_violation(engine: str) -> None:
    problem, simulate = _box_problem()
    run = run_one(problem, engine, seed=0, budget=300, simulate=simulate)
    assert run.first_violation is not None and run.first_violation == run.simulations <= 300
    # both walls go, both agents stay: three passes of two agent removals, two of them ending on a wall's
    assert (run.shrunk_agents, run.shrunk_obstacles, run.minimal) == (2, 0, True)
    assert run.shrink_runs == 2 + 1 + 2 + 1 + 2


def test_a_run_without_a_violation_spends_its_whole_budget() -> None:
    problem, _ = _box_problem()
    flat = lambda s: Evaluation(margins={problem.property_id: 1.0}, violated=(), verdicts=(), steps=1,
                                wall_time=0.0, robustness={problem.property_id: 1.0})
    run = run_one(problem, "random", seed=0, budget=25, simulate=flat)
    assert (run.simulations, run.first_violation, run.shrunk_agents, run.shrink_runs) == (25, None, None, 0)


def test_an_interrupted_bench_resumes_and_repeats_only_the_unfinished_runs(tmp_path, monkeypatch) -> None:
    calls = []

    def job(task):
        calls.append((task["problem"], task["engine"], task["seed"]))
        return BenchRun(task["problem"], task["engine"], task["seed"], task["budget"], 7, 7, 2, 0, 3, True).to_json()

    monkeypatch.setattr(search_bench, "_job", job)
    names = [p.name for p in problems()[:2]]
    first = run_bench(names, ["random", "de"], range(2), 7, tmp_path)
    assert len(first) == len(calls) == 8
    log = tmp_path / "runs.jsonl"
    lines = log.read_text().splitlines()
    log.write_text("\n".join(lines[:5]) + "\n" + lines[5][:20])  # a kill cut the sixth line
    calls.clear()
    again = run_bench(names, ["random", "de"], range(2), 7, tmp_path)
    assert len(calls) == 3 and len(again) == 8
    assert {r.key for r in again} == {r.key for r in first}


def test_an_unknown_problem_or_engine_is_refused() -> None:
    with pytest.raises(search_bench.FalsifyError, match="unknown problem 'nowhere'"):
        run_bench(["nowhere"], ["random"], [0], 5)
    with pytest.raises(search_bench.FalsifyError, match="unknown engine 'newton'"):
        run_bench([problems()[0].name], ["newton"], [0], 5)


def test_the_summary_takes_medians_with_missed_seeds_as_never() -> None:
    base = BenchRun("p", "random", 0, 100, 100, None)
    runs = [base, replace(base, seed=1, simulations=40, first_violation=40, shrunk_agents=3, shrink_runs=5, minimal=True),
            replace(base, seed=2),
            replace(base, engine="de", simulations=10, first_violation=10, shrunk_agents=2, shrink_runs=4, minimal=True),
            replace(base, engine="de", seed=1, simulations=20, first_violation=20, shrunk_agents=2, shrink_runs=6,
                    minimal=False),
            replace(base, engine="de", seed=2, simulations=30, first_violation=30, shrunk_agents=4, shrink_runs=8,
                    minimal=True)]
    random, de = summarise(runs)
    assert (random.successes, random.seeds, random.median_first) == (1, 3, math.inf)
    assert (de.successes, de.median_first, de.median_agents, de.median_shrink_runs, de.minimal) == (3, 20, 2, 6, 2)
    table = render_search_bench([random, de])
    assert "> 100" in table.splitlines()[1] and "1/3" in table.splitlines()[1]
    assert "3/3" in table.splitlines()[2] and "2/3" in table.splitlines()[2]


def test_bad_usage_is_exit_2(tmp_path) -> None:
    result = subprocess.run([*FALSIFY, "search-bench", "--budget", "0", "--quiet"], capture_output=True, text=True)
    assert result.returncode == 2 and "--budget: expected a positive integer, got 0" in result.stderr
    result = subprocess.run([*FALSIFY, "search-bench", "--problem", "nowhere"], capture_output=True, text=True)
    assert result.returncode == 2 and "invalid choice: 'nowhere'" in result.stderr


@pytest.mark.slow
def test_a_real_run_of_one_problem_writes_its_runs_and_summary(tmp_path) -> None:
    out = tmp_path / "bench"
    result = subprocess.run([*FALSIFY, "search-bench", "--problem", "literal-obstacle-safety", "--engine", "de",
                             "--budget", "4", "--seeds", "1", "--workers", "1", "--out", str(out), "--quiet"],
                            capture_output=True, text=True, timeout=1800)
    assert result.returncode == 0, result.stderr
    runs = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert sorted(r["engine"] for r in runs) == ["de", "random"]
    for run in runs:
        assert 1 <= run["simulations"] <= 4
        assert run["first_violation"] is None or run["first_violation"] == run["simulations"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["budget"] == 4 and len(summary["rows"]) == 2
