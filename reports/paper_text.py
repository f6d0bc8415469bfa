"""The text of ``falsify paper``: the comparison with Sec. IV as a Markdown table and ``paper.md``.

Rendering only: the runs are ``falsify.experiments.paper.RunResult`` records and the
configuration a ``falsify.experiments.paper.PaperConfig``; ``falsify.experiments.paper_report``
writes the files (this text, the JSON and the CSV).
"""

from __future__ import annotations

from typing import Any, Sequence

__all__ = ["TABLE_COLUMNS", "markdown_table", "paper_markdown"]

TABLE_COLUMNS = (
    "scenario", "method", "outcome", "steps", "time to completion (s)", "at goal", "agent margin (m)",
    "obstacle margin (m)", "connectivity margin (m)", "min lambda2", "s / agent-step", "CPU s / agent-step",
    "Table I (s)", "ratio to Table I", "MPC failed steps / QP fallbacks", "cap / stop",
)
"""Columns of the Markdown table in ``paper.md``."""

_NOT_RUN = ("unavailable", "error")
"""Outcomes (``falsify.experiments.outcomes.Outcome`` values) of a run that has no trace to measure."""


def _num(value: float | None, fmt: str = ".3g") -> str:
    return "-" if value is None else format(value, fmt)


def _cap(r: Any) -> str:
    parts = []
    if r.step_cap is not None:
        parts.append(f"{r.step_cap} steps")
    if r.wall_cap is not None:
        parts.append(f"{r.wall_cap:g} s wall")
    text = "cap " + ", ".join(parts) if parts else "none"
    if r.stop_reason:
        text += f"; stopped: {r.stop_reason}"
    return text


def markdown_table(results: Sequence[Any]) -> str:
    """The comparison as a Markdown table (one row per run, :data:`TABLE_COLUMNS`).

    Parameters
    ----------
    results : sequence of falsify.experiments.paper.RunResult

    Returns
    -------
    str
        The table, without a final newline.
    """
    lines = ["| " + " | ".join(TABLE_COLUMNS) + " |", "|" + "---|" * len(TABLE_COLUMNS)]
    for r in results:
        if r.outcome.value in _NOT_RUN:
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


def paper_markdown(results: Sequence[Any], config: Any, *, wall_time: float) -> str:
    """``paper.md``: the table, the readings, the outcome definitions, the wall time and what was unavailable.

    Parameters
    ----------
    results : sequence of falsify.experiments.paper.RunResult
    config : falsify.experiments.paper.PaperConfig
        Its ``name``, ``deadlock_window``, ``reading_set`` and ``reading_overrides`` are shown.
    wall_time : float
        Wall time of the whole command (s).

    Returns
    -------
    str
        The document, ending with a newline.
    """
    unavailable = sorted({f"{r.label}: {r.note}" for r in results if r.outcome.value == "unavailable"})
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
    return "\n".join(text) + "\n"
