"""``readings.md``: the sweep over readings of the paper as Markdown (``falsify readings``).

Renders a :class:`falsify.experiments.reading_report.SweepTable` (read by
its attributes; reports never import falsify): the table of combinations,
the readings that reproduce each figure (Figs. 2-5), the charitable
combination and how often each claim held.
"""

from __future__ import annotations

from typing import Any

from .text import reading_text

__all__ = ["OUTCOME_SHORT", "sweep_markdown"]

OUTCOME_SHORT = {"completed": "done", "deadlocked": "dead", "collided": "COLL", "disconnected": "DISC",
                 "timed out": "time", "capped": "cap", "unavailable": "n/a", "error": "ERR", "missing": "-"}
"""The outcome of a run as the table's cells write it."""


def _at_goal(row: Any, scenario: str) -> str:
    at = row.at_goal.get(scenario)
    return f" {at[0]}/{at[1]}" if at else ""


def _varied(row: Any) -> str:
    return ", ".join(f"{n}={reading_text(n, v)}" for n, v in row.varied.items()) or "base set"


def _table(view: Any) -> list[str]:
    scenarios = view.config.scenarios
    names = list(dict.fromkeys(n for row in view.rows for n in row.varied))
    head = ["#", *names, *(f"{s} (H / C)" for s in scenarios), "claims", "figures"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in view.rows:
        cells = [str(row.index), *(reading_text(n, row.varied[n]) if n in row.varied else "" for n in names)]
        cells += [f"{OUTCOME_SHORT.get(row.outcomes.get((s, 'hierarchical'), 'missing'), '?')}{_at_goal(row, s)} / "
                  f"{OUTCOME_SHORT.get(row.outcomes.get((s, 'cbfqp'), 'missing'), '?')}" for s in scenarios]
        cells += [f"{row.score}/{row.possible}", ", ".join(row.figures) or "-"]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _preamble(view: Any) -> str:
    config = view.config
    fixed = f" with {', '.join(f'{k}={v}' for k, v in config.fixed.items())}" if config.fixed else ""
    cap = (f"{config.steps} steps" if config.steps else "the scenarios' max_steps") \
        + (f" and {config.wall:g} s" if config.wall else "")
    return (f"{len(view.rows)} combinations of {', '.join(config.vary) or 'no varied reading'} on top of the "
            f"`{config.base_set}` set{fixed}; runs capped at {cap}, QP solver `{config.solver}`, stopped after "
            f"{config.deadlock_window} steps of mean speed below u_min. H: the hierarchical controller, C: the "
            "CBF-QP baseline under the same low-level readings. Outcomes: done (completed), dead (deadlocked), "
            "cap (step or wall cap), time (ran max_steps), COLL (collided), DISC (disconnected), ERR; after H's "
            "outcome, its agents at their goals at the end. Claims per scenario: H completes, C does not (on the "
            "paper's three scenarios only), H safe, H connected.")


def sweep_markdown(view: Any) -> str:
    """``readings.md`` of a sweep (module docstring).

    Parameters
    ----------
    view : falsify.experiments.reading_report.SweepTable
        Its rows ranked (the charitable combination first), its charitable combination, its figures.
    """
    config = view.config
    text = [f"# Readings of the paper: sweep ({config.name})", "", _preamble(view), "", *_table(view), "",
            "## Readings that reproduce each figure", ""]
    for figure in view.figures:
        members = list(figure.scenarios)
        where = figure.group if members == [figure.group] else f"{figure.group}, all of {', '.join(members)}"
        good = figure.reproduced_by
        listed = "; ".join(_varied(r) for r in good)
        text.append(f"- {figure.figure} ({where}): {len(good)} of {len(view.rows)}" + (f": {listed}" if good else ""))
    best = view.charitable
    if best is not None:
        text += ["", "## The charitable combination", "",
                 f"#{best.index}: {_varied(best)} -- reproduces {best.paper_figures} of Figs. 3-5 "
                 f"({', '.join(best.figures) or 'none'}), holds {best.score} of {best.possible} claims, brings "
                 f"{best.goal_share:.0%} of the agents of the paper's scenarios to their goals, "
                 f"{best.literal_readings} of {len(best.varied)} varied readings at their literal value (most "
                 "figures of Figs. 3-5, then most claims, then the largest share at goal, then most literal, then "
                 "grid order)."]
    text += ["", "## How often each claim held", ""]
    for s in config.scenarios:
        c = [r.claims[s] for r in view.rows]
        stalls = f", C does not {sum(bool(x.baseline_stalls) for x in c)}" if c and c[0].baseline_claimed else ""
        text.append(f"- {s}: H completes {sum(bool(x.completes) for x in c)}{stalls}, H safe "
                    f"{sum(bool(x.safe) for x in c)}, H connected {sum(bool(x.connected) for x in c)} (of {len(c)})")
    return "\n".join(text) + "\n"
