"""Algorithm 1, leader-follower assignment: the assignment is a tree.

Eq. (2) adds one follower at a time to the set of agents already assigned
and makes it follow the closest of them, so the "follows" relation of a
group is a tree rooted at the leader that covers the group.  Checked on
both records a trace may carry (``docs/trace-format.md``):

* the ``leader`` column of ``states.csv`` (index of the agent followed, -1
  for none): at each step, per group, either every member has -1 (no
  leader-follower mode) or exactly one member (the root) has -1 and every
  other member follows a member of its group, without cycles;
* each ``planner.assign`` event: ``leader`` is in the group, ``parents``
  maps every other member to a member of the group, and following parents
  from any member reaches the leader; when the column is recorded too, it
  agrees with the event at that step.
"""

from __future__ import annotations

import numpy as np

from .defects import Defect, count_verdict
from .events import PlannerAssign, parse_events
from .options import Options
from .tracedata import group_of
from .verdict import Semantics, Verdict

__all__ = ["check_planner_tree", "check_planner_trigger", "tree_problem"]


def tree_problem(members: list[int], parent: dict[int, int], root: int) -> str | None:
    """Why ``parent`` (follower -> followed) is not a tree on ``members`` rooted
    at ``root``, or None when it is."""
    mset = set(members)
    if root not in mset:
        return f"leader {root} is not a member of the group"
    missing = sorted(mset - set(parent) - {root})
    if missing:
        return f"agents {','.join(map(str, missing))} have no leader"
    if root in parent:
        return f"the leader {root} itself follows agent {parent[root]}"
    extra = sorted(set(parent) - mset)
    if extra:
        return f"agents {','.join(map(str, extra))} are not members of the group"
    for a, p in parent.items():
        if p not in mset:
            return f"agent {a} follows agent {p}, outside its group"
        if p == a:
            return f"agent {a} follows itself"
    for a in members:
        seen = {a}
        x = a
        while x != root:
            x = parent[x]
            if x in seen:
                return f"agent {a}'s chain of leaders has a cycle through agent {x}"
            seen.add(x)
    return None


def check_planner_tree(trace, options: Options | None = None) -> Verdict:
    """``planner.tree``: leader-follower assignments form a tree rooted at the
    leader covering its group, per group, wherever recorded.

    NOT_APPLICABLE when the trace has neither a ``leader`` column nor
    ``planner.assign`` events.  Count-valued margin.
    """
    pid = "planner.tree"
    column = trace.columns.get("leader") if trace.columns else None
    assigns, malformed = parse_events(trace, ("planner.assign",)) if trace.events is not None else ([], [])
    if column is None and not assigns and not malformed:
        return Verdict.not_applicable(pid, "no leader column in states.csv and no planner.assign events", "count")
    groups = group_of(trace)
    members = {g: np.flatnonzero(groups == g).tolist() for g in trace.scenario.group_ids}
    t = np.asarray(trace.t, float)
    defects = [Defect(m.step, f"malformed planner.assign event #{m.index}: {m.problem}") for m in malformed]
    checked = 0
    active_steps = 0
    if column is not None:
        col = np.asarray(column, dtype=float)
        cache: dict[tuple[int, bytes], str | None] = {}
        for k in range(col.shape[0]):
            row = col[k]
            if np.all(np.isnan(row)):
                continue  # not recorded at this step (the last row of a simulator trace)
            any_active = False
            for g, mem in members.items():
                vals = row[mem]
                checked += 1
                if np.all(vals == -1):
                    continue
                any_active = True
                key = (g, vals.tobytes())
                if key not in cache:
                    if np.any(np.isnan(vals)):
                        cache[key] = "leader column is empty for some members"
                    elif np.any(vals != np.round(vals)) or np.any((vals < -1) | (vals >= trace.n_agents)):
                        cache[key] = "leader column holds a value that is not -1 or an agent index"
                    else:
                        roots = [a for a, v in zip(mem, vals) if v == -1]
                        if len(roots) != 1:
                            cache[key] = (f"{len(roots)} members have no leader (expected exactly one root)" if roots
                                          else "no member is the root (-1): every member follows another")
                        else:
                            parent = {a: int(v) for a, v in zip(mem, vals) if v != -1}
                            cache[key] = tree_problem(mem, parent, roots[0])
                problem = cache[key]
                if problem is not None:
                    defects.append(Defect(k, f"group {g}, leader column: {problem}", tuple(mem), g, t=float(t[k])))
            active_steps += int(any_active)
    for ev in assigns:
        assert isinstance(ev, PlannerAssign)
        checked += 1
        mem = members[ev.group]
        parent = dict(ev.parents)
        problem = tree_problem(mem, parent, ev.leader)
        if problem is not None:
            defects.append(Defect(ev.step, f"group {ev.group}, planner.assign event #{ev.index}: {problem}", tuple(mem),
                                  ev.group, t=float(t[min(ev.step, len(t) - 1)])))
            continue
        if column is not None and ev.step < column.shape[0] and not np.all(np.isnan(column[ev.step])):
            expected = np.array([-1 if a == ev.leader else parent[a] for a in mem], dtype=float)
            got = np.asarray(column[ev.step], dtype=float)[mem]
            if not np.array_equal(expected, got):
                bad = [a for a, e, v in zip(mem, expected, got) if e != v]
                defects.append(Defect(ev.step, f"group {ev.group}: leader column disagrees with planner.assign event "
                                                f"#{ev.index} for agents {','.join(map(str, bad))}", tuple(bad), ev.group,
                                      t=float(t[ev.step])))
    return count_verdict(pid, defects, checked, f"every recorded leader-follower assignment is a tree rooted at its "
                                                f"leader ({len(assigns)} planner.assign events, "
                                                f"{active_steps} steps in leader-follower mode)",
                         assign_events=len(assigns), leader_column=column is not None)


