"""The reference's step at a candidate's state, along every near-tie branch.

One *hypothesis* is a state of the reference controller (its maintained
graph, goals, planner modes, ...) consistent with the candidate so far.  At
step k the reference is restored to it, given the candidate's state (and its
last applied controls as u_prev), and stepped; when its decision differs
from the candidate's, the step is re-run with the near-ties of the run taken
the other way, breadth first (``reference.decisions``: a forced choice is
only ever one of a near-tie's alternatives).  Every branch whose decision
matches the candidate's is a successor hypothesis.  Branches that differ
only in what the candidate did not record (an edge the candidate's trace
does not list) are kept side by side until the trajectory tells them apart.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

import reference
from reference.decisions import DecisionKey, DecisionKind, DecisionLog, DecisionRecord, TieTolerances
from reference.events import AuctionEvent

from .observation import Aspect, Difference, Observation, control_gaps, differences

__all__ = ["SolveCache", "Steerable", "Hypothesis", "Branch", "StepSearch", "explore"]


def _problem_key(problem: Any) -> tuple:
    arrays = (problem.pose, problem.goal, problem.u_prev, problem.neighbour_ids, problem.neighbour_poses,
              problem.neighbour_controls, problem.obstacle_ids, problem.obstacle_points, problem.obstacle_curvature)
    return (problem.agent, problem.n_connected, problem.params, *(np.asarray(a).tobytes() for a in arrays))


class SolveCache:
    """A QP solver that answers a repeated problem from memory.

    Branch re-runs of one step repeat most of the step's QP solves; the
    cache makes them cost one solve each, and makes every branch see exactly
    the same solutions (cleared at every step).
    """

    def __init__(self, inner: Any) -> None:
        self.inner = inner
        self.memo: dict[tuple, Any] = {}

    def clear(self) -> None:
        self.memo.clear()

    def solve(self, problem: Any) -> Any:
        key = _problem_key(problem)
        if key not in self.memo:
            self.memo[key] = self.inner.solve(problem)
        return self.memo[key]

    def solve_many(self, problems: Sequence[Any]) -> list[Any]:
        keys = [_problem_key(p) for p in problems]
        missing = [k for k, key in enumerate(keys) if key not in self.memo]
        many = getattr(self.inner, "solve_many", None)
        if missing:
            todo = [problems[k] for k in missing]
            answers = list(many(todo)) if callable(many) else [self.inner.solve(p) for p in todo]
            for k, answer in zip(missing, answers):
                self.memo[keys[k]] = answer
        return [self.memo[key] for key in keys]


class Steerable:
    """A reference controller driven step by step along a candidate's states.

    Wraps a built-in controller: its QP solver goes behind a :class:`SolveCache`;
    controllers without state (``nominal``) need no snapshot.
    """

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.cache = None
        if hasattr(controller, "solver"):
            self.cache = SolveCache(controller.solver)
            controller.solver = self.cache
        self.stateful = all(hasattr(controller, m) for m in ("snapshot", "restore", "align"))

    def new_step(self) -> None:
        if self.cache is not None:
            self.cache.clear()

    def snapshot(self) -> Any:
        return self.controller.snapshot() if self.stateful else None

    def key(self, snapshot: Any) -> Any:
        discrete = getattr(snapshot, "discrete_key", None)
        return discrete() if callable(discrete) else None

    def run(self, snapshot: Any, state: reference.State, log: DecisionLog) -> reference.Decision:
        if self.stateful:
            if state.step > 0:
                self.controller.restore(snapshot)
            self.controller.align(state)
        try:
            return self.controller.step(state, log)
        except TypeError:  # a stateless controller without decisions
            return self.controller.step(state)


@dataclass(frozen=True)
class Hypothesis:
    """A state of the reference consistent with the candidate so far.

    Attributes
    ----------
    snapshot : controller state before the next step (None at step 0 or stateless)
    taken : tuple of (step, DecisionRecord)
        The near-ties at which this hypothesis took another branch than the
        reference's own rule.
    """

    snapshot: Any
    taken: tuple[tuple[int, DecisionRecord], ...] = ()


@dataclass(frozen=True, eq=False)
class Branch:
    """One run of the reference's step with some near-ties forced."""

    forced: tuple[tuple[DecisionKey, Any], ...]
    decision: reference.Decision
    differences: tuple[Difference, ...]
    settled: frozenset[int]
    records: tuple[DecisionRecord, ...]
    snapshot: Any

    @property
    def conforms(self) -> bool:
        return not self.differences


