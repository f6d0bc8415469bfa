import math
from types import SimpleNamespace

import numpy as np
import pytest

import reference
from falsify.continuity_qp import continuity, reference_rows
from properties import Continuity, Options, Semantics, Status, check_trace, strict_complementarity
from properties.continuity import _excluded_jump, _through_goal
from reference.qp import LocalSolution, SolveStatus

from .builders import scenario, trace


def small_trace(n_steps=3):
    s = scenario([(0, 0, 0), (0.6, 0, 0)], goals=[(3, 0), (3, 1)])
    u = np.tile([[0.1, 0.0], [0.1, 0.0]], (n_steps, 1, 1))
    return trace(s, u)


class Smooth:
    """u depends smoothly on the pose."""

    def __init__(self):
        self.calls = 0

    def solve(self, problem):
        self.calls += 1
        x, y, th = problem.pose
        return LocalSolution(u=np.array([0.1 + 0.5 * x, math.sin(th) + y]), status=SolveStatus.OPTIMAL)


def jump_at(x0):
    """u jumps by 0.2 m/s when the agent's x crosses x0 (a planted discontinuity)."""

    def solve(problem):
        v = 0.1 if problem.pose[0] < x0 else 0.3
        return LocalSolution(u=np.array([v, 0.0]), status=SolveStatus.OPTIMAL, z=None)

    return solve


def test_not_applicable_without_a_solver():
    v = Continuity().check(small_trace())
    assert v.status is Status.NOT_APPLICABLE and math.isnan(v.margin)
    assert check_trace(small_trace(), ["continuity"])[0].status is Status.NOT_APPLICABLE


def test_smooth_solution_map_holds():
    solver = Smooth()
    v = continuity(solver).check(small_trace(), Options(continuity_points=((1, 0), (2, 1))))
    assert v.status is Status.HOLDS and 0 < v.margin <= 1
    assert v.details["points"] == 2 and v.details["jumps"] == 0 and solver.calls == v.details["solves"]


def test_planted_discontinuity_is_found_and_localised():
    tr = small_trace()
    x_agent = tr.poses[1, 0, 0]  # agent 0 at step 1
    v = continuity(jump_at(x_agent + 4e-4)).check(tr, Options(continuity_points=((1, 0),)))
    assert v.status is Status.VIOLATED and v.margin < 0
    w = v.witness
    assert w.step == 1 and w.agents == (0,) and w.value == pytest.approx(0.2)
    # localised to the resolution along +x, at the planted offset
    jump = v.details["first_jump"]
    assert jump["direction"] == [1.0, 0.0, 0.0] and jump["width"] <= 1e-6
    assert jump["offset"] <= 4e-4 <= jump["offset"] + jump["width"]
    assert jump["strict_complementarity"] == [None, None]
    assert "strict complementarity on the two sides: unknown, unknown" in w.note
    assert v.margin == pytest.approx(1 - 0.2 / 1e-3)


def test_jump_outside_the_probe_radius_is_not_seen():
    tr = small_trace()
    v = continuity(jump_at(tr.poses[1, 0, 0] + 0.01)).check(tr, Options(continuity_points=((1, 0),)))
    assert v.status is Status.HOLDS


def test_solver_via_options_and_bad_points():
    tr = small_trace()
    v = check_trace(tr, ["continuity"], {"qp_solver": Smooth(), "continuity_steps": 2, "continuity_agents": 1})[0]
    assert v.status is Status.HOLDS and v.details["points"] == 2
    from properties import OptionError

    with pytest.raises(OptionError):
        continuity(Smooth()).check(tr, Options(continuity_points=((9, 0),)))


def test_strict_complementarity_from_rows():
    # min 1/2 z^2 s.t. z >= 0 at z = 0: active with a zero multiplier -> not strict
    sol = LocalSolution(u=np.zeros(2), status=SolveStatus.OPTIMAL, z=np.array([0.0]), duals=np.array([0.0]))
    rows = lambda p: (np.array([[1.0]]), np.array([0.0]), np.array([np.inf]))  # noqa: E731
    assert strict_complementarity(None, sol, rows) == (False, (0,))
    sol = LocalSolution(u=np.zeros(2), status=SolveStatus.OPTIMAL, z=np.array([0.0]), duals=np.array([-1.0]))
    assert strict_complementarity(None, sol, rows) == (True, ())
    assert strict_complementarity(None, LocalSolution(u=np.zeros(2), status=SolveStatus.OPTIMAL), rows)[0] is None


