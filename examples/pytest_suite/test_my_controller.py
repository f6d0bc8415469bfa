"""A user's own pytest suite on the falsification suite's Python API (docs/api.md).

Run it with ``pytest examples/pytest_suite`` (the suite installed).
"""

from __future__ import annotations

from pathlib import Path

from hypothesis import given, settings

import properties
import reference
from falsify.search.regression import regression_test
from falsify.search.strategies import head_on_swaps, open_fields
from my_controller import make_controller

HERE = Path(__file__).resolve().parent
SAFE = ("safety.agents", "safety.obstacles", "input-bounds")


def run(scenario: reference.Scenario, steps: int) -> reference.Trace:
    return reference.simulate(scenario, make_controller(scenario), steps=steps, controller_name="mine")


def assert_holds(trace: reference.Trace, property_ids) -> None:
    """Every property holds or does not apply; a violation names its margin and where."""
    for verdict in properties.check_trace(trace, ids=list(property_ids)):
        assert verdict.status is not properties.Status.VIOLATED, (
            f"{verdict.property_id}: {verdict.message} (margin {verdict.margin:.4g} {verdict.units})")


# derandomize: the same examples on every run (drop it to explore new ones)
@settings(max_examples=4, deadline=None, derandomize=True)
@given(open_fields(min_agents=2, max_agents=3, max_steps=40))
def test_keeps_its_distances_in_open_fields(scenario) -> None:
    assert_holds(run(scenario, 40), SAFE)


@settings(max_examples=3, deadline=None, derandomize=True)
@given(head_on_swaps(max_pairs=1, max_steps=60))
def test_keeps_its_distances_in_head_on_swaps(scenario) -> None:
    assert_holds(run(scenario, 60), SAFE)


def test_the_closest_pair_on_the_crossing_stays_apart() -> None:
    verdict = properties.check_trace(run(reference.builtin_scenario("crossing"), 60), ids=["safety.agents"])[0]
    assert verdict.status is properties.Status.HOLDS
    assert verdict.margin > 0.0  # m: how much farther than 2 d_m the closest pair stayed


# A counterexample found by `falsify search --controller nominal --family head-on`:
# the nominal controller drives two agents into each other at step 14.
COLLISION = HERE / "counterexamples" / "safety.agents-81ec836a0c7c.json"

# The recorded controller still collides (a documented failure) ...
test_the_nominal_controller_still_collides = regression_test(COLLISION, expect="violated")
# ... and ours keeps the same two agents apart.
test_my_controller_keeps_them_apart = regression_test(COLLISION, controller="my_controller:make_controller")
