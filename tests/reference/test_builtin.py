"""Built-in scenarios: Problem 1's preconditions (re-checked with shapely and
networkx, independently of the validator), and coordinates pinned to their
sources after the transformation docs/scenarios.md states.

The authors' values below are read off MIT-REALM/LLM_gcbfplus,
gcbfplus/env/single_integrator.py (functions ``reset_box_original`` and
``reset_corners``; rectangles given there as centre, width, height) and
transformed by hand: scaled about the origin, their final shift dropped.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import reference
from reference import Box, ScenarioError
from tests.validity import assert_valid_start


def has_box(scenario: reference.Scenario, lo: tuple[float, float], hi: tuple[float, float]) -> bool:
    return any(isinstance(o, Box) and np.allclose(o.min, lo, atol=1e-12) and np.allclose(o.max, hi, atol=1e-12)
               for o in scenario.obstacles)


@pytest.mark.parametrize("name", reference.builtin_names())
def test_builtin_scenarios_meet_problem_1_preconditions(name: str) -> None:
    s = reference.builtin_scenario(name)
    assert (s.params.sensing_radius, s.params.safety_distance, s.params.dt) == (1.7, 0.1, 0.1)
    assert_valid_start(s)
    assert len(set(map(tuple, s.goals.tolist()))) == s.n_agents


def test_builtin_sizes_follow_the_paper() -> None:
    sizes = {n: (reference.builtin_scenario(n).n_agents, len(reference.builtin_scenario(n).group_ids))
             for n in reference.builtin_names()}
    assert sizes == {"apartment": (5, 1), "crossing": (10, 2), "narrow": (24, 4),
                     "apartment-sealed": (5, 1), "crossing-discs": (10, 2), "narrow-wide": (24, 4)}
    assert reference.PAPER_SCENARIOS == ("apartment", "crossing", "narrow")


def test_unknown_builtin() -> None:
    with pytest.raises(ScenarioError, match="unknown built-in scenario 'flat'.*apartment.*narrow-wide"):
        reference.builtin_scenario("flat")


def test_initial_headings_point_at_the_goals() -> None:
    s = reference.builtin_scenario("crossing")
    a = s.agents[5]  # (2.2, -2.2) -> (-2.2, 2.2): up and to the left
    assert a.start[2] == pytest.approx(3 * math.pi / 4)


# -- apartment: reset_box_original, x 0.7, goals +0.3 m in x, agent 4 lifted 1 cm ----------


def test_apartment_walls_are_the_authors_rectangles_scaled_by_0_7() -> None:
    s = reference.builtin_scenario("apartment")
    assert len(s.obstacles) == 14
    # left room wall: centre (-3, 0), 0.2 x 6 -> x in 0.7 * [-3.1, -2.9], y in 0.7 * [-3, 3]
    assert has_box(s, (-2.17, -2.1), (-2.03, 2.1))
    # start-room wall: centre (-1.2, -2.25), 0.2 x 1.5 -> 0.7 * [-1.3, -1.1] x 0.7 * [-3, -1.5]
    assert has_box(s, (-0.91, -2.1), (-0.77, -1.05))
    # goal-pocket walls: centre (1.6, 0.6), 0.2 x 1.2 and centre (2.3, 0), 1.4 x 0.2
    assert has_box(s, (1.05, 0.0), (1.19, 0.84))
    assert has_box(s, (1.12, -0.07), (2.1, 0.07))
    # closed room's lower wall: centre (-1.25, 1.5), 1.5 x 0.2
    assert has_box(s, (-1.4, 0.98), (-0.35, 1.12))
    # the 1 x 1 block's left wall: centre (-0.5, 0), 0.2 x 1
    assert has_box(s, (-0.42, -0.35), (-0.28, 0.35))


def test_apartment_starts_and_goals_follow_reset_box_original() -> None:
    s = reference.builtin_scenario("apartment")
    # starts 0.7 * (-2.5, -2.5) and 0.7 * (-2.1, -2.1); agent 4: 0.7 * (-2.3, -1.9) + (0, 0.01)
    np.testing.assert_allclose(s.starts[0, :2], (-1.75, -1.75), atol=1e-12)
    np.testing.assert_allclose(s.starts[3, :2], (-1.47, -1.47), atol=1e-12)
    np.testing.assert_allclose(s.starts[4, :2], (-1.61, -1.32), atol=1e-12)
    # goal 0 is start 2 + (4.2, 3.0) (the swap): 0.7 * (1.7, 0.9) + (0.3, 0)
    np.testing.assert_allclose(s.goals[0], (1.49, 0.63), atol=1e-12)
    # goal 2 is start 0 + (4.2, 3.0): 0.7 * (1.7, 0.5) + (0.3, 0)
    np.testing.assert_allclose(s.goals[2], (1.49, 0.35), atol=1e-12)
    # goal 4: 0.7 * (1.9, 1.1) + (0.3, 0.01)
    np.testing.assert_allclose(s.goals[4], (1.63, 0.78), atol=1e-12)


def test_apartment_lift_of_agent_4_is_what_2_d_m_needs() -> None:
    s = reference.builtin_scenario("apartment")
    # unlifted, agent 4 is 0.7 * (0.2, 0.2) from agent 3: 0.198 m < 2 d_m; lifted, hypot(0.14, 0.15)
    assert math.hypot(0.14, 0.14) < s.params.agent_clearance
    assert np.linalg.norm(s.starts[4, :2] - s.starts[3, :2]) == pytest.approx(math.hypot(0.14, 0.15), abs=1e-12)
    assert np.linalg.norm(s.goals[4] - s.goals[0]) == pytest.approx(math.hypot(0.14, 0.15), abs=1e-12)


# -- crossing: the paper's sentence, no obstacles -------------------------------------------


def test_crossing_groups_start_at_the_bottom_corners_and_cross_diagonally() -> None:
    s = reference.builtin_scenario("crossing")
    assert s.obstacles == ()
    left, right = s.group_members(0), s.group_members(1)
    assert (s.starts[left, 0] < 0).all() and (s.starts[right, 0] > 0).all() and (s.starts[:, 1] < 0).all()
    np.testing.assert_allclose(s.goals[left] - s.starts[left, :2], np.tile((4.4, 4.4), (5, 1)), atol=1e-12)
    np.testing.assert_allclose(s.goals[right] - s.starts[right, :2], np.tile((-4.4, 4.4), (5, 1)), atol=1e-12)


# -- narrow: reset_corners, x 0.25 instead of 0.2 ------------------------------------------


def test_narrow_agents_follow_reset_corners_scaled_by_0_25() -> None:
    s = reference.builtin_scenario("narrow")
    # block 0: x = (12, 12.9, 13.8) - 4, y = (12, 12.9) - 4; block 1 = -block 0;
    # block 2: x = (-12, -12.9, -13.8) + 4; block 3 = -block 2
    np.testing.assert_allclose(s.starts[0, :2], (2.0, 2.0), atol=1e-12)
    np.testing.assert_allclose(s.starts[5, :2], (2.45, 2.225), atol=1e-12)
    np.testing.assert_allclose(s.starts[6, :2], (-2.0, -2.0), atol=1e-12)
    np.testing.assert_allclose(s.starts[14, :2], (-2.45, 2.0), atol=1e-12)
    np.testing.assert_allclose(s.starts[23, :2], (2.45, -2.225), atol=1e-12)
    np.testing.assert_allclose(s.goals, -s.starts[:, :2], atol=1e-12)  # goals = -states
    assert s.groups.tolist() == [g for g in range(4) for _ in range(6)]
    # the adaptation: the grid spacing 0.9 is 0.18 m < 2 d_m at 0.2, 0.225 m at 0.25
    assert 0.9 * 0.2 < s.params.agent_clearance <= 0.9 * 0.25
    assert np.linalg.norm(s.starts[1, :2] - s.starts[0, :2]) == pytest.approx(0.225, abs=1e-12)


def test_narrow_walls_are_four_hollow_squares_scaled_by_0_25() -> None:
    s = reference.builtin_scenario("narrow")
    assert len(s.obstacles) == 16
    # square at (-4.5, -4.5): outer wall centre (-7, -4.5), 0.7 x 5 -> 0.25 * [-7.35, -6.65] x 0.25 * [-7, -2]
    assert has_box(s, (-1.8375, -1.75), (-1.6625, -0.5))
    # inner wall centre (-2, -4.5) -> 0.25 * [-2.35, -1.65]: the passages are 2 * 0.4125 = 0.825 m wide
    assert has_box(s, (-0.5875, -1.75), (-0.4125, -0.5))
    # square at (4.5, 4.5): inner wall centre (4.5, 2), 5 x 0.7 -> 0.25 * [2, 7] x 0.25 * [1.65, 2.35]
    assert has_box(s, (0.5, 0.4125), (1.75, 0.5875))
    inner = min(min(abs(c) for c in (*o.min, *o.max)) for o in s.obstacles)
    assert inner == pytest.approx(0.4125, abs=1e-12)


# -- the earlier versions, kept as variants -------------------------------------------------


def test_variants_keep_the_earlier_geometry() -> None:
    sealed = reference.builtin_scenario("apartment-sealed")
    assert has_box(sealed, (0.35, -0.35), (2.1, -0.25)) and has_box(sealed, (-0.35, -0.35), (0.35, 0.35))
    np.testing.assert_allclose(sealed.starts[4, :2], (-1.61, -1.26), atol=1e-12)
    discs = reference.builtin_scenario("crossing-discs")
    assert [(o.center, o.radius) for o in discs.obstacles] == [((-0.9, 0.0), 0.5), ((0.9, 0.0), 0.5)]
    np.testing.assert_array_equal(discs.starts, reference.builtin_scenario("crossing").starts)
    wide = reference.builtin_scenario("narrow-wide")
    assert has_box(wide, (0.5, 0.5), (1.75, 1.75)) and len(wide.obstacles) == 4
