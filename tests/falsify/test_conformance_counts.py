"""What a conformance report counts (falsify.conformance.check): the steps
checked, the largest control difference, the agent-steps the exact arbiter
settled, the near-ties met, and the fields of an inconclusive or
non-conforming verdict."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import reference
from falsify.conformance import Aspect, ConformanceOptions, ConformanceStatus, check_conformance
from falsify.conformance.check import ConformanceReport, NearTieBranch, NonConformance, _hidden
from falsify.conformance.observation import Difference
from falsify.controllers import ControllerSpec
from reference.decisions import DecisionKind, DecisionLog, DecisionRecord, TieTolerances

from .branch_candidates import Contrarian, FlipAt

DATA = Path(__file__).resolve().parent / "data"
EXACT = ControllerSpec("hierarchical", "daqp")
CBF_EXACT = ControllerSpec("cbfqp", "daqp")


@pytest.fixture(scope="module")
def row() -> reference.Scenario:
    """Three agents in a row 0.24 m apart near (4, -3), goals 2 m ahead: the
    agent-distance barriers bind from the first step, and every pair is
    within the heading radius (0.5 m, A38) by a margin no rounding decides."""
    return reference.scenario_from_json({
        "schema": "scenario/1", "name": "row", "params": {},
        "agents": [{"start": [4.0, -3.0, 0.0], "goal": [6.0, -3.0], "group": 0},
                   {"start": [4.24, -3.0, 0.0], "goal": [6.0, -2.7], "group": 0},
                   {"start": [4.48, -3.0, 0.0], "goal": [6.0, -2.4], "group": 0}], "obstacles": []})


@pytest.fixture(scope="module")
def row_trace(row) -> reference.Trace:
    return reference.simulate(row, CBF_EXACT.build(row), steps=10)


@pytest.fixture(scope="module")
def disc() -> reference.Scenario:
    return reference.load_scenario(DATA / "three-agents-one-disc.json")


class Nudged:
    """The reference, with agent ``agent``'s turn rate moved ``by`` towards 0 at step ``step``."""

    def __init__(self, scenario: reference.Scenario, step: int, agent: int, by: float) -> None:
        self.inner = CBF_EXACT.build(scenario)
        self.at, self.agent, self.by = step, agent, by

    def step(self, state: reference.State) -> reference.Decision:
        d = self.inner.step(state)
        if state.step != self.at:
            return d
        controls = np.array(d.controls, dtype=float, copy=True)
        omega = controls[self.agent, 1]
        controls[self.agent, 1] = omega - self.by if omega >= 0 else omega + self.by
        return reference.Decision(**{**d.__dict__, "controls": controls})


class _SlowerByOneCentimetre:
    """An inexact reference solver: DAQP's answer with agent 0's speed 0.01 m/s lower."""

    def __init__(self) -> None:
        self.inner = reference.make_solver("daqp")

    def solve(self, problem):
        s = self.inner.solve(problem)
        if problem.agent == 0 and s.status.ok:
            return type(s)(**{**s.__dict__, "u": s.u - np.array([0.01, 0.0])})
        return s


def test_a_step_cap_checks_that_many_steps_and_reports_each_one(row_trace):
    seen = []
    report = check_conformance(row_trace, CBF_EXACT, steps=4, progress=lambda done, total: seen.append((done, total)))
    assert report.status is ConformanceStatus.CONFORMS and report.steps == 4
    assert seen == [(1, 4), (2, 4), (3, 4), (4, 4)]
    assert "at all 4 steps" in report.describe()


def test_a_step_cap_beyond_the_trace_checks_the_whole_trace(row_trace):
    assert check_conformance(row_trace, CBF_EXACT, steps=50).steps == 10


def test_an_exact_replay_counts_nothing(row_trace):
    report = check_conformance(row_trace, CBF_EXACT)
    assert (report.near_ties, report.settled, report.max_control_gap, report.max_hypotheses) == (0, 0, 0.0, 1)
    assert report.taken == () and report.first is None


def test_the_largest_control_difference_below_the_tolerance_is_the_one_of_its_agent_and_step(row):
    """One agent's turn rate off by 0.4 mrad/s at one step: that is the largest
    difference, whatever the other agents and steps (exactly 0) are."""
    trace = reference.simulate(row, Nudged(row, step=3, agent=1, by=4e-4), steps=8)
    report = check_conformance(trace, CBF_EXACT)
    assert report.status is ConformanceStatus.CONFORMS
    assert report.max_control_gap == pytest.approx(4e-4, abs=1e-12)
    assert report.settled == 0


