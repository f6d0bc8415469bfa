"""Quality tests of the falsifier (as hypothesis tests its own engine):
deliberately broken controllers are caught within a fixed budget and seed,
and the shrunk counterexample is small."""

from __future__ import annotations

import pytest

import reference
from falsify.controllers import ControllerSpec
from falsify.search.campaign import CampaignConfig, run_campaign
from falsify.search.counterexample import Counterexample

FAST_SOLVER = "osqp" if "osqp" in reference.solver_names() else "cvxpy"


def _search(tmp_path, spec: ControllerSpec, *, families, properties, budget, steps=150, seed=1, engines=("hypothesis",)):
    config = CampaignConfig(families=families, controller=spec, properties=properties, budget=budget, seed=seed,
                            shard_size=budget, steps=steps, engines=engines, confirm=False)
    summary = run_campaign(config, tmp_path / "campaign")
    return [Counterexample.load(tmp_path / "campaign" / c["file"]) for c in summary["counterexamples"]]


def test_nominal_controller_collides_and_shrinks_to_two_agents(tmp_path) -> None:
    found = _search(tmp_path, ControllerSpec("nominal"), families=("open-field",), properties=("safety.agents",),
                    budget=20)
    assert found, "the safety-free controller must be caught"
    smallest = min(found, key=lambda c: c.scenario.n_agents)
    assert smallest.scenario.n_agents == 2
    assert smallest.property == "safety.agents" and smallest.margin < 0


@pytest.mark.slow
def test_cbf_with_a_flipped_sign_is_caught_where_the_faithful_one_is_not(tmp_path) -> None:
    # Same family, budget and seed: the faithful CBF-QP keeps d_m from the
    # doorway's walls, the one with mirrored barrier gradients drives into them.
    search = dict(families=("doorway",), properties=("safety.obstacles",), budget=6, steps=100)
    faithful = _search(tmp_path / "faithful", ControllerSpec("cbfqp", FAST_SOLVER), **search)
    assert not faithful
    broken = _search(tmp_path / "broken", ControllerSpec("cbfqp", "tests.falsify.gate_plugins:wrong_sign_solver"), **search)
    assert broken
    smallest = min(broken, key=lambda c: c.scenario.n_agents)
    assert smallest.scenario.n_agents <= 2 and smallest.margin < 0


QUALITY = dict(families=("facing-obstacle", "open-field"), budget=6, steps=200,
               properties=("planner.trigger", "auction.single-removal", "connectivity.maintained"))


@pytest.mark.slow
@pytest.mark.parametrize("plugin,caught,max_agents", [
    ("tests.falsify.search.broken_hierarchical:never_triggers", "planner.trigger", 1),
    ("tests.falsify.search.broken_hierarchical:two_removals", "auction.single-removal", 3),
])
def test_broken_hierarchical_controllers_are_caught_and_shrunk(tmp_path, plugin, caught, max_agents) -> None:
    found = _search(tmp_path, ControllerSpec(plugin), **QUALITY)
    assert caught in {c.property for c in found}
    smallest = min((c for c in found if c.property == caught), key=lambda c: c.scenario.n_agents)
    assert smallest.scenario.n_agents <= max_agents


@pytest.mark.slow
def test_the_faithful_hierarchical_controller_passes_the_same_search(tmp_path) -> None:
    assert not _search(tmp_path, ControllerSpec("hierarchical", FAST_SOLVER), **QUALITY)
