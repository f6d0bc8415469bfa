"""Step-wise conformance (falsify.conformance): executions of the controller as
specified conform, through near-ties where their rounding fell the other
way; implementations that decide otherwise are caught at the right step."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import properties
import reference
from falsify.conformance import Aspect, ConformanceStatus, check_conformance
from falsify.controllers import ControllerSpec
from reference.decisions import DecisionKind

from .branch_candidates import Contrarian, FlipAt, OtherChoicesSameWinners

DATA = Path(__file__).resolve().parent / "data"
CORPUS = Path(__file__).resolve().parents[2] / "falsify" / "corpus"
EXACT = ControllerSpec("hierarchical", "daqp")


@pytest.fixture(scope="module")
def disc() -> reference.Scenario:
    """Three agents abreast heading at a disc (Fig. 2): mirror-symmetric about
    the x axis, so that the auction's choices and bids tie exactly."""
    return reference.load_scenario(DATA / "three-agents-one-disc.json")


@pytest.fixture(scope="module")
def chain() -> reference.Scenario:
    """A chain whose end pair the connectivity barrier holds at R_s (R_c = R_s)."""
    return reference.load_scenario(CORPUS / "edge_cases" / "stretched-chain.json")


def test_the_reference_conforms_to_itself(disc):
    trace = reference.simulate(disc, EXACT.build(disc), steps=60)
    report = check_conformance(trace, EXACT)
    assert report.status is ConformanceStatus.CONFORMS and report.steps == 60
    assert report.taken == () and report.max_control_gap < 1e-9


def test_ties_broken_the_other_way_conform_through_the_near_ties(disc):
    trace = reference.simulate(disc, Contrarian(disc), steps=60)
    # the other tie-break removes another edge of the triangle at step 0
    own = reference.simulate(disc, EXACT.build(disc), steps=1)
    assert set(map(tuple, trace.edges[0])) != set(map(tuple, own.edges[0]))
    report = check_conformance(trace, EXACT)
    assert report.status is ConformanceStatus.CONFORMS
    assert report.taken and all(b.step == 0 and b.record.kind.value.startswith("auction.") for b in report.taken)
    assert all(b.record.margin <= b.record.epsilon for b in report.taken)


def test_other_choices_under_the_winners_of_the_own_branch_conform_on_the_authors_narrow():
    """Regression: the OSQP build's run of the built-in narrow was inconclusive
    at step 30 (32 branches tried).  Its four groups' auctions tie exactly; the
    build chose other edges (4a) but elected group 3's default winner, whom the
    bids alone no longer elect once the other choices change them (4b): the
    hint must force the candidate's winner too, not only where it differs."""
    narrow = reference.builtin_scenario("narrow")
    trace = reference.simulate(narrow, OtherChoicesSameWinners(narrow), steps=31)
    own = reference.simulate(narrow, EXACT.build(narrow), steps=31)
    assert set(map(tuple, trace.edges[30])) != set(map(tuple, own.edges[30]))
    report = check_conformance(trace, EXACT)
    assert report.status is ConformanceStatus.CONFORMS and report.steps == 31
    assert any(b.step == 30 and b.record.kind is DecisionKind.AUCTION_CHOICE for b in report.taken)


def test_a_trace_without_the_discrete_state_keeps_the_branches_apart_until_the_trajectory_decides(disc):
    """The auction branch taken at step 0 shows in the controls only at step 80
    (agent 1's connectivity constraint): without edges.csv and the planner's
    columns, conformance must keep both branches until then."""
    trace = reference.simulate(disc, Contrarian(disc), steps=100)
    bare = reference.Trace(**{**trace.__dict__, "edges": None, "columns": {}})
    report = check_conformance(bare, EXACT)
    assert report.status is ConformanceStatus.CONFORMS
    assert report.max_hypotheses >= 2


