"""The hierarchical controller: plumbing, the data contract of its traces,
the maintained-graph guarantee in closed loop, and (slow) the closed-loop
comparison with the CBF-QP baseline on the built-in scenarios (Figs. 3-5).

The fast tests use a stand-in QP plug-in (a go-to-goal law that slows down
with every connectivity constraint), so that they test this controller, not
a QP solver; the slow tests use the registered solvers.
"""

from __future__ import annotations

import json
import math
import os

import networkx as nx
import numpy as np
import pytest

import reference
import reference.maintained_graph
from reference import Agent, Box, Params, Scenario
from reference.errors import ControllerError
from reference.events import AuctionEvent, EventKind
from reference.hierarchical import OPTION_NAMES, HierarchicalController, HierarchicalOptions
from reference.qp.problem import LocalProblem, LocalSolution, SolveStatus


class StandInSolver:
    """A LocalQPSolver plug-in: steer to the goal, 0.3 / (1 + c) m/s with c connectivity constraints."""

    def __init__(self, fail_agent: int | None = None) -> None:
        self.calls = 0
        self.fail_agent = fail_agent

    def solve(self, problem: LocalProblem) -> LocalSolution:
        self.calls += 1
        if problem.agent == self.fail_agent:
            return LocalSolution(u=np.full(2, np.nan), status=SolveStatus.INFEASIBLE)
        d = problem.goal - problem.pose[:2]
        dist = float(np.linalg.norm(d))
        err = math.atan2(d[1], d[0]) - problem.pose[2] if dist > 0 else 0.0
        err = (err + math.pi) % (2 * math.pi) - math.pi
        v = min(dist, 0.3 / (1 + problem.n_connected)) * math.cos(err)
        return LocalSolution(u=np.array([v, 2.0 * err]), status=SolveStatus.OPTIMAL, objective=0.0)


def two_group_scenario(max_steps: int = 80) -> Scenario:
    agents = [
        Agent((0.0, 0.0, 0.0), (3.0, 0.0), 0),
        Agent((0.0, 0.5, 0.0), (3.0, 0.5), 0),
        Agent((0.5, 0.25, 0.0), (3.5, 0.25), 0),
        Agent((0.0, 3.0, 0.0), (0.0, 3.0), 1),  # group 1 starts at its goals: it never triggers
        Agent((0.5, 3.0, 0.0), (0.5, 3.0), 1),
    ]
    return Scenario("two-groups", Params(max_steps=max_steps), tuple(agents), (Box((1.4, -1.0), (1.6, 1.5)),))


def test_decision_carries_every_diagnostic_of_the_contract():
    s = two_group_scenario()
    c = HierarchicalController(s, solver=StandInSolver())
    d = c.step(reference.State(0, 0.0, s.starts.copy(), np.zeros((5, 2))))
    assert d.controls.shape == (5, 2)
    assert np.array_equal(d.goals, s.goals)
    # step 0 is an auction step: group 0's triangle loses the one edge its auction removed (every
    # edge of a triangle is safe, A16); group 1's single edge is on no cycle and stays.  Which edge
    # goes is a near-tie: every removal leaves a path of the same lambda2 and the stand-in's speed
    # does not depend on the neighbour dropped, so agents 1 and 2 choose by scores that differ by
    # rounding (margin ~4e-16, epsilon ~1e-5): the edge is the winner's choice, not a fixed one
    edges = {tuple(e) for e in d.maintained_edges.tolist()}
    auction = next(e for e in d.events if isinstance(e, AuctionEvent) and e.group == 0)
    removed = tuple(sorted((auction.winner, dict(auction.choices)[auction.winner])))
    assert tuple(sorted(auction.removed)) == removed and removed in {(0, 1), (0, 2), (1, 2)}
    assert edges == {(0, 1), (0, 2), (1, 2), (3, 4)} - {removed}
    assert d.leaders.tolist() == [-1] * 5
    assert set(d.columns) == {"temp_goal_x", "temp_goal_y"}
    assert np.allclose(np.c_[d.columns["temp_goal_x"], d.columns["temp_goal_y"]], s.goals)
    assert len(d.qp) == 5 and d.qp_status == ("optimal",) * 5
    auctions = [e for e in d.events if e.kind is EventKind.AUCTION]
    assert [e.group for e in auctions] == [0, 1]  # step 0 is an auction step
    json.dumps([e.to_json() for e in d.events], allow_nan=False)


def test_registered_and_reachable_by_name():
    assert "hierarchical" in reference.controller_names()
    assert reference.uses_solver("hierarchical")
    c = reference.make_controller("hierarchical", two_group_scenario(), solver=StandInSolver(), auction_every=5)
    assert isinstance(c, HierarchicalController) and c.options.auction_every == 5