def test_a_difference_above_the_tolerance_is_caught_at_its_step(row):
    trace = reference.simulate(row, Nudged(row, step=5, agent=2, by=5e-3), steps=8)
    report = check_conformance(trace, CBF_EXACT)
    assert report.status is ConformanceStatus.NONCONFORMING
    assert (report.steps, report.first.step, report.first.agent) == (6, 5, 2)
    assert report.first.aspect == "controls" and report.first.problem["agent"] == 2
    # the five conforming steps before it replayed exactly
    assert (report.settled, report.max_control_gap, report.max_hypotheses) == (0, 0.0, 1)


def test_the_exact_arbiter_settles_each_agent_step_an_inexact_reference_gets_wrong(row, row_trace):
    """A reference solver 0.01 m/s slow for agent 0: the exact re-solve sides
    with the candidate at every one of the trace's 10 steps, for agent 0 only."""
    with reference.registered_solver("slower-by-1cm", _SlowerByOneCentimetre):
        inexact = ControllerSpec("cbfqp", "slower-by-1cm")
        report = check_conformance(row_trace, inexact)
        assert report.status is ConformanceStatus.CONFORMS
        assert report.settled == 10
        assert report.max_control_gap == 0.0
        unarbitrated = check_conformance(row_trace, inexact, ConformanceOptions(arbiter=False))
        assert unarbitrated.status is ConformanceStatus.NONCONFORMING
        assert (unarbitrated.first.step, unarbitrated.first.agent) == (0, 0)
        assert unarbitrated.first.differences[0].gap == pytest.approx(0.01, abs=1e-9)


def test_near_ties_are_counted_from_the_reference_own_branch(disc):
    """The mirror-symmetric disc ties the auction at step 0: the report counts
    the near-ties of the reference's own decision log there."""
    log = DecisionLog()
    EXACT.build(disc).step(reference.State(0, 0.0, disc.starts, np.zeros((disc.n_agents, 2))), log)
    expected = sum(1 for r in log.records if r.near_tie)
    assert expected > 0
    trace = reference.simulate(disc, EXACT.build(disc), steps=1)
    assert check_conformance(trace, EXACT).near_ties == expected


def test_a_branch_budget_too_small_for_the_near_ties_is_inconclusive_at_their_step(disc):
    trace = reference.simulate(disc, Contrarian(disc), steps=3)
    report = check_conformance(trace, EXACT, ConformanceOptions(max_runs=1))
    assert report.status is ConformanceStatus.INCONCLUSIVE
    assert report.steps == 1 and report.first.step == 0
    assert report.note == "the branch budget (1 runs) ran out at step 0"
    assert (report.settled, report.max_control_gap, report.max_hypotheses) == (0, 0.0, 1)
    assert report.describe() == f"inconclusive against {EXACT.label} after 1 steps: {report.note}"
    assert (report.reference, report.taken) == (EXACT.label, ())
    assert report.near_ties == _own_near_ties(disc, EXACT, trace, 1)


def test_a_recorded_graph_no_branch_produces_is_caught_without_a_qp(disc):
    own = reference.simulate(disc, EXACT.build(disc), steps=8)
    edges = list(own.edges)
    dropped = tuple(int(v) for v in edges[5][-1])
    edges[5] = edges[5][:-1]
    report = check_conformance(reference.Trace(**{**own.__dict__, "edges": tuple(edges)}), EXACT)
    assert report.status is ConformanceStatus.NONCONFORMING
    assert report.steps == 6 and report.first.step == 5
    assert report.first.aspect == Aspect.MAINTAINED_EDGES.value
    assert report.first.agent is None and report.first.problem is None
    assert list(dropped) in report.first.differences[0].reference


def test_a_sign_flip_reports_the_steps_before_it_as_exact(disc):
    trace = reference.simulate(disc, FlipAt(disc, step=4, agent=1), steps=8)
    report = check_conformance(trace, EXACT)
    assert report.status is ConformanceStatus.NONCONFORMING and report.steps == 5
    assert (report.settled, report.max_control_gap, report.max_hypotheses) == (0, 0.0, 1)


def _record(step_kind=DecisionKind.AUCTION_CHOICE, subject=(1,), chosen=2, alternatives=(0,)):
    return DecisionRecord(step_kind, subject, "argmax", chosen, alternatives, 1e-13, 1e-9, "1", forced=True)


def test_a_non_conformance_names_every_difference_and_the_branch_it_was_seen_on():
    controls = Difference(Aspect.CONTROLS, 3, [0.1, 0.0], [0.2, 0.0], 0.1)
    leaders = Difference(Aspect.LEADERS, 4, 1, 2, 1.0)
    following = (_record(), _record(DecisionKind.NEIGHBOUR, (0, 3), False, (True,)))
    nc = NonConformance(12, (controls, leaders), near_ties=following, branches_tried=3, following=following)
    assert nc.describe() == (
        "step 12: controls: agent 3: candidate [0.1, 0.0] vs reference [0.2, 0.0]; "
        "leaders: agent 4: candidate 1 vs reference 2"
        " even with the reference following auction.choice[1] -> 2, neighbour[0,3] -> False"
        " (2 near-ties, 3 branches tried)")
    assert nc.agent == 3 and nc.aspect == "controls"
    assert NonConformance(2, (controls,)).describe() == "step 2: controls: agent 3: candidate [0.1, 0.0] vs reference [0.2, 0.0]"


