"""How step-wise conformance combines the branch searches of a step
(falsify.conformance.check): successor hypotheses deduplicated by their
discrete state and ranked by the near-ties they took, the budget notes that
turn a verdict inconclusive, and which branch a non-conformance is read from.

The per-hypothesis search (``branches.explore``) is scripted here, so that
each rule of the combination is tested on its own with hand-chosen branches;
the searches themselves are tested in test_conformance*.py."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import pytest

import reference
from falsify.conformance import Aspect, ConformanceOptions, ConformanceStatus, check_conformance
from falsify.conformance import check as check_module
from falsify.conformance.branches import Branch, Hypothesis, StepSearch
from falsify.conformance.observation import Difference
from falsify.controllers import ControllerSpec
from reference.decisions import DecisionKind, DecisionRecord

CBF = ControllerSpec("cbfqp", "daqp")
STEPS = 4


@dataclass(frozen=True)
class Snap:
    """A reference state whose discrete part is ``name``."""

    name: str

    def discrete_key(self) -> str:
        return self.name


@pytest.fixture(scope="module")
def scenario() -> reference.Scenario:
    return reference.scenario_from_json({
        "schema": "scenario/1", "name": "pair", "params": {},
        "agents": [{"start": [1.0, 2.0, 0.0], "goal": [3.0, 2.0], "group": 0},
                   {"start": [1.0, 2.6, 0.0], "goal": [3.0, 2.6], "group": 0}], "obstacles": []})


@pytest.fixture(scope="module")
def trace(scenario) -> reference.Trace:
    """The reference's trace, with an (empty) maintained graph and planner
    columns recorded: every discrete output is in it."""
    own = reference.simulate(scenario, CBF.build(scenario), steps=STEPS)
    columns = {c: np.full((STEPS + 1, 2), -1.0) for c in ("leader", "temp_goal_x", "temp_goal_y")}
    return reference.Trace(**{**own.__dict__, "edges": tuple(np.zeros((0, 2), dtype=int) for _ in range(STEPS)),
                              "columns": columns})


def bare(trace: reference.Trace) -> reference.Trace:
    """The trace without its maintained graph and planner columns."""
    return reference.Trace(**{**trace.__dict__, "edges": None, "columns": {}})


def tie(agent: int, *, forced: bool = False, near: bool = True) -> DecisionRecord:
    return DecisionRecord(DecisionKind.NEIGHBOUR, (agent, agent + 1), "in_range", True, (False,) if near else (),
                          1e-12, 1e-9, "m", forced=forced)


def branch(trace: reference.Trace, k: int, name: str, *, differences=(), records=(), settled=frozenset(),
           offset: np.ndarray | None = None, problems=None) -> Branch:
    """A reference branch at step ``k``: the candidate's own controls (plus ``offset``)."""
    controls = np.array(trace.controls[k], dtype=float, copy=True)
    if offset is not None:
        controls += offset
    decision = reference.Decision(controls=controls, problems=problems)
    return Branch((), decision, tuple(differences), frozenset(settled), tuple(records), Snap(name))


def controls_off(agent: int, gap: float) -> Difference:
    return Difference(Aspect.CONTROLS, agent, [0.0, 0.0], [gap, 0.0], gap)


class Script:
    """Stands in for ``explore``: the search of hypothesis ``h`` at step k is
    ``plan(k, name of h's snapshot)``; every call is recorded."""

    def __init__(self, plan: Callable[[int, str], StepSearch]) -> None:
        self.plan = plan
        self.calls: list[tuple[int, str, dict[str, Any]]] = []

    def __call__(self, steerable, hypothesis: Hypothesis, state, observation, **options) -> StepSearch:
        name = "start" if hypothesis.snapshot is None or not isinstance(hypothesis.snapshot, Snap) \
            else hypothesis.snapshot.name
        self.calls.append((state.step, name, options))
        return self.plan(state.step, name)


@pytest.fixture
def script(monkeypatch) -> Callable[[Callable[[int, str], StepSearch]], Script]:
    def install(plan):
        s = Script(plan)
        monkeypatch.setattr(check_module, "explore", s)
        return s
    return install


def matching(trace, k, *names, exhausted=False, runs=1) -> StepSearch:
    """A search whose branches ``names`` all match the candidate (the first is the default)."""
    found = [branch(trace, k, n) for n in names]
    return StepSearch(found[0], found, runs, exhausted)