def test_the_cvxpy_reference_and_the_osqp_build_agree_once_their_discrete_state_agrees(disc):
    """Regression: an OSQP-build trace of this scenario looked like a QP
    disagreement with the cvxpy reference at step 80 (agent 1, v = 0.2923 vs
    0.3000).  It was the step-0 auction tie decided the other way; with the
    reference following the build's branch, the QPs of every step agree."""
    trace = reference.simulate(disc, ControllerSpec("hierarchical", "osqp").build(disc), steps=100)
    at_80 = []
    report = check_conformance(trace, ControllerSpec("hierarchical", "cvxpy"),
                               on_step=lambda k, d: at_80.extend(d.problems) if k == 80 else None)
    assert report.status is ConformanceStatus.CONFORMS and report.max_control_gap < 1e-4
    problem = at_80[1]
    answers = [reference.make_solver(name).solve(problem) for name in ("cvxpy", "osqp", "daqp")]
    assert all(a.status.ok for a in answers)
    assert max(float(np.abs(a.u - answers[2].u).max()) for a in answers) < 1e-6


def test_a_pair_held_at_exactly_r_s_is_a_knife_edge_of_the_specification(chain):
    """With R_c = R_s the connectivity barrier holds the chain's end pair on the
    boundary of "within R_s"; an implementation whose rounding puts the pair
    just outside drops the constraint and the group disconnects.  Its
    trajectory conforms: the disconnection is the specification's."""
    printed = {"heading_scope": "all", "mode_end": "reached"}   # the former default: every heading row
    trace = reference.simulate(chain, Contrarian(chain, kinds=[DecisionKind.NEIGHBOUR], **printed), steps=300)
    (v,) = properties.check_trace(trace, ids=["connectivity.proximity"])
    assert v.status is properties.Status.VIOLATED
    report = check_conformance(trace, ControllerSpec("hierarchical", "daqp", printed))
    assert report.status is ConformanceStatus.CONFORMS
    tie = report.taken[0]
    assert tie.record.kind is DecisionKind.NEIGHBOUR and tie.record.chosen is False
    assert tie.step < v.witness.step


def test_a_sign_flip_is_caught_at_its_step_with_the_agent(disc):
    trace = reference.simulate(disc, FlipAt(disc, step=7, agent=2), steps=30)
    report = check_conformance(trace, EXACT)
    assert report.status is ConformanceStatus.NONCONFORMING
    assert report.first.step == 7 and report.first.agent == 2
    assert report.first.differences[0].aspect is Aspect.CONTROLS
    assert report.first.problem is not None and report.first.problem["agent"] == 2


def test_a_neighbour_radius_one_millimetre_short_is_caught_where_it_first_matters(chain):
    short = reference.scenario_from_json({**chain.to_json(), "params": {
        **chain.to_json()["params"], "sensing_radius": 1.699, "gains": {"connect_radius": 1.7}}})
    candidate = reference.make_controller("hierarchical", short, solver="daqp")
    trace = reference.simulate(chain, candidate, steps=300)
    report = check_conformance(trace, EXACT)
    assert report.status is ConformanceStatus.NONCONFORMING
    p = trace.poses[..., :2]
    d = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)
    in_gap = np.flatnonzero(((d > 1.699) & (d <= 1.7)).any(axis=(1, 2)))
    assert report.first.step >= in_gap[0]
    gap = d[report.first.step]
    assert ((gap > 1.699) & (gap <= 1.7)).any()  # the step it is caught at has a pair in the gap


def test_nominal_controller_conforms_to_itself_and_not_to_the_cbf_qp(disc):
    """The CBF-QP drives as the nominal controller while no barrier row acts:
    they part once an agent heading at the disc comes within the heading
    radius (0.5 m, A38) of it, not before."""
    trace = reference.simulate(disc, reference.make_controller("nominal", disc), steps=60)
    assert check_conformance(trace, ControllerSpec("nominal")).conforms
    report = check_conformance(trace, ControllerSpec("cbfqp", "daqp"))
    assert report.status is ConformanceStatus.NONCONFORMING
    (obstacle,) = disc.obstacles
    clearance = np.linalg.norm(trace.poses[..., :2] - np.asarray(obstacle.center), axis=-1) - obstacle.radius
    within = np.flatnonzero((clearance <= 0.5).any(axis=1))
    assert 0 < within[0] <= report.first.step


def test_the_report_survives_json(disc):
    trace = reference.simulate(disc, FlipAt(disc, step=3), steps=10)
    data = check_conformance(trace, EXACT).to_json()
    assert data["status"] == "nonconforming" and data["first"]["step"] == 3
    assert data["first"]["differences"][0]["aspect"] == "controls"
    assert "step 3" in data["summary"]