def test_a_non_conformance_survives_json_with_and_without_its_problem():
    d = Difference(Aspect.GOALS, None, [1, 2], [1, 3], 1.0)
    bare = NonConformance(5, (d,)).to_json()
    assert bare["problem"] is None and bare["step"] == 5 and bare["following"] == []
    with_problem = NonConformance(5, (d,), problem={"agent": 2}).to_json()
    assert with_problem["problem"] == {"agent": 2}
    assert json.loads(json.dumps(with_problem))["differences"][0]["aspect"] == "goals"


def test_a_conforming_report_lists_the_first_five_steps_of_its_near_ties():
    taken = tuple(NearTieBranch(k, _record()) for k in (9, 3, 3, 14, 20, 31, 40))
    report = ConformanceReport(ConformanceStatus.CONFORMS, "ref", 50, taken=taken, max_control_gap=2.5e-4)
    assert report.describe() == ("conforms to ref at all 50 steps, through 7 near-tie(s) at step(s) 3, 9, 14, 20, 31, ..."
                                 " (largest control difference 0.00025)")
    five = ConformanceReport(ConformanceStatus.CONFORMS, "ref", 50, taken=tuple(NearTieBranch(k, _record())
                                                                                 for k in (3, 9, 14, 20, 31)))
    assert "at step(s) 3, 9, 14, 20, 31 (" in five.describe()
    data = report.to_json()
    assert (data["status"], data["reference"], data["steps"], data["summary"]) == (
        "conforms", "ref", 50, report.describe())
    assert [b["step"] for b in data["taken"]] == [9, 3, 3, 14, 20, 31, 40]
    assert NearTieBranch.from_json(data["taken"][0]) == taken[0]


def test_a_near_tie_branch_reads_as_its_decision_and_survives_json():
    branch = NearTieBranch(4, DecisionRecord(DecisionKind.AUCTION_CHOICE, (1, 2), "argmax", 2, (0, 5), 1e-13, 1e-9, "1",
                                             forced=True))
    assert branch.describe() == "step 4: auction.choice[1,2].argmax took 2 instead of 0 (margin 1e-13 <= 1e-09)"
    data = branch.to_json()
    assert data["step"] == 4 and data["kind"] == "auction.choice"
    assert NearTieBranch.from_json(json.loads(json.dumps(data))) == branch


def test_a_non_conformance_json_has_every_field():
    d = Difference(Aspect.CONTROLS, 1, [0.1, 0.0], [0.2, 0.0], 0.1)
    tie = _record()
    data = NonConformance(7, (d,), near_ties=(tie,), branches_tried=4, problem={"agent": 1}, following=(tie,)).to_json()
    assert data == {"step": 7, "differences": [d.to_json()], "near_ties": [tie.to_json()], "branches_tried": 4,
                    "following": [tie.to_json()], "problem": {"agent": 1}}


def test_a_report_json_has_every_field_and_its_summary():
    first = NonConformance(3, (Difference(Aspect.LEADERS, 2, 0, 1, 1.0),))
    taken = (NearTieBranch(1, _record()),)
    report = ConformanceReport(ConformanceStatus.NONCONFORMING, "ref", 4, first, taken, near_ties=6, settled=2,
                               max_control_gap=1e-5, max_hypotheses=3, note="n")
    data = report.to_json()
    assert data == {"status": "nonconforming", "reference": "ref", "steps": 4, "first": first.to_json(),
                    "taken": [taken[0].to_json()], "near_ties": 6, "settled": 2, "max_control_gap": 1e-5,
                    "max_hypotheses": 3, "note": "n", "summary": report.describe()}
    assert report.describe() == "does not conform to ref at step 3: leaders: agent 2: candidate 0 vs reference 1"
    assert ConformanceReport(ConformanceStatus.CONFORMS, "ref", 4).to_json()["first"] is None


def test_only_a_non_conforming_report_reads_as_a_non_conformance():
    first = NonConformance(3, (Difference(Aspect.LEADERS, 2, 0, 1, 1.0),))
    inconclusive = ConformanceReport(ConformanceStatus.INCONCLUSIVE, "ref", 4, first, note="out of branches")
    assert inconclusive.describe() == "inconclusive against ref after 4 steps: out of branches"
    conforms = ConformanceReport(ConformanceStatus.CONFORMS, "ref", 9, max_control_gap=0.0)
    assert conforms.describe() == "conforms to ref at all 9 steps (largest control difference 0)"


