"""The text of ``falsify search-bench``: each engine against uniform random sampling, as a table.

Rendering only: the rows are ``falsify.experiments.search_bench.EngineSummary`` records
(one per problem and engine over the seeds).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

__all__ = ["render_search_bench"]


def render_search_bench(rows: Sequence[Any]) -> str:
    """A plain-text table; ratios are to ``random`` on the same problem (lower is better).

    Parameters
    ----------
    rows : sequence of falsify.experiments.search_bench.EngineSummary
        With ``problem``, ``engine``, ``seeds``, ``budget``, ``successes``,
        ``median_first`` (simulations; inf when half the seeds found nothing),
        ``median_agents``, ``median_shrink_runs`` (nan without a shrink),
        ``minimal`` and ``median_wall`` (s).
    """
    baseline = {r.problem: r.median_first for r in rows if r.engine == "random"}
    problem_width = max([len("problem"), *(len(r.problem) for r in rows)])
    engine_width = max([len("engine"), *(len(r.engine) for r in rows)])
    lines = [f"{'problem':<{problem_width}} {'engine':<{engine_width}} {'found':>7} {'median sims':>12} "
             f"{'vs random':>10} {'shrunk agents':>14} {'shrink runs':>12} {'1-minimal':>10} {'wall s':>8}"]
    for r in rows:
        first = f"> {r.budget}" if math.isinf(r.median_first) else f"{r.median_first:g}"
        base = baseline.get(r.problem, math.nan)
        ratio = "-" if r.engine == "random" or not (math.isfinite(base) and math.isfinite(r.median_first)) \
            else f"{r.median_first / base:.2f}"
        agents = "-" if math.isnan(r.median_agents) else f"{r.median_agents:g}"
        runs = "-" if math.isnan(r.median_shrink_runs) else f"{r.median_shrink_runs:g}"
        lines.append(f"{r.problem:<{problem_width}} {r.engine:<{engine_width}} {r.successes:>3}/{r.seeds:<3} "
                     f"{first:>12} {ratio:>10} {agents:>14} {runs:>12} {r.minimal:>4}/{r.successes:<5} "
                     f"{r.median_wall:>8.1f}")
    return "\n".join(lines)
