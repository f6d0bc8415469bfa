"""Problem 1.3, performance, and the goal re-assignment of Sec. III-A.

* ``goal-reaching``: at the end of the trace every agent is within the goal
  tolerance of its current goal (the one in force after any swap).
* ``goals.permutation``: terminal goal re-assignment only swaps goals, so
  the goals in force at every step are a permutation of the original ones.
* ``goals.swap-events``: every change of an agent's goal is announced by a
  ``goal.swap`` event of that step (when the trace records events).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .defects import Defect, count_verdict
from .events import GoalSwap, parse_events
from .options import Options
from .tracedata import goal_tolerance
from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["check_goal_reaching", "check_goal_permutation", "check_swap_events"]


def check_goal_reaching(trace, options: Options | None = None) -> Verdict:
    """``goal-reaching``: ``||p_i(t_K) - p_gi(t_K)|| <= tol`` for every agent.

    Returns
    -------
    Verdict
        Margin (m) = tolerance minus the largest final distance; the witness
        is the farthest agent at the last sample.
    """
    opts = Options.from_mapping(options)
    pid = "goal-reaching"
    tol = goal_tolerance(trace, opts)
    d = np.linalg.norm(trace.poses[-1, :, :2] - trace.goals[-1], axis=1)
    worst = int(np.argmax(d))
    margin = tol - float(d[worst])
    k = len(trace.t) - 1
    away = np.flatnonzero(d > tol)
    w = Witness(step=k, t=float(trace.t[-1]), agents=(worst,), value=float(d[worst]), semantics=Semantics.SAMPLE,
                note=f"agent {worst} ends {d[worst]:.6g} m from its goal")
    details = {"tolerance_m": tol, "agents_at_goal": int(len(d) - len(away)), "agents": int(len(d)),
               "away": away.tolist()}
    if len(away):
        msg = (f"{len(away)} of {len(d)} agents end away from their goals (farthest: agent {worst}, {d[worst]:.6g} m > "
               f"{tol:g} m at t={trace.t[-1]:.6g} s)")
        return Verdict(pid, Status.VIOLATED, margin, msg, w, w, "m", len(away), details)
    return Verdict(pid, Status.HOLDS, margin, f"all {len(d)} agents end within {tol:g} m of their goals "
                                               f"(farthest {d[worst]:.6g} m)", w, w, "m", 0, details)


def check_goal_permutation(trace, options: Options | None = None) -> Verdict:
    """``goals.permutation``: at every step the goals in force are the original
    goals, permuted (each original goal held by exactly one agent, matched to
    ``goal_match_tolerance``).

    Count-valued margin: +1, or minus the number of steps where it fails.
    """
    opts = Options.from_mapping(options)
    pid = "goals.permutation"
    original = np.asarray(trace.scenario.goals, dtype=float)
    tree = cKDTree(original)
    n = len(original)
    defects = []
    previous = None
    worst_error = 0.0
    for k, goals in enumerate(trace.goals):
        if previous is not None and np.array_equal(goals, previous[0]):
            if previous[1] is not None:
                defects.append(Defect(k, previous[1].note, previous[1].agents, t=float(trace.t[k]), value=previous[1].value))
            continue
        dist, idx = tree.query(goals)
        worst_error = max(worst_error, float(dist.max()))
        far = np.flatnonzero(dist > opts.goal_match_tolerance)
        counts = np.bincount(idx[dist <= opts.goal_match_tolerance], minlength=n)
        doubled = np.flatnonzero(counts > 1)
        defect = None
        if len(far):
            a = int(far[0])
            defect = Defect(k, f"agent {a}'s goal {goals[a].tolist()} is none of the original goals "
                               f"({dist[a]:.3g} m from the nearest)", tuple(far.tolist()), t=float(trace.t[k]),
                            value=float(dist[a]))
        elif len(doubled):
            holders = tuple(np.flatnonzero(idx == doubled[0]).tolist())
            defect = Defect(k, f"agents {','.join(map(str, holders))} share original goal {int(doubled[0])}", holders,
                            t=float(trace.t[k]), value=0.0)
        if defect is not None:
            defects.append(defect)
        previous = (goals, defect)
    return count_verdict(pid, defects, len(trace.goals), f"the goals in force are a permutation of the original goals "
                                                         f"at all {len(trace.goals)} steps",
                         max_match_error_m=worst_error)


def check_swap_events(trace, options: Options | None = None) -> Verdict:
    """``goals.swap-events``: each change of the goals between step k-1 and k
    (step 0: against the scenario's goals) is exactly the composition of the
    ``goal.swap`` events of step k, and each event's ``goals`` are the goals
    of its agents afterwards.

    NOT_APPLICABLE without ``events.jsonl``.  Count-valued margin.
    """
    pid = "goals.swap-events"
    if trace.events is None:
        return Verdict.not_applicable(pid, "the trace has no events.jsonl (goal swaps not recorded)", "count")
    swaps, malformed = parse_events(trace, ("goal.swap",))
    defects = [Defect(m.step, f"malformed goal.swap event #{m.index}: {m.problem}") for m in malformed]
    by_step: dict[int, list[GoalSwap]] = {}
    for s in swaps:
        by_step.setdefault(s.step, []).append(s)
    goals = np.asarray(trace.goals, dtype=float)
    before = np.asarray(trace.scenario.goals, dtype=float)
    t = np.asarray(trace.t, float)
    for k in range(len(goals)):
        expected = before.copy()
        for s in by_step.get(k, []):
            i, j = s.agents
            expected[[i, j]] = expected[[j, i]]
            if s.goals is not None:
                for a, g in zip(s.agents, s.goals):
                    if not np.allclose(goals[k, a], g, rtol=0, atol=1e-9):
                        defects.append(Defect(k, f"goal.swap of agents {i},{j} says agent {a}'s goal is {list(g)}, "
                                                 f"states.csv has {goals[k, a].tolist()}", (a,), t=float(t[k])))
        wrong = np.flatnonzero(~np.all(np.isclose(expected, goals[k], rtol=0, atol=1e-9), axis=1))
        if len(wrong):
            announced = bool(by_step.get(k))
            what = "differ from the announced swaps" if announced else "change without a goal.swap event"
            defects.append(Defect(k, f"goals of agents {','.join(map(str, wrong.tolist()))} {what}",
                                  tuple(wrong.tolist()), t=float(t[k])))
        before = goals[k]
    return count_verdict(pid, defects, len(goals), f"every goal change is announced by a goal.swap event "
                                                   f"({len(swaps)} swaps)", swaps=len(swaps))
