"""Write the ``falsify paper`` comparison: Markdown table, JSON and CSV.

Files in the output directory: ``paper.md`` (the table, the outcome
definitions and the caps), ``paper.json`` (configuration, environment and
one record per run, :data:`falsify.paper.RESULT_COLUMNS`), ``paper.csv``
(the same records, one row each).
"""

from __future__ import annotations

import csv
import json
import os
import platform
from pathlib import Path
from typing import Any, Sequence

import casadi

import reference

from .outcomes import Outcome
from .paper import RESULT_COLUMNS, PaperConfig, RunResult

__all__ = ["TABLE_COLUMNS", "write_report", "markdown_table", "environment"]

TABLE_COLUMNS = (
    "scenario", "method", "outcome", "steps", "time to completion (s)", "at goal", "agent margin (m)",
    "obstacle margin (m)", "connectivity margin (m)", "min lambda2", "s / agent-step", "CPU s / agent-step",
    "Table I (s)", "ratio to Table I", "MPC failed steps / QP fallbacks", "cap / stop",
)
"""Columns of the Markdown table in ``paper.md``."""


def _num(value: float | None, fmt: str = ".3g") -> str:
    return "-" if value is None else format(value, fmt)


def _cap(r: RunResult) -> str:
    parts = []
    if r.step_cap is not None:
        parts.append(f"{r.step_cap} steps")
    if r.wall_cap is not None:
        parts.append(f"{r.wall_cap:g} s wall")
    text = "cap " + ", ".join(parts) if parts else "none"
    if r.stop_reason:
        text += f"; stopped: {r.stop_reason}"
    return text


def markdown_table(results: Sequence[RunResult]) -> str:
    """The comparison as a Markdown table (one row per run)."""
    lines = ["| " + " | ".join(TABLE_COLUMNS) + " |", "|" + "---|" * len(TABLE_COLUMNS)]
    for r in results:
        if r.outcome in (Outcome.UNAVAILABLE, Outcome.ERROR):
            cells = [r.scenario, r.label, f"**{r.outcome.value}**: {r.note}"] + ["-"] * 9 + [
                _num(r.paper_s_per_agent_step), "-", "-", _cap(r)]
        else:
            ratio = None
            if r.s_per_agent_step is not None and r.paper_s_per_agent_step:
                ratio = r.s_per_agent_step / r.paper_s_per_agent_step
            cells = [
                r.scenario, r.label, r.outcome.value, str(r.steps), _num(r.completion_time, "g"),
                f"{r.agents_at_goal}/{r.agents}", _num(r.margin_agents, ".4f"), _num(r.margin_obstacles, ".4f"),
                _num(r.margin_connectivity, ".4f"), _num(r.min_lambda2), _num(r.s_per_agent_step),
                _num(r.cpu_s_per_agent_step), _num(r.paper_s_per_agent_step), _num(ratio, ".2g"),
                str(r.solver_failures), _cap(r),
            ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def environment() -> dict[str, Any]:
    """Tool versions and core count recorded with the results (no paths)."""
    return {
        "suite": reference.__version__,
        "python": platform.python_version(),
        "casadi": casadi.__version__,
        "machine": platform.machine(),
        "processor": platform.processor() or None,
        "cpu_count": os.cpu_count(),
    }


_DEFINITIONS = """\
Outcomes, from the trace at the samples (the first that applies):
**collided** some sample has two agents closer than 2 d_m or an agent closer than d_m to an obstacle, by more than 1 nm (the properties' safety_slack);
**disconnected** some sample has a group whose proximity graph (edges <= R_s) is disconnected;
**completed** every agent within goal_tolerance of its goal at the last sample;
**deadlocked** not completed and the mean speed sum_i |v_i| / N stayed below u_min over the last
{window} steps (such runs are stopped there);
**capped** stopped by the run's step or wall-time cap first; **timed out** ran params.max_steps.

Margins are the smallest over all samples (negative = violated): agent margin min ||p_i - p_j|| - 2 d_m,
obstacle margin min dist(p_i, O) - d_m, connectivity margin R_s minus the longest minimum-spanning-tree
edge of any group. Times are the controller's mean wall time (and process CPU time) per agent and step;
Table I is the paper's (Intel Xeon Platinum 8260 at 2.4 GHz, MPC with SNOPT); ours is CasADi + IPOPT
(MUMPS). MPC times are for the whole centralized solve divided by N. Wall times on a shared machine
include waiting for the CPU: compare the CPU column when the machine was loaded.
"""


def write_report(results: Sequence[RunResult], config: PaperConfig, out: Path, *, wall_time: float) -> dict[str, Path]:
    """Write ``paper.md``, ``paper.json`` and ``paper.csv`` into ``out``.

    Parameters
    ----------
    results : sequence of RunResult
    config : PaperConfig
    out : Path
        Created if missing.
    wall_time : float
        Wall time of the whole command (s).

    Returns
    -------
    dict of str to Path
        ``{"markdown": ..., "json": ..., "csv": ...}``.
    """
    out.mkdir(parents=True, exist_ok=True)
    records = [r.to_json() for r in results]
    paths = {"markdown": out / "paper.md", "json": out / "paper.json", "csv": out / "paper.csv"}
    with open(paths["csv"], "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(RESULT_COLUMNS))
        writer.writeheader()
        for rec in records:
            writer.writerow({k: "" if v is None else v for k, v in rec.items()})
    document = {
        "schema": "paper-results/1",
        "config": config.name,
        "deadlock_window": config.deadlock_window,
        "readings": {"set": config.reading_set, "overrides": dict(config.reading_overrides)},
        "wall_time_s": round(wall_time, 3),
        "environment": environment(),
        "runs": records,
    }
    paths["json"].write_text(json.dumps(document, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    unavailable = sorted({f"{r.label}: {r.note}" for r in results if r.outcome is Outcome.UNAVAILABLE})
    text = [
        f"# Paper reproduction ({config.name})",
        "",
        "Sec. IV of Garg, Hamilton, Fan (CDC 2024): outcomes, margins and per agent-step controller time "
        "next to Table I.",
        "",
        markdown_table(results),
        "",
        "Readings of the paper (docs/formalization.md, Readings): "
        + (", ".join(filter(None, [config.reading_set, *(f"{k}={v}" for k, v in config.reading_overrides.items())]))
           or "the default set") + ".",
        "",
        _DEFINITIONS.format(window=config.deadlock_window),
        f"Total wall time: {wall_time:.1f} s.",
    ]
    if unavailable:
        text += ["", "Not available in this installation:", ""] + [f"- {u}" for u in unavailable]
    paths["markdown"].write_text("\n".join(text) + "\n", encoding="utf-8")
    return paths
