"""Sec. III-C, the auction for edge deletion, checked on ``edges.csv`` and
the ``auction`` events (``docs/trace-format.md``).

* ``auction.single-removal``: at most one maintained edge is removed per
  auction, it is an edge of the winner to a neighbour in the winner's safe
  set (and the winner's own choice), and no maintained edge disappears
  outside an auction.  The graph the auction of step k runs on is the
  maintained graph of step k-1 plus the edges that joined at step k; the
  maintained graph of step k (``edges.csv``) is that graph minus the removed
  edge.  Before step 0 the maintained graph is the same-group proximity
  graph at t_0 (``options.initial_maintained``).
* ``auction.safe-sets``: the safe sets an auction records are those of the
  definition (``docs/formalization.md`` §"Auction: safe neighbours",
  :mod:`properties.safe_neighbours`) on the graph the auction ran on.

Together with the exhaustive lemma (:mod:`properties.exhaustive`) these
two imply that the auctions keep every group's maintained graph connected;
``connectivity.maintained`` checks that conclusion directly.
"""

from __future__ import annotations

import numpy as np

from .defects import Defect, count_verdict
from .events import Auction, parse_events
from .graphs import proximity_edges
from .options import Options
from .safe_neighbours import adjacency, safe_neighbours
from .tracedata import group_of
from .verdict import Verdict

__all__ = ["check_single_removal", "check_safe_sets"]


def _edge_sets(trace) -> list[set[tuple[int, int]]]:
    return [set(map(tuple, np.sort(np.asarray(e, dtype=int).reshape(-1, 2), axis=1).tolist())) for e in trace.edges]


def _auctions(trace) -> tuple[dict[int, list[Auction]], list[Defect]]:
    records, malformed = parse_events(trace, ("auction",))
    by_step: dict[int, list[Auction]] = {}
    for r in records:
        by_step.setdefault(r.step, []).append(r)
    return by_step, [Defect(m.step, f"malformed auction event #{m.index}: {m.problem}") for m in malformed]


def check_single_removal(trace, options: Options | None = None) -> Verdict:
    """``auction.single-removal`` (module docstring).

    NOT_APPLICABLE without ``edges.csv`` or without ``events.jsonl``.
    Count-valued margin: +1, or minus the number of defects.
    """
    opts = Options.from_mapping(options)
    pid = "auction.single-removal"
    if trace.edges is None:
        return Verdict.not_applicable(pid, "the trace has no edges.csv (no maintained graph recorded)", "count")
    if trace.events is None:
        return Verdict.not_applicable(pid, "the trace has no events.jsonl (auctions not recorded)", "count")
    groups = group_of(trace)
    t = np.asarray(trace.t, float)
    sets = _edge_sets(trace)
    by_step, defects = _auctions(trace)
    if opts.initial_maintained == "proximity":
        e0 = proximity_edges(trace.poses[0, :, :2], trace.scenario.params.sensing_radius)
        prev: set[tuple[int, int]] | None = {(int(a), int(b)) for a, b in e0 if groups[a] == groups[b]}
    else:
        prev = None
    removals = 0
    for k, now in enumerate(sets):
        events = by_step.get(k, [])
        seen_groups: dict[int, int] = {}
        announced: dict[tuple[int, int], Auction] = {}
        for ev in events:
            seen_groups[ev.group] = seen_groups.get(ev.group, 0) + 1
            if seen_groups[ev.group] == 2:
                defects.append(Defect(k, f"group {ev.group} holds more than one auction at step {k}", group=ev.group,
                                      t=float(t[k])))
            if ev.removed is None:
                continue
            e = ev.removed
            i, j = e
            announced[e] = ev
            where = f"auction of group {ev.group} (event #{ev.index}) removes ({i}, {j})"
            if e in now:
                defects.append(Defect(k, f"{where}, but the edge is still in edges.csv at step {k}", e, ev.group, t=float(t[k])))
            if groups[i] != ev.group or groups[j] != ev.group:
                defects.append(Defect(k, f"{where}: not an edge of group {ev.group}", e, ev.group, t=float(t[k])))
            if ev.winner is None:
                defects.append(Defect(k, f"{where} without a winner", e, ev.group, t=float(t[k])))
                continue
            if ev.winner not in e:
                defects.append(Defect(k, f"{where}, not an edge of the winner {ev.winner}", e, ev.group, t=float(t[k])))
                continue
            other = j if ev.winner == i else i
            safe = ev.safe_set(ev.winner)
            if safe is None:
                defects.append(Defect(k, f"{where}: the winner {ev.winner}'s safe set is not recorded", e, ev.group,
                                      t=float(t[k])))
            elif other not in safe:
                defects.append(Defect(k, f"{where}: {other} is not in the winner {ev.winner}'s safe set "
                                         f"{sorted(safe)}", e, ev.group, t=float(t[k])))
            choice = ev.choice(ev.winner)
            if ev.choices and choice != other:
                defects.append(Defect(k, f"{where}, but the winner {ev.winner} chose {choice}", e, ev.group, t=float(t[k])))
        if prev is not None:
            for e in sorted(prev - now):
                removals += 1
                if e not in announced:
                    g = int(groups[e[0]])
                    held = [ev for ev in events if ev.group == g]
                    why = ("no auction of its group ran" if not held else
                           f"the auction of group {g} removed {held[0].removed}" if held[0].removed else
                           f"the auction of group {g} removed nothing")
                    defects.append(Defect(k, f"maintained edge {e} disappears outside an auction ({why})", e, g,
                                          t=float(t[k])))
        prev = now
    n_auctions = sum(len(v) for v in by_step.values())
    return count_verdict(pid, defects, n_auctions, f"{removals} edge removals, each by one auction from the winner's "
                                                   f"safe set ({n_auctions} auctions)",
                         auctions=n_auctions, removals=removals)


