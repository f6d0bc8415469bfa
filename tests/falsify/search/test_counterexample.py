"""Confirming a counterexample: its two parts, run apart on plain JSON and
composed, label it as :func:`confirm` does."""

from __future__ import annotations

import json
import pickle
from dataclasses import replace

import pytest

from falsify.controllers import ControllerSpec
from falsify.search.campaign_config import CampaignConfig
from falsify.search.counterexample import (CONFIRM_PARTS, ConfirmPart, Counterexample, Label, closed_loop_part, confirm,
                                           conformance_part, needs_reference, with_reference)
from falsify.search.shard import run_shard


@pytest.fixture(scope="module")
def found() -> Counterexample:
    """A counterexample of the nominal controller (its own reference), as a shard leaves it unconfirmed."""
    config = CampaignConfig(families=("head-on",), controller=ControllerSpec("nominal"),
                            properties=("safety.agents", "safety.obstacles"), budget=3, seed=7, shard_size=3,
                            steps=120, engines=("hypothesis",))
    result = run_shard(config.shards()[0].to_json(), config.to_json(), defer_confirmations=True)
    assert result["unconfirmed"] == [0]
    entry = {k: v for k, v in result["counterexamples"][0].items() if k != "trace_files"}
    return Counterexample.from_json(entry)


def _through_a_pipe(data):
    """What a pool worker gets and gives back: the data pickled, and JSON-able."""
    return pickle.loads(pickle.dumps(json.loads(json.dumps(data))))


def test_the_two_parts_composed_are_confirm(found) -> None:
    whole = confirm(found)
    data = _through_a_pipe(found.to_json())
    checked, own = _through_a_pipe(conformance_part(data)), _through_a_pipe(closed_loop_part(data))
    composed = with_reference(found, checked, own)
    assert composed.to_json() == whole.to_json()
    assert whole.label is Label.CONFIRMED and found.label is Label.UNCHECKED
    assert list(whole.reference) == ["solver", "conformance", "margin", "violated", "error"]
    assert whole.reference["conformance"]["status"] == "conforms"
    assert whole.reference["violated"] is True and whole.reference["margin"] < 0  # nominal is its own reference
    assert checked == {"reproduced": True, "label": "confirmed", "solver": None,
                       "conformance": whole.reference["conformance"]}


def test_without_the_closed_loop_the_record_has_no_reference_run(found) -> None:
    alone = confirm(found, closed_loop=False)
    assert alone.label is Label.CONFIRMED and list(alone.reference) == ["solver", "conformance"]
    assert with_reference(found, conformance_part(found.to_json())).to_json() == alone.to_json()


def test_a_run_no_longer_violating_keeps_its_label_whatever_the_closed_loop_said(found) -> None:
    fixed = replace(found, steps=1)  # too short to collide
    checked = conformance_part(fixed.to_json())
    assert checked == {"reproduced": False}
    expected = {"reproduced": False}
    assert confirm(fixed).reference == expected and confirm(fixed).label is Label.UNCHECKED
    # a pool runs both parts at once: the closed loop's answer is then left out
    composed = with_reference(fixed, checked, closed_loop_part(fixed.to_json()))
    assert composed.to_json() == confirm(fixed).to_json()


def test_a_plugin_is_unchecked_without_any_part(found) -> None:
    plugin = replace(found, controller=ControllerSpec("tests.falsify.search.kill_switch:nominal"))
    foreign_solver = replace(found, controller=ControllerSpec("cbfqp", "tests.falsify.gate_plugins:wrong_sign_solver"))
    assert not needs_reference(plugin) and not needs_reference(foreign_solver) and needs_reference(found)
    for cex in (plugin, foreign_solver):
        assert confirm(cex).label is Label.UNCHECKED and confirm(cex).reference is None


def test_every_part_has_a_function() -> None:
    assert set(CONFIRM_PARTS) == set(ConfirmPart)
    assert [p.value for p in ConfirmPart] == ["conformance", "closed-loop"]  # the longer one first
