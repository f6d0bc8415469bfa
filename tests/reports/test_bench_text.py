"""The text of ``falsify bench`` (reports.bench_text) from its records."""

from __future__ import annotations

import math

from falsify.experiments import bench, throughput
from reports.bench_text import render_bench


def _render(result: bench.BenchResult) -> str:
    return render_bench(result, paper_table=bench.PAPER_TABLE_I, campaign=throughput.CAMPAIGN)


def test_the_throughput_lines_compare_each_path_with_the_numpy_one():
    rates = (throughput.Throughput("osqp", 6, 30.0, 31.0, 1800), throughput.Throughput("osqp-numpy", 6, 60.0, 61.0, 1800))
    text = _render(bench.BenchResult(bench.machine(), (), (), throughput=rates, compile_seconds=2.25))
    assert "compiled kernel ready in 2.2 s before the loops" in text
    lines = text.splitlines()
    at = next(k for k, line in enumerate(lines) if line.startswith("campaign throughput: hierarchical, 10-agent grids, "
                                                                       "300 steps"))
    assert lines[at + 1].split() == ["osqp", "6", "scenarios", "1800", "steps", "30.0", "s", "cpu", "12.0", "per",
                                     "minute", "x2.00"]
    assert lines[at + 2].split()[-4:] == ["6.0", "per", "minute", "x1.00"]


def _loop(solver: str, qp: float, step: float, **extra) -> bench.LoopResult:
    t = bench.QPTiming(qp, 2 * qp, 10)
    s = bench.QPTiming(step, 2 * step, 5)
    return bench.LoopResult("apartment", "cbfqp", solver, 5, 5, t, s, t, s, **extra)


def test_a_loop_table_per_scenario_and_controller_with_ratios_to_cvxpy_and_table_i():
    loops = (_loop("cvxpy", 4e-3, 5e-3, statuses={"optimal": 10}),
             _loop("osqp", 1e-4, 5e-4, statuses={"optimal": 10}, hot_started=7, recovered=1))
    scaling = (bench.ScalingResult(24, 3, 4, bench.QPTiming(2e-4, 3e-4, 3), bench.QPTiming(5e-5, 6e-5, 72),
                                   bench.QPTiming(2e-4, 3e-4, 3), 2.5),)
    machine = {"nproc": 2, "cpu": "test cpu", "load_average": None, "python": "3", "versions": {"numpy": "2"}}
    lines = _render(bench.BenchResult(machine, loops, scaling)).splitlines()
    assert lines[0] == "machine: 2 cores, test cpu, load average None, Python 3, numpy 2"
    assert not any(line.startswith("compiled kernel") for line in lines)
    assert "apartment (5 agents), controller cbfqp; paper Table I: 9200 us per agent-step (CBF-QP)" in lines
    osqp = next(line for line in lines if line.strip().startswith("osqp "))
    assert osqp.split()[:5] == ["osqp", "5", "100", "200", "100"] and osqp.split()[5] == "40.0"
    assert osqp.endswith("optimal 10 (hot-started 7) (recovered 1)")
    assert lines[-1].split() == ["24", "3", "4", "2.5", "50", "200", "300", "200", "1.00"]


def test_a_scenario_outside_table_i_has_no_paper_time():
    loop = bench.LoopResult("grid-4", "cbfqp", "osqp", 4, 1, *(bench.QPTiming(math.nan, math.nan, 0),) * 4)
    text = _render(bench.BenchResult(bench.machine(), (loop,), ()))
    assert "grid-4 (4 agents), controller cbfqp; paper Table I: nan us per agent-step (CBF-QP)" in text