def test_bad_options_get_clear_errors():
    s = two_group_scenario()
    with pytest.raises(ControllerError, match="unknown option 'nonsense'"):
        HierarchicalController(s, solver=StandInSolver(), nonsense=1)
    with pytest.raises(ControllerError, match="leader_speed: expected one of goal, circle"):
        HierarchicalController(s, solver=StandInSolver(), leader_speed="fastest")
    with pytest.raises(ControllerError, match="temp_goal_directions: expected an integer"):
        HierarchicalController(s, solver=StandInSolver(), temp_goal_directions=2.5)
    with pytest.raises(ControllerError, match="directions"):
        HierarchicalController(s, solver=StandInSolver(), temp_goal_directions=0)
    with pytest.raises(ControllerError, match="no solve"):
        HierarchicalController(s, solver=object())
    with pytest.raises(ControllerError, match="unknown solver"):
        HierarchicalController(s, solver="no-such-solver")


def test_numeric_options_can_come_from_scenario_gains():
    s = two_group_scenario()
    s = s.replace(params=s.params.replace(gains={"auction_every": 7.0, "temp_goal_directions": 8.0}))
    o = HierarchicalOptions.build(s.params)
    assert o.auction_every == 7 and o.planner.directions == 8
    assert HierarchicalOptions.build(s.params, auction_every=3).auction_every == 3
    assert set(OPTION_NAMES) >= {"auction_every", "trigger_window", "swap_window", "join_margin"}


@pytest.fixture(scope="module")
def stand_in_trace(tmp_path_factory):
    s = two_group_scenario(max_steps=120)
    c = HierarchicalController(s, solver=StandInSolver(), auction_every=3, trigger_window=3)
    trace = reference.simulate(s, c, controller_name="hierarchical", stop_at_goal=False)
    out = tmp_path_factory.mktemp("trace") / "run"
    reference.write_trace(trace, out)
    return trace, reference.read_trace(out)


def test_the_maintained_graph_stays_connected_within_each_group_at_every_step(stand_in_trace):
    trace, _ = stand_in_trace
    s = trace.scenario
    removed = 0
    previous = reference.maintained_graph.MaintainedGraph.initial(s.starts, s.groups, s.params.sensing_radius).edges
    for edges in trace.edges:
        g = nx.Graph()
        g.add_edges_from(edges.tolist())
        for group in s.group_ids:
            members = s.group_members(group).tolist()
            h = g.subgraph(members).copy()
            h.add_nodes_from(members)
            assert nx.is_connected(h)
        assert all(s.groups[i] == s.groups[j] for i, j in edges)
        gone = {tuple(e) for e in previous.tolist()} - {tuple(e) for e in edges.tolist()}
        assert len(gone) <= len(s.group_ids)  # at most one removal per group auction
        removed += len(gone)
        previous = edges
    assert removed >= 1  # the auction did remove the redundant edge of group 0's triangle


def test_trace_events_follow_the_data_contract(stand_in_trace):
    trace, back = stand_in_trace
    kinds = {e["kind"] for e in back.events}
    assert "auction" in kinds
    for e in back.events:
        assert isinstance(e["step"], int)
        if e["kind"] == "auction":
            assert set(e) >= {"group", "safe_sets", "choices", "bids", "rounds", "winner", "removed"}
            if e["removed"] is not None:
                i, j = e["removed"]
                assert e["winner"] == i and j in e["safe_sets"][str(i)] and e["choices"][str(i)] == j
        elif e["kind"] == "planner.assign":
            assert set(e) >= {"group", "leader", "parents", "temp_goals"}
        elif e["kind"] == "planner.trigger":
            assert set(e) >= {"group", "mean_speed"}
    assert {"leader", "temp_goal_x", "temp_goal_y"} <= set(back.columns)
    assert back.edges is not None and len(back.edges) == trace.n_steps
    assert back.qp is not None and {"step", "agent", "status"} <= set(back.qp.columns)


def test_leader_column_forms_trees_rooted_at_the_group_leader(stand_in_trace):
    trace, _ = stand_in_trace
    assigns = [e for e in trace.events if e["kind"] == "planner.assign"]
    for e in assigns:
        lead = trace.columns["leader"][e["step"]]
        assert lead[e["leader"]] == -1
        for f, parent in e["parents"].items():
            assert lead[int(f)] == parent


def test_goals_stay_a_permutation_of_the_scenario_goals(stand_in_trace):
    trace, _ = stand_in_trace
    original = sorted(map(tuple, trace.scenario.goals.tolist()))
    for k in range(len(trace.goals)):
        assert sorted(map(tuple, trace.goals[k].tolist())) == original