def failing(trace, k, *, exhausted=False, runs=3, closest: Branch | None = None) -> StepSearch:
    default = branch(trace, k, "default-miss", differences=(controls_off(0, 0.5),), records=(tie(0),),
                     offset=np.array([[0.5, 0.0], [0.0, 0.0]]))
    return StepSearch(default, [], runs, exhausted, closest)


# --- which hypotheses survive a step ------------------------------------------------------------------------------

def test_branches_with_the_same_discrete_state_are_one_hypothesis_and_later_ones_still_count(trace, script):
    """Three matching branches, the first two with the same discrete state:
    two hypotheses follow, the third branch's among them."""
    s = script(lambda k, h: matching(trace, k, "a", "a", "b") if k == 0 else matching(trace, k, h))
    report = check_conformance(trace, CBF)
    assert report.status is ConformanceStatus.CONFORMS and report.steps == STEPS
    assert report.max_hypotheses == 2 and report.reference == CBF.label
    assert sorted(h for k, h, _ in s.calls if k == 1) == ["a", "b"]


def test_hypotheses_with_fewer_near_ties_taken_are_kept_first(trace, script):
    """Of three successors only two fit the budget: the two that left the
    reference's own rule fewest times."""
    def plan(k, h):
        if k == 0:
            plain = branch(trace, 0, "plain")
            once = Branch(((("neighbour", (0, 1), "in_range"), False),), plain.decision, (), frozenset(),
                          (tie(0, forced=True),), Snap("once"))
            twice = Branch((), plain.decision, (), frozenset(), (tie(0, forced=True), tie(1, forced=True)),
                           Snap("twice"))
            return StepSearch(twice, [twice, once, plain], 3)
        return matching(trace, k, h)
    s = script(plan)
    report = check_conformance(trace, CBF, ConformanceOptions(max_hypotheses=2))
    assert sorted(h for k, h, _ in s.calls if k == 1) == ["once", "plain"]
    assert report.max_hypotheses == 2
    # the report's near-ties taken are those of the best-ranked hypothesis
    assert report.taken == ()


def test_as_many_branches_as_the_budget_is_no_truncation(trace, script):
    """Two successors with room for two, then a control difference: the verdict
    is a non-conformance, not an inconclusive one."""
    script(lambda k, h: matching(trace, k, "a", "b") if k == 0 else
           (failing(trace, k) if k == 2 else matching(trace, k, h)))
    report = check_conformance(trace, CBF, ConformanceOptions(max_hypotheses=2))
    assert report.status is ConformanceStatus.NONCONFORMING
    assert (report.steps, report.first.step, report.max_hypotheses, report.note) == (3, 2, 2, "")


def test_more_branches_than_the_budget_make_a_later_non_conformance_inconclusive(trace, script):
    script(lambda k, h: matching(trace, k, "a", "b", "c") if k == 1 else
           (failing(trace, k) if k == 3 else matching(trace, k, h)))
    report = check_conformance(trace, CBF, ConformanceOptions(max_hypotheses=2))
    assert report.status is ConformanceStatus.INCONCLUSIVE
    assert report.note == ("more than 2 reference branches fit the trace at step 1 (it does not record enough of "
                           "the discrete state to tell them apart)")
    assert (report.steps, report.first.step, report.max_hypotheses) == (4, 3, 2)


def test_a_non_conformance_reports_the_most_hypotheses_kept(trace, script):
    script(lambda k, h: matching(trace, k, "a", "b", "c") if k == 0 else
           (failing(trace, k) if k == 2 else matching(trace, k, h)))
    report = check_conformance(trace, CBF)
    assert report.status is ConformanceStatus.NONCONFORMING
    assert report.max_hypotheses == 3


def test_a_hypothesis_that_fails_is_dropped_while_another_goes_on(trace, script):
    s = script(lambda k, h: matching(trace, k, "a", "b") if k == 0 else
               (failing(trace, k) if h == "a" else matching(trace, k, h)))
    report = check_conformance(trace, CBF)
    assert report.status is ConformanceStatus.CONFORMS and report.steps == STEPS
    assert [h for k, h, _ in s.calls if k == STEPS - 1] == ["b"]


# --- the branch budget --------------------------------------------------------------------------------------------