@pytest.mark.parametrize("name, reproduction", [("cvxpy", 1e-6), ("osqp", 1e-3)])
def test_real_solver_on_a_cbfqp_trace(name, reproduction):
    if name not in reference.solver_names():
        pytest.skip(f"the {name} solver is not registered")
    s = reference.builtin_scenario("apartment")
    tr = reference.simulate(s, reference.make_controller("cbfqp", s, solver=name), steps=4)
    v = continuity(reference.make_solver(name)).check(tr, Options(continuity_points=((3, 0),),
                                                                   continuity_random_directions=0))
    assert v.status is Status.HOLDS and v.details["base_failures"] == 0
    assert v.details["max_reproduction_error"] < reproduction  # the rebuilt problem is the one the controller solved


def test_the_seeded_sample_always_contains_step_0():
    tr = small_trace(n_steps=12)
    for seed in range(5):
        points = Continuity._points(tr, Options(seed=seed, continuity_steps=3, continuity_agents=1))
        steps = [k for k, _i in points]
        assert steps[0] == 0 and len(set(steps)) == 3 and max(steps) < 12


def test_jumps_outside_theorem_1_are_told_apart():
    from properties.continuity import _excluded_jump
    from tests.reference.qp_cases import make_problem

    with_neighbour = make_problem([0.0, 0.0, 0.0], [3.0, 0.0], neighbours=[[1.7, 0.0, 0.0]], n_connected=1)
    alone = make_problem([-1e-6, 0.0, 0.0], [3.0, 0.0])
    assert _excluded_jump(with_neighbour, alone, 1e-6) == "jumps_at_neighbour_change"
    before, after = make_problem([-5e-7, 0.0, 0.0], [0.0, 0.0]), make_problem([5e-7, 0.0, 0.0], [0.0, 0.0])
    assert _excluded_jump(before, after, 1e-6) == "jumps_at_goal"
    left, right = make_problem([0.0, -5e-7, math.pi], [1.0, 0.0]), make_problem([0.0, 5e-7, math.pi], [1.0, 0.0])
    assert _excluded_jump(left, right, 1e-6) is None              # the turn-around jump counts


# -- strict complementarity, the default rows, the exclusions: hand-made rows and points ------------
EPS = 2.0**-20  # binary tolerances, so that the boundaries below are hit exactly
# rows: z0 <= 1 (active at z0 = 1), z1 >= 2 (active at z1 = 2), z0 + z1 <= 10 (slack 7)
ROWS = (np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]), np.array([-np.inf, 2.0, -np.inf]), np.array([1.0, np.inf, 10.0]))


def _sc(z, y, **kw):
    return strict_complementarity(None, SimpleNamespace(z=np.asarray(z, float), duals=np.asarray(y, float)),
                                  lambda p: ROWS, **kw)


def test_strict_complementarity_on_upper_and_lower_rows():
    assert _sc([1.0, 2.0], [0.5, -0.25, 0.0]) == (True, ())
    assert _sc([1.0, 2.0], [0.5, 0.0, 0.0]) == (False, (1,))
    assert _sc([1.0, 2.0], [0.0, -0.25, 0.0]) == (False, (0,))
    assert _sc([1.0, 2.0], [0.0, 0.0, 0.0]) == (False, (0, 1))
    assert _sc([0.5, 3.0], [0.0, 0.0, 0.0]) == (True, ())  # nothing active


def test_strict_complementarity_active_threshold_is_inclusive_and_relative_to_the_bound():
    # row 0 (u = 1): active when slack <= EPS (1 + 1); row 1 (l = 2): when slack <= EPS (1 + 2)
    kw = dict(active_tol=EPS, dual_tol=EPS)
    assert _sc([1.0 - 2 * EPS, 3.0], [0.0, 0.0, 0.0], **kw) == (False, (0,))
    assert _sc([1.0 - 2.5 * EPS, 3.0], [0.0, 0.0, 0.0], **kw) == (True, ())
    assert _sc([0.0, 2.0 + 3 * EPS], [0.0, 0.0, 0.0], **kw) == (False, (1,))
    assert _sc([0.0, 2.0 + 3.5 * EPS], [0.0, 0.0, 0.0], **kw) == (True, ())


