"""Problem 1.2, connectivity: every group's graph stays connected, lambda2 > 0.

Two graphs are checked, each per group (A1b):

* ``connectivity.proximity``: the proximity graph, edge (i, j) when
  ``||p_i - p_j|| <= R_s`` (Sec. II);
* ``connectivity.maintained``: the maintained graph of ``edges.csv`` (after
  each step's auction), keeping only edges that are within R_s -- an edge
  longer than R_s carries no communication.  ``connectivity.edge-range``
  reports those edges themselves.

Semantics, at the samples and between them.  At a sample t_k the graph is
built from the recorded poses.  Between samples, on [t_k, t_{k+1}], the
agents follow their held-input arcs and the graph G(t) has the edges whose
length is <= R_s *at time t*; the check is that G(t) is connected for every
t.  Edges whose length provably stays on one side of R_s over the period
are fixed; for the others the instants where they cross R_s are located
(certified bounds, to ``options.time_tolerance``), and G is checked on every
piece between consecutive crossings.  A between-samples witness is a
disconnected piece of a period whose end samples are connected.

Margin (dimensionless): the smallest value over all (time, group) of
``lambda2`` when the group's graph is connected, and ``-(c - 1)`` when it
has c > 1 components (the number of edges missing to reconnect it); so it
is positive exactly when every group stays connected.  Connectivity is
decided by a graph search; lambda2 is the margin and is cross-checked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arcs import accelerations, arc_positions, speeds
from .extrema import certified_maximum, within_intervals
from .geometry import segment_origin_distances
from .graded import ROBUSTNESS_SUBSTEPS, arc_bottleneck, maintained_bottleneck
from .graphs import GraphFacts, bottlenecks, graph_facts
from .options import Options
from .tracedata import arc_ends, group_of, pairs_within, periods
from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["check_proximity_connectivity", "check_maintained_connectivity", "check_edge_range"]

BOTTLENECK_LIMIT = 300


@dataclass(frozen=True)
class _Finding:
    step: int
    order: int  # 0 at the sample t_step, 1 between t_step and t_step+1
    t: float
    group: int
    facts: GraphFacts
    agents: tuple[int, ...]
    semantics: Semantics
    note: str

    def witness(self) -> Witness:
        return Witness(step=self.step, t=self.t, agents=self.agents, group=self.group, value=self.facts.margin,
                       semantics=self.semantics, note=self.note)


class _Facts:
    """lambda2 and components per distinct graph of each group (graphs repeat).

    A group's graph is keyed by the sorted codes ``a * n_g + b`` of its edges
    (a < b local indices in the group)."""

    def __init__(self, trace) -> None:
        self.groups = group_of(trace)
        self.members = {g: np.flatnonzero(self.groups == g) for g in trace.scenario.group_ids}
        self.local = np.empty(len(self.groups), dtype=np.int64)
        self.size = np.zeros(int(self.groups.max(initial=0)) + 1, dtype=np.int64)
        for g, mem in self.members.items():
            self.local[mem] = np.arange(len(mem))
            self.size[g] = len(mem)
        self.cache: dict[tuple[int, bytes], GraphFacts] = {}
        self.evaluated = 0

    def codes(self, i: np.ndarray, j: np.ndarray) -> np.ndarray:
        """Edge codes of same-group pairs (i, j), shape (E,)."""
        li, lj = self.local[i], self.local[j]
        return np.minimum(li, lj) * self.size[self.groups[i]] + np.maximum(li, lj)

    def of_codes(self, g: int, codes: np.ndarray) -> GraphFacts:
        """Facts of group g's graph from sorted, unique edge codes."""
        key = (g, codes.tobytes())
        facts = self.cache.get(key)
        if facts is None:
            n = int(self.size[g])
            facts = graph_facts(n, np.column_stack((codes // n, codes % n)))
            self.cache[key] = facts
            self.evaluated += 1
        return facts

    def of(self, g: int, edges: np.ndarray) -> GraphFacts:
        """Facts of group g's graph with the given (global, same-group) edges."""
        edges = np.asarray(edges, dtype=int).reshape(-1, 2)
        return self.of_codes(g, np.unique(self.codes(edges[:, 0], edges[:, 1])))


def _note(facts: GraphFacts, members: np.ndarray) -> str:
    if facts.connected:
        return f"connected, lambda2 = {facts.lambda2:.6g}"
    cut = ",".join(str(int(members[q])) for q in facts.smallest_component)
    return f"{facts.n_components} components (lambda2 = {facts.lambda2:.3g}); cut off: agents {cut}"


def _pieces(w: float, runs: list[list[tuple[float, float, bool]]]):
    """The pieces of [0, w] between crossings: yields (a, b, indices of the varying edges present)."""
    cuts = sorted({0.0, w, *(r[0] for rr in runs for r in rr), *(r[1] for rr in runs for r in rr)})
    for a, b in zip(cuts[:-1], cuts[1:]):
        if b <= a:
            continue
        mid = 0.5 * (a + b)
        on = [e for e, rr in enumerate(runs) if any(r[0] <= mid <= r[1] and r[2] for r in rr)]
        yield a, b, np.asarray(on, dtype=int)


def _periods_with_crossings(ck: np.ndarray, cg: np.ndarray, straddle: np.ndarray):
    """(k, g, candidate indices of that period and group) for each (period, group)
    with a straddling candidate, in time order."""
    code = ck.astype(np.int64) * (int(cg.max(initial=0)) + 1) + cg
    order = np.argsort(code, kind="stable")
    sorted_code = code[order]
    out = []
    for key in np.unique(code[straddle]):
        lo, hi = np.searchsorted(sorted_code, key, "left"), np.searchsorted(sorted_code, key, "right")
        idx = order[lo:hi]
        out.append((int(ck[idx[0]]), int(cg[idx[0]]), idx))
    return out


def _classify(trace, opts: Options, ck: np.ndarray, ci: np.ndarray, cj: np.ndarray, radius: float):
    """Per candidate pair-period: the certified range of its length, and the
    crossing structure for those whose range straddles ``radius``.

    Returns (fixed_in, straddle, runs): boolean masks over candidates (edge
    within radius throughout; crossing or undecided) and, for the straddling
    ones, their alternating (a, b, inside) runs."""
    w = periods(trace)
    ends = arc_ends(trace)
    pos = trace.poses[..., :2]
    start = pos[ck, ci] - pos[ck, cj]
    end = ends[ck, ci] - ends[ck, cj]
    v, acc = speeds(trace.controls), accelerations(trace.controls)
    lip, curv, wc = v[ck, ci] + v[ck, cj], acc[ck, ci] + acc[ck, cj], w[ck]
    fa, fb = np.linalg.norm(start, axis=1), np.linalg.norm(end, axis=1)
    chord, _ = segment_origin_distances(start, end)
    bend = curv * wc * wc / 8.0
    lb = np.maximum(chord - bend, 0.5 * (fa + fb - lip * wc))
    ub = np.minimum(np.maximum(fa, fb) + bend, 0.5 * (fa + fb + lip * wc))
    fixed_in = ub <= radius
    straddle = ~fixed_in & (lb <= radius)
    sel = np.flatnonzero(straddle)
    pose_i, pose_j = trace.poses[ck[sel], ci[sel]], trace.poses[ck[sel], cj[sel]]
    ctrl_i, ctrl_j = trace.controls[ck[sel], ci[sel]], trace.controls[ck[sel], cj[sel]]

    def position(idx: np.ndarray, s: np.ndarray) -> np.ndarray:
        return arc_positions(pose_i[idx], ctrl_i[idx], s) - arc_positions(pose_j[idx], ctrl_j[idx], s)

    runs = within_intervals(wc[sel], lip[sel], curv[sel], position, start[sel], end[sel], radius,
                            time_tol=opts.time_tolerance, max_depth=opts.max_depth) if len(sel) else []
    return fixed_in, straddle, runs


def _verdict(pid: str, facts_cache: _Facts, samples: list[_Finding], between: list[_Finding], opts: Options,
             extra: dict, what: str) -> Verdict:
    findings = samples + between
    semantics = ("continuous time: G(t) along the held-input arcs, crossings of R_s located to "
                 f"{opts.time_tolerance:g} s" if opts.between_samples else "samples only")
    sample_margins = [f.facts.margin for f in samples]
    details = {
        "min_lambda2_at_samples": min((f.facts.lambda2 for f in samples if f.facts.connected), default=None),
        "margin_at_samples": min(sample_margins) if sample_margins else None,
        "distinct_graphs": facts_cache.evaluated,
        "eigen_disagreements": sum(1 for f in facts_cache.cache.values() if not f.eigen_agrees),
        "semantics": semantics,
        **extra,
    }
    if not findings:
        return Verdict.not_applicable(pid, f"no group with two or more agents: no {what} to keep connected", "1", **details)
    worst = min(findings, key=lambda f: (f.facts.margin, f.step, f.order))
    bad = [f for f in findings if not f.facts.connected]
    details["disconnected_samples"] = sum(1 for f in samples if not f.facts.connected)
    details["disconnected_between_samples_only"] = sum(1 for f in between if not f.facts.connected)
    if bad:
        first = min(bad, key=lambda f: (f.step, f.order))
        where = "between samples" if first.semantics is Semantics.BETWEEN_SAMPLES else "at a sample"
        msg = (f"group {first.group}'s {what} is disconnected first at step {first.step} (t={first.t:.6g} s, {where}): "
               f"{first.facts.n_components} components; {details['disconnected_samples']} disconnected samples, "
               f"{details['disconnected_between_samples_only']} periods disconnected only between samples")
        return Verdict(pid, Status.VIOLATED, worst.facts.margin, msg, first.witness(), worst.witness(), "1", len(bad), details)
    msg = f"every group's {what} stays connected ({semantics}); min lambda2 {worst.facts.lambda2:.6g}"
    return Verdict(pid, Status.HOLDS, worst.facts.margin, msg, worst.witness(), worst.witness(), "1", 0, details)


def _between_samples(trace, opts: Options, facts: "_Facts", groups: np.ndarray, pairs, radius: float,
                     w: np.ndarray, extra: dict, samples_connected, suffix: str) -> list[_Finding]:
    """Findings of the pieces of each period between the crossings of ``radius``.

    ``pairs`` = (ck, ci, cj): the candidate edges of each period; an edge is
    present over the parts of its period where it is within ``radius``.
    Every connected piece is a finding (it carries a margin); a disconnected
    one only when ``samples_connected(k, g)`` says so, since otherwise the
    findings at the samples already report the disconnection.  ``suffix``
    ends each witness note.
    """
    ck, ci, cj = pairs
    t = np.asarray(trace.t, float)
    fixed_in, straddle, runs = _classify(trace, opts, ck, ci, cj, radius)
    run_of = {int(q): runs[p] for p, q in enumerate(np.flatnonzero(straddle))}
    crossing = _periods_with_crossings(ck, groups[ci], straddle)
    extra["periods_with_crossings"] = len(crossing)
    codes = facts.codes(ci, cj)
    found = []
    for k, g, idx in crossing:
        fixed = np.unique(codes[idx[fixed_in[idx]]])
        var_idx = idx[straddle[idx]]
        mem = facts.members[g]
        for a, b, on in _pieces(float(w[k]), [run_of[int(q)] for q in var_idx]):
            f = facts.of_codes(g, np.unique(np.concatenate((fixed, codes[var_idx[on]]))))
            if f.connected or samples_connected(k, g):
                agents = tuple(int(mem[q]) for q in f.smallest_component)
                note = _note(f, mem) + f" on [{t[k] + a:.9g}, {t[k] + b:.9g}] s{suffix}"
                found.append(_Finding(k, 1, float(t[k] + 0.5 * (a + b)), g, f, agents, Semantics.BETWEEN_SAMPLES, note))
    return found


def check_proximity_connectivity(trace, options: Options | None = None) -> Verdict:
    """``connectivity.proximity``: each group's proximity graph (edges within R_s)
    is connected at every sample and, between samples, at every instant.

    Returns
    -------
    Verdict
        Margin = smallest lambda2, or ``-(components - 1)`` when disconnected
        (module docstring).  ``details["distance_margin"]`` (m) is
        ``R_s - `` the longest edge of the groups' Euclidean minimum spanning
        trees at the samples: positive exactly when every sample is
        connected, and continuous in the positions.
    """
    opts = Options.from_mapping(options)
    pid = "connectivity.proximity"
    facts = _Facts(trace)
    groups = facts.groups
    radius = float(trace.scenario.params.sensing_radius)
    pos = trace.poses[..., :2]
    t = np.asarray(trace.t, float)
    k1 = pos.shape[0]
    multi = [g for g, mem in facts.members.items() if len(mem) >= 2]
    sk, si, sj = pairs_within(pos, radius)
    same = groups[si] == groups[sj]
    sk, si, sj = sk[same], si[same], sj[same]
    sg, sc = groups[si], facts.codes(si, sj)
    order = np.lexsort((sc, sg, sk))
    n_g = int(groups.max(initial=0)) + 1
    kg, sc = (sk * n_g + sg)[order], sc[order]
    keys = (np.arange(k1)[:, None] * n_g + np.asarray(multi, dtype=int)[None]).ravel()
    lo, hi = np.searchsorted(kg, keys, "left"), np.searchsorted(kg, keys, "right")
    samples: list[_Finding] = []
    sample_ok = np.ones((k1, n_g), dtype=bool)
    widest = 0.0
    for q, key in enumerate(keys.tolist()):
        k, g = divmod(key, n_g)
        f = facts.of_codes(g, sc[lo[q]:hi[q]])
        sample_ok[k, g] = f.connected
        mem = facts.members[g]
        agents = tuple(int(mem[x]) for x in f.smallest_component)
        samples.append(_Finding(k, 0, float(t[k]), g, f, agents, Semantics.SAMPLE, _note(f, mem)))
    for g in multi:
        if len(facts.members[g]) <= BOTTLENECK_LIMIT:
            widest = max(widest, float(bottlenecks(pos[:, facts.members[g]]).max()))
    between: list[_Finding] = []
    extra = {"distance_margin": radius - widest if multi else None, "periods_with_crossings": 0}
    if opts.between_samples and trace.n_steps > 0 and multi:
        w = periods(trace)
        vmax = float(speeds(trace.controls).max(initial=0.0))
        ck, ci, cj = pairs_within(pos[:-1], radius + 2.0 * vmax * float(w.max()))
        same = groups[ci] == groups[cj]
        ck, ci, cj = ck[same], ci[same], cj[same]
        between = _between_samples(trace, opts, facts, groups, (ck, ci, cj), radius, w, extra,
                                   lambda k, g: bool(sample_ok[k, g] and sample_ok[k + 1, g]), "")
    verdict = _verdict(pid, facts, samples, between, opts, extra, "proximity graph")
    substeps = ROBUSTNESS_SUBSTEPS if opts.between_samples else 0
    graded = [arc_bottleneck(trace, facts.members[g], substeps) for g in multi
              if len(facts.members[g]) <= BOTTLENECK_LIMIT]
    return verdict.graded(radius - max(graded)) if graded else verdict


def _maintained_edges(trace) -> tuple[list[np.ndarray], int]:
    """Same-group maintained edges of each step, and the number of cross-group edges left out."""
    groups = group_of(trace)
    out, cross = [], 0
    for e in trace.edges:
        e = np.asarray(e, dtype=int).reshape(-1, 2)
        same = groups[e[:, 0]] == groups[e[:, 1]] if len(e) else np.empty(0, dtype=bool)
        cross += int((~same).sum())
        out.append(e[same])
    return out, cross


def check_maintained_connectivity(trace, options: Options | None = None) -> Verdict:
    """``connectivity.maintained``: the maintained graph of every step (``edges.csv``,
    after the step's auction), restricted to edges within R_s, keeps each group
    connected over its period [t_k, t_{k+1}].

    NOT_APPLICABLE when the trace has no ``edges.csv``.  Margin as for
    ``connectivity.proximity``.
    """
    opts = Options.from_mapping(options)
    pid = "connectivity.maintained"
    if trace.edges is None:
        return Verdict.not_applicable(pid, "the trace has no edges.csv (no maintained graph recorded)", "1")
    facts = _Facts(trace)
    groups = facts.groups
    radius = float(trace.scenario.params.sensing_radius)
    pos = trace.poses[..., :2]
    t = np.asarray(trace.t, float)
    per_step, cross = _maintained_edges(trace)
    multi = [g for g, mem in facts.members.items() if len(mem) >= 2]
    samples: list[_Finding] = []
    sample_ok: dict[tuple[int, int], bool] = {}
    overlong_at_samples = 0
    for k, e in enumerate(per_step):
        length = np.linalg.norm(pos[k, e[:, 0]] - pos[k, e[:, 1]], axis=1) if len(e) else np.empty(0)
        overlong_at_samples += int((length > radius).sum())
        e_in = e[length <= radius]
        eg = groups[e_in[:, 0]] if len(e_in) else np.empty(0, dtype=int)
        for g in multi:
            f = facts.of(g, e_in[eg == g])
            sample_ok[(k, g)] = f.connected
            mem = facts.members[g]
            agents = tuple(int(mem[q]) for q in f.smallest_component)
            samples.append(_Finding(k, 0, float(t[k]), g, f, agents, Semantics.SAMPLE,
                                    _note(f, mem) + " (maintained edges within R_s)"))
    between: list[_Finding] = []
    extra = {"cross_group_edges_ignored": cross, "overlong_edges_at_samples": overlong_at_samples,
             "periods_with_crossings": 0}
    if opts.between_samples and per_step and multi:
        ck = np.concatenate([np.full(len(e), k, dtype=int) for k, e in enumerate(per_step)])
        allpairs = np.vstack(per_step) if per_step else np.empty((0, 2), dtype=int)
        ci, cj = allpairs[:, 0], allpairs[:, 1]
        w = periods(trace)
        between = _between_samples(trace, opts, facts, groups, (ck, ci, cj), radius, w, extra,
                                   lambda k, g: sample_ok[(k, g)], " (maintained edges within R_s)")
    verdict = _verdict(pid, facts, samples, between, opts, extra, "maintained graph")
    # the maintained edges never leave a group: one forest per step, a tree per group
    widest = max((maintained_bottleneck(pos[k], e, parts=len(facts.members)) for k, e in enumerate(per_step)),
                 default=None) if multi else None
    return verdict if widest is None else verdict.graded(radius - min(widest, 2.0 * radius))


def check_edge_range(trace, options: Options | None = None) -> Verdict:
    """``connectivity.edge-range``: every maintained edge of step k stays within
    R_s over its period [t_k, t_{k+1}] (the connectivity barrier (3f) keeps
    it so; a longer edge carries no communication).

    Returns
    -------
    Verdict
        Margin (m) = R_s minus the longest maintained edge over continuous
        time (certified maximum along the held-input arcs).  NOT_APPLICABLE
        without ``edges.csv`` or when it holds no edge.  ``details``:
        ``certified_margin``, R_s minus the certified upper bound on the
        longest edge (the margin to within ``distance_tolerance``, or less
        when ``search_exhausted``: ``max_depth`` stopped the search first).
    """
    opts = Options.from_mapping(options)
    pid = "connectivity.edge-range"
    if trace.edges is None:
        return Verdict.not_applicable(pid, "the trace has no edges.csv (no maintained graph recorded)", "m")
    radius = float(trace.scenario.params.sensing_radius)
    ck = np.concatenate([np.full(len(e), k, dtype=int) for k, e in enumerate(trace.edges)]) if trace.edges else np.empty(0, int)
    if len(ck) == 0:
        return Verdict.not_applicable(pid, "edges.csv holds no edge", "m")
    allpairs = np.vstack([np.asarray(e, dtype=int).reshape(-1, 2) for e in trace.edges])
    ci, cj = allpairs[:, 0], allpairs[:, 1]
    pos = trace.poses[..., :2]
    t = np.asarray(trace.t, float)
    start = pos[ck, ci] - pos[ck, cj]
    f0 = np.linalg.norm(start, axis=1)
    f1 = np.linalg.norm(pos[ck + 1, ci] - pos[ck + 1, cj], axis=1)
    values, s_at, evaluations = np.maximum(f0, f1), np.where(f0 >= f1, 0.0, 1.0), 0
    certified, exhausted = float(values.max()), False  # the certified longest edge, and whether max_depth cut it short
    w = periods(trace)
    if opts.between_samples:
        ends = arc_ends(trace)
        end = ends[ck, ci] - ends[ck, cj]
        v, acc = speeds(trace.controls), accelerations(trace.controls)
        pose_i, pose_j = trace.poses[ck, ci], trace.poses[ck, cj]
        ctrl_i, ctrl_j = trace.controls[ck, ci], trace.controls[ck, cj]

        def position(idx: np.ndarray, s: np.ndarray) -> np.ndarray:
            return arc_positions(pose_i[idx], ctrl_i[idx], s) - arc_positions(pose_j[idx], ctrl_j[idx], s)

        cutoff = min(radius, float(values.max()))
        res = certified_maximum(w[ck], v[ck, ci] + v[ck, cj], acc[ck, ci] + acc[ck, cj], position, start, end,
                                cutoff=cutoff, tol=opts.distance_tolerance, max_depth=opts.max_depth)
        evaluations, exhausted = res.evaluations, res.exhausted
        certified = max(certified, float(res.bound.max()))
        inner = res.value > values
        values = np.where(inner, res.value, values)
        s_at = np.where(inner, res.s / w[ck], s_at)
    worst = int(np.argmax(values))
    margin = radius - float(values[worst])

    def witness(q: int, note: str) -> Witness:
        frac = float(s_at[q])
        if frac <= 0.0 or frac >= 1.0:
            step = int(ck[q]) + (1 if frac >= 1.0 else 0)
            return Witness(step=step, t=float(t[step]), agents=(int(ci[q]), int(cj[q])), value=float(values[q]),
                           semantics=Semantics.SAMPLE, note=note)
        return Witness(step=int(ck[q]), t=float(t[ck[q]] + frac * w[ck[q]]), agents=(int(ci[q]), int(cj[q])),
                       value=float(values[q]), semantics=Semantics.BETWEEN_SAMPLES, note=note)

    over = values > radius
    sample_over = (f0 > radius) | (f1 > radius)
    details = {"edges_checked": int(len(ck)), "over_at_samples": int((over & sample_over).sum()),
               "over_between_samples_only": int((over & ~sample_over).sum()), "evaluations": int(evaluations),
               "search_exhausted": exhausted, "certified_margin": radius - certified,
               "semantics": "continuous time (held-input arcs)" if opts.between_samples else "samples only"}
    worst_w = witness(worst, f"longest maintained edge {values[worst]:.6g} m (R_s = {radius:g} m)")
    if over.any():
        first = int(np.flatnonzero(over)[np.lexsort((values[over] * -1, s_at[over], ck[over]))[0]])
        fw = witness(first, f"maintained edge {values[first]:.6g} m > R_s = {radius:g} m")
        msg = (f"maintained edge ({ci[first]}, {cj[first]}) reaches {values[first]:.6g} m > R_s = {radius:g} m at step "
               f"{ck[first]}; {int(over.sum())} edge-periods too long ({details['over_between_samples_only']} only between samples)")
        return Verdict(pid, Status.VIOLATED, margin, msg, fw, worst_w, "m", int(over.sum()), details)
    msg = f"every maintained edge stays within R_s = {radius:g} m (longest {values[worst]:.6g} m)"
    return Verdict(pid, Status.HOLDS, margin, msg, worst_w, worst_w, "m", 0, details)
