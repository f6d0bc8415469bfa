"""The search-bench table: ratios to random, missed seeds as never, columns aligned whatever the names."""

from __future__ import annotations

import math
from types import SimpleNamespace

from reports.search_bench_text import render_search_bench


def _row(engine: str, median_first: float, successes: int = 10, **kw) -> SimpleNamespace:
    fields = dict(problem="literal-obstacle-safety", engine=engine, seeds=10, budget=150, successes=successes,
                  median_first=median_first, median_agents=2.0, median_shrink_runs=3.0, minimal=successes,
                  median_wall=12.5)
    return SimpleNamespace(**{**fields, **kw})


def test_the_ratio_is_to_random_on_the_same_problem_and_a_missed_median_reads_over_the_budget() -> None:
    lines = render_search_bench([_row("random", 26.5), _row("cma", 13.0), _row("de", math.inf, successes=4,
                                                                                median_agents=math.nan,
                                                                                median_shrink_runs=math.nan)]).splitlines()
    assert lines[1].split()[4] == "-" and lines[2].split()[4] == "0.49"
    cells = lines[3].split()
    assert cells[2:6] == ["4/10", ">", "150", "-"] and cells[6:8] == ["-", "-"]


def test_columns_stay_aligned_with_a_long_engine_name() -> None:
    lines = render_search_bench([_row("random", 26.5), _row("staliro-annealing", 48.0, successes=9)]).splitlines()
    found = [line.index("/") for line in lines[1:]]
    assert len(set(found)) == 1
    assert len({len(line) for line in lines}) == 1