def test_strict_complementarity_dual_threshold_is_inclusive_and_relative_to_the_largest_multiplier():
    kw = dict(active_tol=EPS, dual_tol=EPS)
    # largest |y| = 1: weak when |y_r| <= EPS (1 + 1)
    assert _sc([1.0, 2.0], [1.0, -2 * EPS, 0.0], **kw) == (False, (1,))
    assert _sc([1.0, 2.0], [1.0, -2.5 * EPS, 0.0], **kw) == (True, ())
    # largest |y| = 1/2: weak when |y_r| <= 1.5 EPS
    assert _sc([1.0, 2.0], [0.5, -1.5 * EPS, 0.0], **kw) == (False, (1,))
    assert _sc([1.0, 2.0], [0.5, -1.75 * EPS, 0.0], **kw) == (True, ())


def test_strict_complementarity_without_what_it_needs():
    rows = lambda p: ROWS  # noqa: E731
    assert strict_complementarity(None, SimpleNamespace(z=np.ones(2), duals=None), rows) == (None, ())
    assert strict_complementarity(None, SimpleNamespace(z=None, duals=np.zeros(3)), rows) == (None, ())
    assert strict_complementarity(None, SimpleNamespace(duals=np.zeros(3)), rows) == (None, ())  # no z at all
    assert strict_complementarity(None, SimpleNamespace(z=np.ones(2)), rows) == (None, ())  # no duals at all
    assert strict_complementarity(None, SimpleNamespace(z=np.ones(3), duals=np.zeros(3)), rows) == (None, ())
    assert strict_complementarity(None, SimpleNamespace(z=np.ones(2), duals=np.zeros(2)), rows) == (None, ())
    assert strict_complementarity(None, SimpleNamespace(z=np.ones(2), duals=np.zeros(3)), lambda p: None) == (None, ())
    empty = lambda p: (np.zeros((0, 2)), np.zeros(0), np.zeros(0))  # noqa: E731
    assert strict_complementarity(None, SimpleNamespace(z=np.ones(2), duals=np.zeros(0)), empty) == (True, ())


def test_a_solver_may_state_strict_complementarity_itself():
    told = SimpleNamespace(z=None, duals=None, info={"strict_complementarity": False})
    assert strict_complementarity(None, told, lambda p: ROWS) == (False, ())
    not_a_bool = SimpleNamespace(z=None, duals=None, info={"strict_complementarity": "yes"})
    assert strict_complementarity(None, not_a_bool, lambda p: ROWS) == (None, ())


def test_the_injected_rows_are_the_certificates_assembly_of_qp3():
    from reference.qp.certificate import dense_qp
    from tests.reference.qp_cases import head_on

    problem = head_on()
    a, lower, upper = reference_rows(problem)
    qp = dense_qp(problem)
    assert a.shape == qp.A.shape and np.array_equal(a, qp.A)
    assert np.array_equal(lower, qp.lower) and np.array_equal(upper, qp.upper)
    assert reference_rows(object()) is None
    # the certificate's rows are what the reference's continuity property reports strict complementarity on
    assert continuity()._rows is reference_rows and Continuity()._rows is None
    z = np.zeros(qp.A.shape[1])
    z[0] = 0.3  # v = v_max: the (3j) row of v is active, with a zero multiplier
    solution = SimpleNamespace(z=z, duals=np.zeros(qp.A.shape[0]))
    verdict, weak = strict_complementarity(problem, solution, reference_rows)
    assert verdict is False and qp.labels.index("3j[v]") in weak
    assert strict_complementarity(problem, solution) == (None, ())   # no rows given: unknown


def _at(x, y, goal=(0.0, 0.0)):
    return SimpleNamespace(pose=np.array([x, y, 0.0]), goal=np.asarray(goal, float))