@dataclass
class StepSearch:
    """What exploring one hypothesis at one step found.

    ``closest`` is the non-matching branch with the fewest differing discrete
    outputs, then agents with a control difference (the default on ties).
    """

    default: Branch
    matches: list[Branch] = field(default_factory=list)
    runs: int = 0
    exhausted: bool = False  # the branch budget ran out with branches left
    closest: Branch | None = None


# near-ties that change a QP instance (who is a neighbour, which obstacle is in range)
_PROBLEM_KINDS = frozenset({DecisionKind.NEIGHBOUR, DecisionKind.OBSTACLE})


def _settle(decision: reference.Decision, observation: Observation, params: reference.Params, tolerance: float,
            arbiter: Any) -> frozenset[int]:
    """Agents whose control difference an exact re-solve of the reference's own
    QP instance settles in the candidate's favour (the reference solver was
    inexact there)."""
    if arbiter is None or decision.problems is None:
        return frozenset()
    gaps = control_gaps(decision, observation, params)
    settled = set()
    for a in np.flatnonzero(gaps > tolerance):
        problem = decision.problems[int(a)]
        if problem is None:
            continue
        exact = arbiter.solve(problem)
        if exact.status.ok:
            u = reference.clip_controls(np.asarray(exact.u, dtype=float)[None], params.v_max, params.omega_max)[0]
            if float(np.abs(u - observation.controls[a]).max()) <= tolerance:
                settled.add(int(a))
    return frozenset(settled)


def _winner_key(group: int) -> DecisionKey:
    return (DecisionKind.AUCTION_WINNER.value, (int(group),), "argmax")


def _choice_key(agent: int) -> DecisionKey:
    return (DecisionKind.AUCTION_CHOICE.value, (int(agent),), "argmax")


def _group_hints(event: AuctionEvent, after: set[tuple[int, int]], observation: Observation
                 ) -> list[dict[DecisionKey, Any]]:
    """Ways (forced decisions) for one group's auction to take the candidate's branch.

    With the candidate's own ``auction`` event of the group: its choices (4a)
    and its winner.  Without it: the edge the candidate's graph lost, removed
    by either of its agents as a mutual choice (so that the boost K_i of (4b)
    is the candidate's too).  The log takes a forced decision only where it
    is a near-tie of that run, so a hint can never leave the rule.  ``[{}]``
    when nothing is to be forced.
    """
    group = event.group
    theirs = next((e for e in observation.events
                   if e.get("kind") == "auction" and int(e.get("group", -1)) == group), None)
    if theirs is not None:
        # every choice and the winner, also those the default run already shares: forcing
        # other choices changes the bids (the boost K_i of (4b)), and with them the winner;
        # a forced value that the run takes anyway is not a branch (DecisionLog)
        hint = {_choice_key(int(a)): int(c) for a, c in (theirs.get("choices") or {}).items() if c is not None}
        if theirs.get("winner") is not None:
            hint[_winner_key(group)] = int(theirs["winner"])
        return [hint]
    if observation.edges is None:
        return [{}]
    members = {a for a, _ in event.bids}
    removed = event.removed
    before = after | ({tuple(sorted(removed))} if removed else set())
    lost = sorted(e for e in before - observation.edges if e[0] in members)
    if not lost:
        return [{(DecisionKind.AUCTION_ACCEPT.value, (group,), "min_bid"): False}] if removed else [{}]
    a, b = lost[0]
    return [{_winner_key(group): w, _choice_key(w): c, _choice_key(c): w} for w, c in ((a, b), (b, a))]


