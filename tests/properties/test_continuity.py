import math
from types import SimpleNamespace

import numpy as np
import pytest

import reference
from properties import Continuity, Options, Status, check_trace, strict_complementarity
from properties.continuity import _default_rows, _excluded_jump, _through_goal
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
    v = Continuity(solver).check(small_trace(), Options(continuity_points=((1, 0), (2, 1))))
    assert v.status is Status.HOLDS and 0 < v.margin <= 1
    assert v.details["points"] == 2 and v.details["jumps"] == 0 and solver.calls == v.details["solves"]


def test_planted_discontinuity_is_found_and_localised():
    tr = small_trace()
    x_agent = tr.poses[1, 0, 0]  # agent 0 at step 1
    v = Continuity(jump_at(x_agent + 4e-4)).check(tr, Options(continuity_points=((1, 0),)))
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
    v = Continuity(jump_at(tr.poses[1, 0, 0] + 0.01)).check(tr, Options(continuity_points=((1, 0),)))
    assert v.status is Status.HOLDS


def test_solver_via_options_and_bad_points():
    tr = small_trace()
    v = check_trace(tr, ["continuity"], {"qp_solver": Smooth(), "continuity_steps": 2, "continuity_agents": 1})[0]
    assert v.status is Status.HOLDS and v.details["points"] == 2
    from properties import OptionError

    with pytest.raises(OptionError):
        Continuity(Smooth()).check(tr, Options(continuity_points=((9, 0),)))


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
    v = Continuity(reference.make_solver(name)).check(tr, Options(continuity_points=((3, 0),),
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


def test_the_default_rows_are_the_certificates_assembly_of_qp3():
    from reference.qp.certificate import dense_qp
    from tests.reference.qp_cases import head_on

    problem = head_on()
    a, lower, upper = _default_rows(problem)
    qp = dense_qp(problem)
    assert a.shape == qp.A.shape and np.array_equal(a, qp.A)
    assert np.array_equal(lower, qp.lower) and np.array_equal(upper, qp.upper)
    assert _default_rows(object()) is None
    # the certificate's rows are what strict_complementarity uses without explicit rows
    z = np.zeros(qp.A.shape[1])
    z[0] = 0.3  # v = v_max: the (3j) row of v is active, with a zero multiplier
    verdict, weak = strict_complementarity(problem, SimpleNamespace(z=z, duals=np.zeros(qp.A.shape[0])))
    assert verdict is False and qp.labels.index("3j[v]") in weak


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
    called = Continuity(Smooth())(tr, opts)
    checked = Continuity(Smooth()).check(tr, opts)
    assert called.details["points"] == checked.details["points"] == 1
    assert called.margin == checked.margin and called.details["solves"] == checked.details["solves"]