def test_a_bracket_through_the_goal_is_measured_on_the_segment_between_the_two_sides():
    g = (5.0, 4.5)
    assert _through_goal(_at(3.0, 4.0, g), _at(7.0, 4.0, g), 0.5)       # 0.5 m from (5, 4): inclusive
    assert not _through_goal(_at(3.0, 4.0, g), _at(7.0, 4.0, g), 0.499)
    assert not _through_goal(_at(3.0, 4.0, (9.0, 4.0)), _at(7.0, 4.0), 1.0)  # 2 m past the end b
    assert _through_goal(_at(3.0, 4.0, (3.0, 4.1)), _at(7.0, 4.0), 0.2)   # 0.1 m from the end a
    assert _through_goal(_at(3.0, 4.0, (3.25, 4.1)), _at(3.5, 4.0), 0.15)  # a short segment, |ab| < 1
    assert not _through_goal(SimpleNamespace(goal=np.zeros(2)), _at(0.0, 0.0), 1.0)  # no pose: no claim


def test_sides_that_do_not_describe_their_sets_are_not_excluded():
    from tests.reference.qp_cases import make_problem

    described = make_problem([4.0, 4.0, 0.0], [9.0, 9.0], neighbours=[[5.0, 4.0, 0.0]])
    undescribed = SimpleNamespace(pose=np.array([4.0, 4.0 + 1e-6, 0.0]), goal=np.array([9.0, 9.0]))
    assert _excluded_jump(described, undescribed, 1e-8) is None
    assert _excluded_jump(undescribed, described, 1e-8) is None


def test_calling_the_property_is_checking_it_with_the_options():
    tr = small_trace()
    opts = Options(continuity_points=((1, 0),), continuity_random_directions=0)
    called = continuity(Smooth())(tr, opts)
    checked = continuity(Smooth()).check(tr, opts)
    assert called.details["points"] == checked.details["points"] == 1
    assert called.margin == checked.margin and called.details["solves"] == checked.details["solves"]


# -- the problems probed, the accounting of solves and probes, thresholds, exclusions --------------
ONE_POINT = dict(continuity_random_directions=0)


def pair_trace(n_steps=3, columns=None, edges=None, events=None):
    """Agents 0 (4, 3) and 1 (4.6, 3) driving +x at 0.1 and 0.2 m/s; agent 1's goal (7, 4)."""
    s = scenario([(4.0, 3.0, 0.0), (4.6, 3.0, 0.0)], goals=[(7, 3), (7, 4)])
    u = np.tile([[0.1, 0.0], [0.2, 0.05]], (n_steps, 1, 1))
    return trace(s, u, columns=columns, edges=edges, events=events)


def test_the_problem_is_rebuilt_from_the_trace_as_documented():
    tr = pair_trace()
    make = continuity().problem_factory(tr, Options(), 0)
    p = make(np.zeros(3), 1)
    assert p.agent == 1 and np.array_equal(p.pose, tr.poses[0, 1]) and p.goal.tolist() == [7.0, 4.0]
    assert p.u_prev.tolist() == [0.0, 0.0]  # nothing was applied before step 0
    assert continuity().problem_factory(tr, Options(), 1)(np.zeros(3), 1).u_prev.tolist() == [0.2, 0.05]
    later = continuity().problem_factory(tr, Options(neighbour_velocity="previous"), 2)(np.array([0.5, -0.25, 0.125]), 0)
    assert later.u_prev.tolist() == [0.1, 0.0]  # the control of step 1
    assert np.allclose(later.pose, tr.poses[2, 0] + [0.5, -0.25, 0.125])
    assert later.neighbour_ids.tolist() == [1] and later.neighbour_controls.tolist() == [[0.2, 0.05]]
    zero = continuity().problem_factory(tr, Options(), 2)(np.zeros(3), 0)
    assert zero.neighbour_controls.tolist() == [[0.0, 0.0]]