def test_a_budget_that_ran_out_for_any_hypothesis_makes_the_failure_inconclusive(trace, script):
    """At step 2 the first hypothesis ran out of branches and the second did
    not; neither matches: the branch the candidate took may be one not run."""
    script(lambda k, h: matching(trace, k, "a", "b") if k == 0 else
           (failing(trace, k, exhausted=(h == "a")) if k == 2 else matching(trace, k, h)))
    report = check_conformance(trace, CBF, ConformanceOptions(max_runs=5))
    assert report.status is ConformanceStatus.INCONCLUSIVE
    assert report.note == "the branch budget (5 runs) ran out at step 2"
    assert report.steps == 3 and report.first.step == 2


def test_a_budget_that_ran_out_with_a_match_on_a_recorded_trace_leaves_the_verdict_firm(trace, script):
    """The trace records every discrete output: a match is the candidate's branch."""
    script(lambda k, h: matching(trace, k, h if k else "a", exhausted=True) if k < 2 else failing(trace, k))
    report = check_conformance(trace, CBF)
    assert report.status is ConformanceStatus.NONCONFORMING and report.note == ""


def test_a_budget_that_ran_out_with_a_match_on_a_bare_trace_is_noted_at_its_first_step(trace, script):
    """Without the discrete state the candidate's branch may be one the budget
    left out: the note names the first step where that happened."""
    script(lambda k, h: matching(trace, k, h if k else "a", exhausted=True) if k < 2 else failing(trace, k))
    report = check_conformance(bare(trace), CBF, ConformanceOptions(max_runs=7))
    assert report.status is ConformanceStatus.INCONCLUSIVE
    assert report.note == ("the branch budget (7 runs) ran out at step 0, and the trace does not record enough of "
                           "the discrete state to tell which branch it took")


def test_a_bare_trace_whose_searches_kept_their_budget_fails_firmly(trace, script):
    script(lambda k, h: matching(trace, k, h if k else "a") if k < 2 else failing(trace, k))
    report = check_conformance(bare(trace), CBF)
    assert report.status is ConformanceStatus.NONCONFORMING and report.note == ""


@pytest.mark.parametrize("spec, bare_trace, hidden", [
    (CBF, False, False),                      # stateful reference, every output recorded
    (CBF, True, True),                        # stateful reference, graph and planner columns missing
    (ControllerSpec("nominal"), True, False),  # no state to branch on, whatever the trace lacks
])
def test_the_search_keeps_going_after_a_match_only_for_a_stateful_reference_on_a_bare_trace(trace, script, spec,
                                                                                             bare_trace, hidden):
    s = script(lambda k, h: matching(trace, k, "a"))
    check_conformance(bare(trace) if bare_trace else trace, spec, steps=2)
    assert [options["hidden"] for _, _, options in s.calls] == [hidden, hidden]


def test_the_options_reach_every_search(trace, script):
    s = script(lambda k, h: matching(trace, k, "a"))
    options = ConformanceOptions(tolerance=2e-3, max_runs=9)
    check_conformance(trace, CBF, options, steps=1)
    (_, _, passed), = s.calls
    assert (passed["tolerance"], passed["max_runs"], passed["tolerances"]) == (2e-3, 9, options.tolerances)
    assert passed["arbiter"] is not None
    check_conformance(trace, CBF, ConformanceOptions(arbiter=False), steps=1)
    assert s.calls[-1][2]["arbiter"] is None


# --- what a non-conformance is read from --------------------------------------------------------------------------

def test_a_non_conformance_is_read_from_the_closest_branch(trace, script):
    near = branch(trace, 1, "near", differences=(controls_off(1, 0.02),), records=(tie(0, forced=True), tie(1)),
                  offset=np.array([[0.0, 0.0], [0.02, 0.0]]))
    script(lambda k, h: failing(trace, k, closest=near, runs=6) if k == 1 else matching(trace, k, "a"))
    seen = []
    report = check_conformance(trace, CBF, on_step=lambda k, d: seen.append((k, d)))
    first = report.first
    assert report.status is ConformanceStatus.NONCONFORMING and first.step == 1
    assert first.differences == near.differences and first.agent == 1
    assert first.following == (tie(0, forced=True),)
    # near-ties and runs are the default branch's and the search's
    assert first.near_ties == (tie(0),) and first.branches_tried == 6
    assert seen[-1] == (1, near.decision)