def _auction_hints(default: Branch, observation: Observation, limit: int = 16) -> list[dict[DecisionKey, Any]]:
    """Forced decisions that make the reference's auctions take the candidate's
    branches (:func:`_group_hints`), combined over the groups."""
    if default.decision.maintained_edges is None:
        return []
    after = {(int(i), int(j)) for i, j in np.asarray(default.decision.maintained_edges).reshape(-1, 2)}
    per_group = [_group_hints(e, after, observation) for e in default.decision.events if isinstance(e, AuctionEvent)]
    if not per_group:
        return []
    combined = []
    for parts in itertools.islice(itertools.product(*per_group), limit):
        merged = {k: v for part in parts for k, v in part.items()}
        if merged:
            combined.append(merged)
    return combined


def _distance(diffs: Sequence[Difference]) -> tuple[int, int]:
    """(differing discrete items, agents with a control difference): how far a branch is from the candidate."""
    discrete = sum(d.items for d in diffs if d.aspect is not Aspect.CONTROLS)
    controls = sum(d.items for d in diffs if d.aspect is Aspect.CONTROLS)
    return discrete, controls


def explore(steerable: Steerable, hypothesis: Hypothesis, state: reference.State, observation: Observation, *,
            params: reference.Params, tolerance: float, tolerances: TieTolerances, arbiter: Any = None,
            max_runs: int = 32, hidden: bool = True) -> StepSearch:
    """Run the reference's step from ``hypothesis`` along its near-tie branches.

    The default branch runs first.  While no branch matches the candidate,
    the near-ties that make the auctions remove the edges the candidate's
    graph lost are tried first; then the near-ties of every branch are taken
    the other way, best first (fewest differing discrete outputs, then
    fewest agents with a control difference).  A forced near-tie that takes
    the branch further from the candidate's discrete outputs is not followed
    further.
    When ``hidden`` (the candidate's trace does not record every discrete
    output, so the branch it took may not show in this step), the search
    goes on after a match, up to ``max_runs`` runs, and every match is kept.
    """
    counter = itertools.count()
    queue: list = [((0, 0), 0, next(counter), {})]
    seen: set[frozenset] = {frozenset()}
    search: StepSearch | None = None
    narrowed = False
    while queue:
        if search is not None and search.runs >= max_runs:
            search.exhausted = True
            break
        parent_distance, depth, _, forced = heapq.heappop(queue)
        log = DecisionLog(tolerances, forced)
        decision = steerable.run(hypothesis.snapshot, state, log)
        diffs = differences(decision, observation, params, tolerance)
        settled = frozenset()
        if diffs and all(d.aspect is Aspect.CONTROLS for d in diffs):
            settled = _settle(decision, observation, params, tolerance, arbiter)
            diffs = differences(decision, observation, params, tolerance, settled=settled)
        snapshot = steerable.snapshot()
        branch = Branch(tuple(forced.items()), decision, tuple(diffs), settled, tuple(log.records), snapshot)
        if search is None:
            search = StepSearch(branch)
        search.runs += 1
        if branch.conforms:
            search.matches.append(branch)
            if not hidden:
                break
        distance = _distance(diffs)
        if forced and distance[0] > parent_distance[0]:
            continue  # the forced near-tie led away from the candidate's discrete outputs
        if not forced:
            for hint in _auction_hints(branch, observation):
                tag = frozenset(hint.items())
                if tag not in seen:
                    seen.add(tag)
                    heapq.heappush(queue, ((-1, 0), 1, next(counter), hint))
        if search.closest is None or distance < _distance(search.closest.differences):
            search.closest = branch
        # with every recorded discrete output matching, only a different QP instance can
        # still explain a control difference: every other near-tie shows in those outputs,
        # so the search narrows to this branch's QP-instance near-ties
        problem_only = not hidden and distance[0] == 0
        if problem_only and not narrowed:
            narrowed = True
            queue = []
        for record in log.near_ties:
            if record.key in forced or record.forced or (problem_only and record.kind not in _PROBLEM_KINDS):
                continue
            for alternative in record.alternatives:
                child = {**forced, record.key: alternative}
                tag = frozenset(child.items())
                if tag not in seen:
                    seen.add(tag)
                    heapq.heappush(queue, (distance, depth + 1, next(counter), child))
    assert search is not None
    return search