def test_a_failed_solve_gets_the_fallback_and_is_recorded():
    s = two_group_scenario()
    c = HierarchicalController(s, solver=StandInSolver(fail_agent=1), auction_every=1000)
    d = c.step(reference.State(1, 0.1, s.starts.copy(), np.zeros((5, 2))))
    assert d.controls[1].tolist() == [0.0, 0.0]
    assert d.qp[1]["fallback"] == 1 and d.qp_status[1] == "infeasible"


def test_auction_solves_go_through_without_connection():
    """The bids use QP(N~ minus j): the stand-in is faster with fewer constraints, so bids exceed 1."""
    s = two_group_scenario()
    c = HierarchicalController(s, solver=StandInSolver())
    d = c.step(reference.State(0, 0.0, s.starts.copy(), np.zeros((5, 2))))
    a0 = next(e for e in d.events if isinstance(e, AuctionEvent) and e.group == 0)
    assert a0.safe_sets == ((0, (1, 2)), (1, (0, 2)), (2, (0, 1)))
    assert a0.to_json()["safe_sets"] == {"0": [1, 2], "1": [0, 2], "2": [0, 1]}
    assert all(b > 1.0 for _, b in a0.bids)
    assert a0.removed is not None and len(d.maintained_edges) == 3
    i, j = a0.removed
    assert d.qp[i]["n_connected"] == 1 and d.qp[j]["n_connected"] == 1  # applied this step


def test_controller_resets_at_step_zero():
    s = two_group_scenario()
    c = HierarchicalController(s, solver=StandInSolver(), auction_every=1)
    t1 = reference.simulate(s, c, steps=20, stop_at_goal=False)
    t2 = reference.simulate(s, c, steps=20, stop_at_goal=False)
    assert np.array_equal(t1.poses, t2.poses)
    assert [len(e) for e in t1.edges] == [len(e) for e in t2.edges]


def test_a_short_run_with_a_registered_solver():
    names = reference.solver_names()
    if not names:
        pytest.skip("no QP solver registered")
    s = reference.builtin_scenario("apartment")
    c = reference.make_controller("hierarchical", s, solver=names[0])
    trace = reference.simulate(s, c, steps=15, controller_name="hierarchical", solver=names[0])
    assert trace.n_steps == 15
    assert set(trace.qp["status"]) <= {st.value for st in SolveStatus}
    assert len(trace.edges[-1]) < len(trace.edges[0]) + 5


def test_temporary_goal_candidates_must_be_clear_and_in_line_of_sight():
    s = two_group_scenario()  # a wall x in [1.4, 1.6], y in [-1, 1.5]
    c = HierarchicalController(s, solver=StandInSolver())
    origin = np.array([1.0, 0.0])
    pts = np.array([[2.0, 0.0],   # beyond the wall: clear but not in sight
                    [0.0, 0.0],   # free
                    [1.45, 0.0],  # inside the wall
                    [1.25, 0.0],  # free but only 0.15 m from the wall (< 2 d_m)
                    [1.0, 1.0]])  # free, segment parallel to the wall
    assert c._free(origin, pts).tolist() == [False, True, False, False, True]


# -- closed loop on the built-in scenarios (Figs. 3-5) -------------------------------------
#
# The paper reports that the hierarchical controller completes every built-in
# task while the CBF-QP baseline deadlocks.  These tests MEASURE that with the
# default options; where the measurement disagrees with the paper the test is
# an expected failure (strict: it turns red if the scenario starts to behave as
# reported), with the measured numbers in the reason.  docs/paper-reproduction.md
# records the numbers.

_RUNS: dict[tuple[str, str], reference.Trace] = {}


def _closed_loop_solver() -> str:
    names = reference.solver_names()
    if not names:
        pytest.skip("no QP solver registered")
    return reference.DEFAULT_SOLVER if reference.DEFAULT_SOLVER in names else names[0]


def closed_loop(name: str, controller: str) -> reference.Trace:
    key = (name, controller)
    if key not in _RUNS:
        solver = _closed_loop_solver()
        s = reference.builtin_scenario(name)
        c = reference.make_controller(controller, s, solver=solver)
        _RUNS[key] = reference.simulate(s, c, controller_name=controller, solver=solver)
    return _RUNS[key]


def _describe(trace: reference.Trace) -> str:
    s = trace.summary
    d = np.linalg.norm(trace.poses[-1, :, :2] - trace.goals[-1], axis=1)
    return (f"{s['controller']}/{s['solver']} on {s['scenario']}: {s['agents_at_goal']}/{s['agents']} at goal "
            f"after {s['steps']} steps, mean goal distance {d.mean():.2f} m, min agent distance "
            f"{s['min_agent_distance']:.3g} m, min obstacle distance {s['min_obstacle_distance']:.3g} m")