def test_without_a_closest_branch_the_default_is_reported(trace, script):
    script(lambda k, h: failing(trace, k) if k == 1 else matching(trace, k, "a"))
    report = check_conformance(trace, CBF)
    assert report.first.differences == (controls_off(0, 0.5),) and report.first.following == ()


def test_a_non_conformance_carries_the_qp_of_the_first_agent_whose_control_differs(trace, script):
    class Problem:
        def __init__(self, agent):
            self.agent = agent

        def to_json(self):
            return {"agent": self.agent, "rows": [[1.0, 2.0]]}

    problems = (Problem(0), Problem(1))
    leaders = Difference(Aspect.LEADERS, 0, 1, -1, 1.0)
    near = branch(trace, 0, "near", differences=(leaders, controls_off(1, 0.3)), problems=problems)
    script(lambda k, h: failing(trace, k, closest=near))
    report = check_conformance(trace, CBF)
    assert report.first.problem == {"agent": 1, "rows": [[1.0, 2.0]]}
    # the agent the report names is the first difference's
    assert report.first.agent == 0 and report.first.aspect == "leaders"


# --- what a conforming run counts ---------------------------------------------------------------------------------

def test_near_ties_are_counted_from_each_step_own_branch_of_the_first_hypothesis(trace, script):
    def plan(k, h):
        found = matching(trace, k, h if k else "a")
        found.default = branch(trace, k, "own", records=(tie(0), tie(1), tie(0, near=False)))
        return found
    script(plan)
    assert check_conformance(trace, CBF).near_ties == 2 * STEPS


def test_settled_agents_count_and_leave_the_largest_control_difference(trace, script):
    """Agent 1's reference control is 0.3 off but settled by the exact
    re-solve; agent 0's is 4e-4 off: the largest difference is agent 0's."""
    def plan(k, h):
        found = branch(trace, k, "a", settled={1} if k == 2 else (), offset=np.array(
            [[-4e-4 if k == 2 else 0.0, 0.0], [-0.3 if k == 2 else 0.0, 0.0]]))
        return StepSearch(found, [found], 1)
    script(plan)
    report = check_conformance(trace, CBF)
    assert report.settled == 1
    assert report.max_control_gap == pytest.approx(4e-4, abs=1e-12)


def test_the_near_ties_a_hypothesis_took_accumulate_over_the_steps(trace, script):
    def plan(k, h):
        found = branch(trace, k, f"at-{k}", records=(tie(k % 2, forced=True), tie(1)) if k in (0, 2) else ())
        return StepSearch(found, [found], 1)
    script(plan)
    report = check_conformance(trace, CBF)
    assert [(b.step, b.record) for b in report.taken] == [(0, tie(0, forced=True)), (2, tie(0, forced=True))]


def test_with_several_hypotheses_the_counts_and_the_failure_are_the_first_hypothesis(trace, script):
    """Step 1 explores "a" (the first successor of step 0) and then "b": the
    near-ties, the largest control difference and a non-conformance are read
    off the search of "a"."""
    def plan(k, h):
        if k == 0:
            return matching(trace, 0, "a", "b")
        if k == 1:
            first = branch(trace, 1, h, records=(tie(0),) * (1 if h == "a" else 5),
                           offset=np.array([[-2e-4 if h == "a" else -7e-4, 0.0], [0.0, 0.0]]))
            return StepSearch(first, [first], 1)
        miss = failing(trace, k, runs=4 if h == "a" else 9)
        return miss
    script(plan)
    report = check_conformance(trace, CBF)
    assert report.status is ConformanceStatus.NONCONFORMING and report.first.step == 2
    assert report.near_ties == 1 + 1  # step 1's own branch of "a", step 2's default
    assert report.max_control_gap == pytest.approx(2e-4, abs=1e-12)
    assert report.first.branches_tried == 4


def test_the_counts_of_a_step_are_those_of_its_first_matching_branch(trace, script):
    def plan(k, h):
        offsets = (np.array([[-1e-4, 0.0], [0.0, 0.0]]), np.array([[-6e-4, 0.0], [-0.2, 0.0]]))
        first, second = (branch(trace, k, n, offset=o, settled={1} if n == "b" else ())
                         for n, o in zip("ab", offsets))
        return StepSearch(first, [first, second], 2)
    script(plan)
    report = check_conformance(trace, CBF, steps=1)
    assert (report.settled, report.max_control_gap) == (0, pytest.approx(1e-4, abs=1e-12))