def test_the_recorded_temporary_goal_replaces_the_goal_where_it_is_given():
    nan = np.nan
    cols = {"temp_goal_x": np.array([[5.0, nan]] * 4), "temp_goal_y": np.array([[2.5, 1.0]] * 4)}
    tr = pair_trace(columns=cols)
    make = continuity().problem_factory(tr, Options(), 1)
    assert make(np.zeros(3), 0).goal.tolist() == [5.0, 2.5]
    assert make(np.zeros(3), 1).goal.tolist() == [7.0, 4.0]  # agent 1's temporary goal is incomplete
    only_x = pair_trace(columns={"temp_goal_x": cols["temp_goal_x"]})
    assert continuity().problem_factory(only_x, Options(), 1)(np.zeros(3), 0).goal.tolist() == [7.0, 3.0]


def test_the_maintained_graph_is_the_one_before_the_steps_auction():
    ev = [{"step": 1, "kind": "auction", "group": 0, "safe_sets": {}, "choices": {}, "bids": {}, "rounds": 1,
           "winner": 0, "removed": [0, 1]}]
    tr = pair_trace(edges=[[(0, 1)], [], []], events=ev)
    conn = [continuity().problem_factory(tr, Options(), k)(np.zeros(3), 0).n_connected for k in range(3)]
    assert conn == [1, 1, 0]  # step 1's QPs still had the edge its auction removed
    assert continuity().problem_factory(pair_trace(edges=[[], [], []]), Options(), 1)(np.zeros(3), 0).n_connected == 0
    assert continuity().problem_factory(pair_trace(), Options(), 1)(np.zeros(3), 0).n_connected == 1  # no edges.csv


def _quadratic(base_y):
    """u = (0.1 + 0.5 x, 2 (y - y0) + 500 (y - y0)^2 + 0.3 sin(theta)): slopes 0.5 (x), 2 (y), 0.3 (theta)."""

    def solve(problem):
        x, y, th = problem.pose
        dy = y - base_y
        return LocalSolution(u=np.array([0.1 + 0.5 * x, 2 * dy + 500 * dy * dy + 0.3 * math.sin(th)]),
                             status=SolveStatus.OPTIMAL)

    return solve


def test_a_smooth_map_is_accounted_probe_by_probe():
    tr = pair_trace()
    v = continuity(_quadratic(3.0)).check(tr, Options(continuity_points=((0, 0), (2, 0)), **ONE_POINT))
    assert v.status is Status.HOLDS and v.count == 0 and v.units == "1" and v.property_id == "continuity"
    # per point: 1 base solve, 6 slopes at the resolution, 6 probes at the radius; slopes [0.5, 0.5, 2, 2, 0.3,
    # 0.3] have the median 0.5, so the threshold is 100 x 0.5 x 1e-3 = 0.05; the worst probe is +y (agent 0
    # drives along y = y0): 2e-3 + 500e-6
    d = dict(v.details)
    err = d.pop("max_reproduction_error")
    assert d == {"points": 2, "solves": 26, "failed_solves": 0, "base_failures": 0, "probes": 12, "jumps": 0}
    assert err == pytest.approx(0.5 * tr.poses[2, 0, 0], rel=1e-12)  # u_v = 0.1 + 0.5 x against the recorded 0.1
    assert v.margin == pytest.approx(1 - 2.5e-3 / 0.05, abs=1e-6)
    w = v.witness
    assert v.worst == w and (w.step, w.t, w.agents, w.semantics) == (0, 0.0, (0,), Semantics.SAMPLE)
    assert w.value == pytest.approx(2.5e-3, rel=1e-6) and "direction (0, 1, 0)" in w.note
    assert "no jump in 12 probes at 2 (step, agent) points" in v.message and "outside" not in v.message


def test_failed_solves_are_counted_and_skipped():
    base = pair_trace()

    def fails_on_plus_theta(problem):
        if problem.pose[2] > 5e-4:  # the +theta probe at the radius (1e-3); the slope probe is 1e-8
            return LocalSolution(u=np.zeros(2), status=SolveStatus.ERROR)
        return _quadratic(3.0)(problem)

    v = continuity(fails_on_plus_theta).check(base, Options(continuity_points=((0, 0), (1, 0)), **ONE_POINT))
    assert v.details["failed_solves"] == 2 and v.details["probes"] == 10 and v.details["base_failures"] == 0

    def always_fails(problem):
        return LocalSolution(u=np.zeros(2), status=SolveStatus.ERROR)

    na = continuity(always_fails).check(base, Options(continuity_points=((0, 0), (1, 1)), **ONE_POINT))
    assert na.status is Status.NOT_APPLICABLE and na.units == "1" and "2 base solves failed" in na.message
    assert na.details["base_failures"] == 2 and na.details["failed_solves"] == 2 and na.details["solves"] == 2