@pytest.mark.parametrize("edges, columns, hidden", [
    (True, ("leader", "temp_goal_x"), False),
    (False, ("leader", "temp_goal_x"), True),
    (True, ("temp_goal_x",), True),
    (True, ("leader",), True),
])
def test_a_trace_hides_the_discrete_state_when_it_lacks_edges_leaders_or_temporary_goals(row_trace, edges, columns,
                                                                                         hidden):
    recorded = tuple(np.zeros((0, 2), dtype=int) for _ in range(row_trace.n_steps))
    trace = reference.Trace(**{**row_trace.__dict__, "edges": recorded if edges else None,
                               "columns": {c: np.zeros((row_trace.n_steps + 1, 3)) for c in columns}})
    assert _hidden(trace) is hidden


def _own_near_ties(scenario, spec, trace, steps, tolerances=TieTolerances()):
    """Near-ties of the reference's own decision logs along its own trace, summed over the steps."""
    controller, total = spec.build(scenario), 0
    for k in range(steps):
        log = DecisionLog(tolerances)
        u_prev = trace.controls[k - 1] if k else np.zeros((scenario.n_agents, 2))
        controller.step(reference.State(k, float(trace.t[k]), trace.poses[k], u_prev), log)
        total += sum(1 for r in log.records if r.near_tie)
    return total


def test_near_ties_are_summed_over_the_steps_under_the_given_tolerances(row, row_trace):
    """With a relative epsilon of 10 every neighbour test of the row is a near-tie, at every step."""
    wide = TieTolerances(relative=10.0)
    expected = _own_near_ties(row, CBF_EXACT, row_trace, 10, wide)
    assert expected > _own_near_ties(row, CBF_EXACT, row_trace, 9, wide) > 0
    assert check_conformance(row_trace, CBF_EXACT, ConformanceOptions(tolerances=wide)).near_ties == expected


def test_the_neighbours_previous_controls_at_step_0_are_zero(row):
    """Under A11's "previous" reading the neighbours' last controls enter the barriers: at step 0 they are 0,
    not the trace's last controls."""
    spec = ControllerSpec("cbfqp", "daqp", readings={"neighbour_velocity": "previous"})
    trace = reference.simulate(row, spec.build(row), steps=6)
    assert np.abs(trace.controls[-1]).max() > 0.01
    report = check_conformance(trace, spec)
    assert report.status is ConformanceStatus.CONFORMS and report.max_control_gap == 0.0


def test_a_reference_without_a_qp_reports_no_problem(row_trace):
    report = check_conformance(row_trace, ControllerSpec("nominal"))
    assert report.status is ConformanceStatus.NONCONFORMING and report.first.step == 0
    assert report.first.aspect == "controls" and report.first.problem is None


def test_a_plug_in_is_no_reference(row_trace):
    with pytest.raises(ValueError, match="conformance needs a built-in reference controller, got 'tests.falsify"):
        check_conformance(row_trace, ControllerSpec("tests.falsify.gate_plugins:faithful"))


def test_every_checked_step_reaches_on_step_with_the_reference_decision_including_the_failing_one(disc):
    seen = []
    trace = reference.simulate(disc, FlipAt(disc, step=4, agent=1), steps=8)
    report = check_conformance(trace, EXACT, on_step=lambda k, d: seen.append((k, d)))
    assert [k for k, _ in seen] == [0, 1, 2, 3, 4]
    assert all(isinstance(d, reference.Decision) for _, d in seen)
    assert seen[4][1].controls[1, 0] == pytest.approx(-trace.controls[4, 1, 0])
    assert (report.reference, report.taken, report.first.branches_tried) == (EXACT.label, (), 1)
    assert report.near_ties == _own_near_ties(disc, EXACT, trace, 5)


class _ContrarianFlip(Contrarian):
    """The other branch at every near-tie, and agent 0's speed negated at step 0."""

    def step(self, state):
        d = super().step(state)
        if state.step:
            return d
        controls = np.array(d.controls, copy=True)
        controls[0, 0] = -controls[0, 0] - 0.05
        return reference.Decision(**{**d.__dict__, "controls": controls})


def test_a_non_conformance_says_which_near_ties_the_reference_followed(disc):
    trace = reference.simulate(disc, _ContrarianFlip(disc), steps=2)
    report = check_conformance(trace, EXACT)
    assert report.status is ConformanceStatus.NONCONFORMING and report.first.step == 0
    assert report.first.following and all(r.forced for r in report.first.following)
    assert " even with the reference following " in report.first.describe()