# Measured with the default options and scenario gains on the authors' geometry
# (docs/scenarios.md), solver osqp, as `falsify simulate NAME --controller ...` runs it.
MEASURED_NOT_REPRODUCED: dict[str, str] = {
    "apartment": "measured: 0/5 agents at goal after 1500 steps, the team held in the start room by its wall "
                 "(mean goal distance 3.34 m from 3.86 m); cbfqp 0/5, deadlocked from step 66",
    "crossing": "measured: 1/10 agents at goal after 1500 steps; group 1 keeps maintained edge (7, 9) beyond "
                "R_s from t = 57.25 s and its proximity graph splits at t = 147.6 s; cbfqp 0/10, deadlocked "
                "from step 178",
    "narrow": "measured: 0/24 agents at goal after 2000 steps (mean goal distance 5.86 m vs 5.90 m for cbfqp)",
}


def _paper_claim(name: str):
    reason = MEASURED_NOT_REPRODUCED.get(name)
    marks = [pytest.mark.slow]
    if reason:
        marks.append(pytest.mark.xfail(strict=True, reason=reason))
    return pytest.param(name, marks=marks, id=name)


@pytest.mark.slow
@pytest.mark.parametrize("name", reference.PAPER_SCENARIOS)
def test_closed_loop_maintained_graph_stays_connected(name):
    trace = closed_loop(name, "hierarchical")
    s = trace.scenario
    auctions = {(e["step"], e["group"]): e for e in trace.events if e["kind"] == "auction"}
    previous = {tuple(e) for e in reference.maintained_graph.MaintainedGraph.initial(
        s.starts, s.groups, s.params.sensing_radius).edges.tolist()}
    for k, edges in enumerate(trace.edges):
        current = {tuple(e) for e in edges.tolist()}
        g = nx.Graph()
        g.add_nodes_from(range(s.n_agents))
        g.add_edges_from(current)
        for group in s.group_ids:
            assert nx.is_connected(g.subgraph(s.group_members(group).tolist())), (name, k, group)
        for i, j in previous - current:  # every removal is an auction's recorded winner edge
            e = auctions[(k, int(s.groups[i]))]
            assert sorted(e["removed"]) == [i, j], (name, k, e)
        previous = current


@pytest.mark.slow
@pytest.mark.parametrize("name", reference.PAPER_SCENARIOS)
def test_closed_loop_cbfqp_stalls(name):
    trace = closed_loop(name, "cbfqp")
    assert trace.summary["agents_at_goal"] < trace.n_agents, _describe(trace)


@pytest.mark.parametrize("name", [_paper_claim(n) for n in reference.PAPER_SCENARIOS])
def test_closed_loop_hierarchical_reaches_every_goal(name):
    trace = closed_loop(name, "hierarchical")
    assert trace.summary["agents_at_goal"] == trace.n_agents, _describe(trace)


class _SolveOnly:
    """The exact solver without its ``solve_many``: every QP is solved on its own."""

    def __init__(self) -> None:
        from reference.qp.exact import ExactKernelSolver

        self.inner = ExactKernelSolver()

    def solve(self, problem: LocalProblem) -> LocalSolution:
        return self.inner.solve(problem)


class _CountingMany(_SolveOnly):
    """The exact solver, counting the problems it is handed together."""

    def __init__(self) -> None:
        super().__init__()
        self.together: list[int] = []

    def solve_many(self, problems):
        self.together.append(len(problems))
        return self.inner.solve_many(problems)


def test_auction_qps_solved_together_decide_as_when_solved_one_by_one():
    """The auction hands its QP(N~_i minus j) to ``solve_many`` in one call; with a stateless
    solver every control, event and decision is the one of the one-by-one solves."""
    s = reference.builtin_scenario("narrow")
    together, alone = _CountingMany(), _SolveOnly()
    a = reference.simulate(s, HierarchicalController(s, solver=together), steps=22, stop_at_goal=False)
    b = reference.simulate(s, HierarchicalController(s, solver=alone), steps=22, stop_at_goal=False)
    assert np.array_equal(a.controls, b.controls) and np.array_equal(a.poses, b.poses)
    assert a.events == b.events and a.decisions == b.decisions
    assert all(np.array_equal(x, y) for x, y in zip(a.edges, b.edges))
    auctions = [e for e in a.events if e["kind"] == "auction"]
    evaluated = sum(len(v) for e in auctions for v in e["safe_sets"].values())
    assert len(auctions) >= 4 and evaluated > 0
    # besides the 22 steps' calls of every agent's QP, the auctions' calls hold several problems each
    batched = [k for k in together.together if k != s.n_agents]
    assert max(batched) > 1 and sum(batched) >= evaluated
