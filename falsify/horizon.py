"""Runs cut short by ``--steps``: a bounded horizon.

Goal reaching (Problem 1.3) and the absence of deadlock (Appendix I) are
claims about the whole run, ``t -> infinity``.  When a run was stopped by a
step cap before every agent reached its goal, a violation of either says
only that the horizon was short: it is reported as *bounded horizon* and
does not count (no counterexample, no exit code 1) unless asked for
(``--count-bounded``).  Safety, connectivity and the other properties hold or
fail at every sample and are unaffected.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

import reference

__all__ = ["BOUNDED_PROPERTIES", "at_goals", "cut_short", "bounded_violations"]

BOUNDED_PROPERTIES = ("goal-reaching", "no-deadlock")


def at_goals(trace: reference.Trace) -> bool:
    """Whether every agent ends within ``goal_tolerance`` of its goal in force."""
    d = np.linalg.norm(trace.poses[-1, :, :2] - trace.goals[-1], axis=1)
    return bool(np.all(d <= trace.scenario.params.goal_tolerance))


def cut_short(trace: reference.Trace, steps: int | None = None) -> bool:
    """Whether ``trace`` was stopped by a step cap away from the goals.

    Parameters
    ----------
    trace : Trace
    steps : int, optional
        The ``--steps`` the run was made with; without it (a trace read from
        disk) the cap is taken to be below the scenario's ``max_steps``.
    """
    if at_goals(trace):
        return False
    if steps is not None:
        return trace.n_steps >= steps
    return trace.n_steps < trace.scenario.params.max_steps


def bounded_violations(violated: Iterable[str], short: bool) -> tuple[str, ...]:
    """The violations among ``violated`` that a cut-short run only bounds."""
    return tuple(p for p in violated if p in BOUNDED_PROPERTIES) if short else ()