def check_planner_trigger(trace, options: Options | None = None) -> Verdict:
    """``planner.trigger``: Algorithm 1's trigger fires when the team stalls.

    Whenever, for a whole window of ``trigger_window`` seconds, a group's mean
    speed ``(1/n) sum_i |v_i|`` (recorded controls) stays below ``u_min``
    while some member is away from its goal and no member follows a leader,
    a ``planner.trigger`` event of that group must fall inside the window.

    NOT_APPLICABLE without a ``leader`` column or without events (not a
    trace of a planner).  Count-valued margin: -1 per stalled window with no
    trigger.
    """
    from .motion import _away, _window

    pid = "planner.trigger"
    column = trace.columns.get("leader") if trace.columns else None
    if column is None or trace.events is None:
        return Verdict.not_applicable(pid, "no leader column or no events.jsonl: not a planner's trace", "count")
    opts = Options.from_mapping(options)
    k = trace.n_steps
    window = _window(trace, opts.trigger_window)
    if k < window:
        return Verdict.not_applicable(pid, f"trace shorter than the {opts.trigger_window:g} s window", "count")
    u_min = float(trace.scenario.params.u_min)
    speeds = np.abs(np.asarray(trace.controls, float)[..., 0])
    following = np.asarray(column, float)[:k] >= 0
    away = _away(trace, opts)[:k]
    triggers: dict[int, list[int]] = {}
    for event in trace.events:
        if event.get("kind") == "planner.trigger":
            triggers.setdefault(int(event.get("group", -1)), []).append(int(event.get("step", -1)))
    groups = group_of(trace)
    t = np.asarray(trace.t, float)
    defects, checked = [], 0
    for g in trace.scenario.group_ids:
        mem = np.flatnonzero(groups == g)
        stalled = (speeds[:, mem].mean(axis=1) < u_min) & ~following[:, mem].any(axis=1) & away[:, mem].any(axis=1)
        steps = sorted(triggers.get(int(g), []))
        start = None
        for j in range(k + 1):
            if j < k and stalled[j]:
                start = j if start is None else start
                continue
            if start is not None and j - start >= window:
                checked += 1
                if not any(start <= s < j for s in steps):
                    defects.append(Defect(start, f"group {g} stalled (mean speed < u_min = {u_min:g} m/s) for "
                                                 f"{(j - start) * float(np.median(np.diff(t))):.3g} s from step {start} "
                                                 f"without a planner trigger", tuple(mem.tolist()), int(g),
                                          t=float(t[start]), semantics=Semantics.WINDOW))
            start = None
    return count_verdict(pid, defects, checked, f"the planner triggered in every stalled window ({checked} windows)",
                         window_steps=window)