def test_not_applicable_without_a_period_and_applicable_with_one():
    s = scenario([(4.0, 3.0, 0.0), (4.6, 3.0, 0.0)], goals=[(7, 3), (7, 4)])
    none = continuity(_quadratic(3.0)).check(trace(s, poses=np.array([s.starts])))
    assert none.status is Status.NOT_APPLICABLE and none.units == "1" and "no control period" in none.message
    one = continuity(_quadratic(3.0)).check(pair_trace(n_steps=1), Options(**ONE_POINT))
    assert one.status is Status.HOLDS and one.details["points"] == 2  # step 0, both agents
    solverless = Continuity().check(pair_trace())
    assert solverless.units == "1" and "no QP solver" in solverless.message


def _step(x0, size):
    """u jumps by ``size`` (exact binary values) when the agent's x crosses x0."""

    def solve(problem):
        return LocalSolution(u=np.array([0.5 + (size if problem.pose[0] >= x0 else 0.0), 0.0]),
                             status=SolveStatus.OPTIMAL)

    return solve


def test_a_jump_is_a_change_above_the_threshold_not_at_it():
    tr = pair_trace()
    x = tr.poses[1, 0, 0]
    opts = Options(continuity_points=((1, 0),), continuity_jump=2.0**-10, **ONE_POINT)
    at = continuity(_step(x + 4e-4, 2.0**-10)).check(tr, opts)
    assert at.status is Status.HOLDS and at.details["jumps"] == 0 and at.margin == 0.0
    assert "over 0.001 along direction (1, 0, 0)" in at.witness.note  # not bisected: the change is not above it
    above = continuity(_step(x + 4e-4, 1.5 * 2.0**-10)).check(tr, opts)
    assert above.status is Status.VIOLATED and above.count == 1 and above.margin == pytest.approx(-0.5)
    assert above.details["first_jump"]["width"] <= 1e-8 and above.details["first_jump"]["direction"] == [1.0, 0.0, 0.0]
    assert above.witness.t == pytest.approx(0.1) and above.witness.semantics is Semantics.SAMPLE
    assert above.worst == above.witness and above.units == "1" and above.property_id == "continuity"
    assert "1 jumps of the QP solution map found; first at step 1, agent 0" in above.message
    assert "(strict complementarity unknown)" in above.message


def test_the_first_jump_is_the_earliest_point_whatever_the_order_of_the_points():
    tr = pair_trace()

    def jumps_near_both(problem):
        k = 1 if abs(problem.pose[0] - tr.poses[1, 0, 0]) < 0.01 else 2
        x0 = tr.poses[k, problem.agent, 0] + 4e-4
        return _step(x0, 0.25)(problem)

    v = continuity(jumps_near_both).check(tr, Options(continuity_points=((2, 1), (1, 0)), **ONE_POINT))
    assert v.count == 2 and (v.witness.step, v.witness.agents) == (1, (0,))


def test_strict_complementarity_of_the_two_sides_of_a_jump_is_reported():
    tr = pair_trace()
    x0 = tr.poses[1, 0, 0] + 4e-4
    rows = lambda p: (np.array([[1.0]]), np.array([0.0]), np.array([np.inf]))  # noqa: E731

    def with_duals(multiplier):
        def solve(problem):
            jumped = problem.pose[0] >= x0
            return LocalSolution(u=np.array([0.75 if jumped else 0.5, 0.0]), status=SolveStatus.OPTIMAL,
                                 z=np.array([0.0]), duals=np.array([multiplier]))
        return solve

    opts = Options(continuity_points=((1, 0),), **ONE_POINT)
    strict = continuity(with_duals(-1.0), rows=rows).check(tr, opts)
    assert strict.details["jumps_with_strict_complementarity"] == 1
    assert strict.details["first_jump"]["strict_complementarity"] == [True, True]
    assert "unknown" not in strict.message and "holds, holds" in strict.witness.note
    weak = continuity(with_duals(0.0), rows=rows).check(tr, opts)
    assert weak.details["jumps_with_strict_complementarity"] == 0 and "fails, fails" in weak.witness.note
    assert weak.details["first_jump"]["strict_complementarity"] == [False, False]
    assert weak.details["first_jump"]["change"] == 0.25