def check_safe_sets(trace, options: Options | None = None) -> Verdict:
    """``auction.safe-sets``: every recorded safe set equals the definition's on
    the graph the auction ran on (``edges.csv`` of that step plus its removed edge,
    restricted to the group).

    A recorded set larger than the definition's could let the auction cut the
    graph; a smaller one is conservative; both are divergences (N-version).
    NOT_APPLICABLE without ``edges.csv``, ``events.jsonl`` or auction events.
    """
    pid = "auction.safe-sets"
    if trace.edges is None or trace.events is None:
        return Verdict.not_applicable(pid, "needs edges.csv and events.jsonl", "count")
    by_step, defects = _auctions(trace)
    if not by_step and not defects:
        return Verdict.not_applicable(pid, "the trace records no auction", "count")
    groups = group_of(trace)
    t = np.asarray(trace.t, float)
    sets = _edge_sets(trace)
    checked = extra = missing = 0
    for k, events in sorted(by_step.items()):
        if k >= len(sets):
            defects.append(Defect(k, f"auction at step {k}, after the last step with a maintained graph"))
            continue
        for ev in events:
            members = np.flatnonzero(groups == ev.group).tolist()
            mset = set(members)
            graph = {e for e in sets[k] if e[0] in mset and e[1] in mset}
            if ev.removed is not None:
                graph.add(ev.removed)
            adj = adjacency(members, graph)
            for agent, recorded in ev.safe_sets:
                checked += 1
                if agent not in mset:
                    defects.append(Defect(k, f"auction of group {ev.group} records a safe set for agent {agent} of "
                                             f"group {groups[agent]}", (agent,), ev.group, t=float(t[k])))
                    continue
                expected = safe_neighbours(adj, agent)
                if recorded != expected:
                    plus, minus = sorted(recorded - expected), sorted(expected - recorded)
                    extra += bool(plus)
                    missing += bool(minus)
                    parts = []
                    if plus:
                        parts.append(f"unsafe extra {plus}")
                    if minus:
                        parts.append(f"missing {minus}")
                    defects.append(Defect(k, f"agent {agent}'s recorded safe set {sorted(recorded)} differs from the "
                                             f"definition's {sorted(expected)} ({', '.join(parts)})", (agent,), ev.group,
                                          t=float(t[k])))
    return count_verdict(pid, defects, checked, f"all {checked} recorded safe sets match the definition",
                         sets_with_unsafe_extras=extra, sets_missing_safe_neighbours=missing)