def test_jumps_at_the_goal_or_at_a_neighbour_change_are_counted_apart():
    tr = pair_trace()
    x = tr.poses[1, 1, 0]
    # agent 1's goal moved onto its path 4e-4 m ahead; the map jumps there
    goals = np.array(tr.goals, float)
    goals[1, 1] = tr.poses[1, 1, :2] + [4e-4, 0.0]
    at_goal = trace(tr.scenario, tr.controls, goals=goals)
    v = continuity(_step(x + 4e-4, 0.25)).check(at_goal, Options(continuity_points=((1, 1),), **ONE_POINT))
    assert v.status is Status.HOLDS and v.details["jumps_at_goal"] == 1 and "jumps_at_neighbour_change" not in v.details
    assert "; 1 on lines through the agent's goal -- outside Theorem 1's claim" in v.message
    # agent 1 moved so that agent 0 is 4e-4 m inside R_s behind it: the +x probe loses the neighbour
    poses = np.array(tr.poses)
    poses[1, 1, :2] = poses[1, 0, :2] + [tr.scenario.params.sensing_radius - 4e-4, 0.0]
    away = trace(tr.scenario, tr.controls, poses=poses)

    def by_neighbours(problem):
        return LocalSolution(u=np.array([0.5 + 0.25 * len(problem.neighbour_ids), 0.0]), status=SolveStatus.OPTIMAL)

    v = continuity(by_neighbours).check(away, Options(continuity_points=((1, 1),), **ONE_POINT))
    assert v.status is Status.HOLDS and v.details["jumps_at_neighbour_change"] == 1
    assert "; 1 where the neighbour or obstacle set changes -- outside" in v.message


def test_bisection_stops_at_the_resolution_and_keeps_the_side_with_the_larger_change():
    tr = pair_trace()
    x = tr.poses[1, 0, 0]
    # binary radius and resolution: twenty halvings reach the resolution exactly
    opts = Options(continuity_points=((1, 0),), continuity_radius=2.0**-10, continuity_resolution=2.0**-30,
                   **ONE_POINT)
    v = continuity(_step(x + 2.0**-12, 0.25)).check(tr, opts)
    assert v.details["first_jump"]["width"] == 2.0**-30
    assert v.details["first_jump"]["offset"] <= 2.0**-12 <= v.details["first_jump"]["offset"] + 2.0**-30

    # two equal steps, at 2e-4 and 7e-4: the midpoint 5e-4 is 0.25 from both ends; the lower half is kept
    def staircase(problem):
        dx = problem.pose[0] - x
        return LocalSolution(u=np.array([0.5 + 0.25 * (dx >= 2e-4) + 0.25 * (dx >= 7e-4), 0.0]),
                             status=SolveStatus.OPTIMAL)

    v = continuity(staircase).check(tr, Options(continuity_points=((1, 0),), **ONE_POINT))
    jump = v.details["first_jump"]
    assert jump["direction"] == [1.0, 0.0, 0.0] and jump["offset"] <= 2e-4 <= jump["offset"] + jump["width"]


def test_without_any_slope_the_threshold_is_the_jump_size():
    tr = pair_trace()
    base = tr.poses[1, 0]

    def no_slopes(problem):
        near = 0 < np.abs(problem.pose - base).max() < 1e-6  # the slope probes at the resolution fail
        if near:
            return LocalSolution(u=np.zeros(2), status=SolveStatus.ERROR)
        return _step(base[0] + 4e-4, 0.05)(problem)

    v = continuity(no_slopes).check(tr, Options(continuity_points=((1, 0),), **ONE_POINT))
    assert v.details["failed_solves"] == 6 and v.count == 1 and v.margin == pytest.approx(1 - 0.05 / 1e-3)
