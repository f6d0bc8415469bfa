import math

import numpy as np
import pytest

import properties
from properties import OptionError, Options, Status, UnknownPropertyError, check_trace, property_ids, select

from .builders import scenario, trace

IDS = (
    "safety.agents", "safety.obstacles", "connectivity.proximity", "connectivity.maintained",
    "connectivity.edge-range", "feasibility", "no-deadlock", "no-livelock", "goal-reaching", "input-bounds",
    "dynamics.consistency", "goals.permutation", "goals.swap-events", "planner.tree", "planner.trigger", "auction.single-removal",
    "auction.safe-sets", "continuity",
)


def test_ids_are_stable():
    assert property_ids() == IDS


def test_selectors():
    assert select("safety") == ("safety.agents", "safety.obstacles")
    assert select(["goal-reaching", "safety.agents,safety"]) == ("goal-reaching", "safety.agents", "safety.obstacles")
    assert select("connectivity.*") == ("connectivity.proximity", "connectivity.maintained", "connectivity.edge-range")
    assert select("all") == IDS and select(None) == IDS
    with pytest.raises(UnknownPropertyError, match="unknown property 'safety.agent'"):
        select("safety.agent")
    with pytest.raises(UnknownPropertyError):
        select(",")


def test_options_are_validated():
    with pytest.raises(OptionError, match="deadlock_window"):
        Options(deadlock_window=-1)
    with pytest.raises(OptionError, match="unknown option 'nope'"):
        Options.from_mapping({"nope": 1})
    with pytest.raises(OptionError, match="speed_source"):
        Options.parse(["speed_source=wheels"])
    o = Options.parse(["deadlock-window=10", "between_samples=false", "livelock_speed=none"])
    assert o.deadlock_window == 10.0 and o.between_samples is False and o.livelock_speed is None
    with pytest.raises(OptionError):
        Options.parse(["deadlock_window"])
    assert issubclass(OptionError, properties.PropertyError)


def test_every_property_returns_a_consistent_verdict_on_a_plain_trace():
    s = scenario([(0, 0, 0), (0.5, 0, 0)], goals=[(1, 0), (1.5, 0)])
    u = np.tile([[0.3, 0.0], [0.3, 0.0]], (40, 1, 1))
    verdicts = check_trace(trace(s, u))
    assert tuple(v.property_id for v in verdicts) == IDS
    for v in verdicts:
        assert isinstance(v, properties.Verdict)
        if v.status is Status.NOT_APPLICABLE:
            assert math.isnan(v.margin) and v.message
        else:
            assert (v.margin < 0) == (v.status is Status.VIOLATED)
    by = {v.property_id: v for v in verdicts}
    assert by["safety.agents"].margin == pytest.approx(0.3)
    assert by["goal-reaching"].status is Status.VIOLATED  # they drive past their goals
    assert by["feasibility"].status is Status.NOT_APPLICABLE


def test_register_property_refuses_duplicates():
    with pytest.raises(properties.PropertyError):
        properties.register_property(properties.get_property("safety.agents"))


def test_a_temporary_registration_ends_with_its_block_even_on_an_error():
    from properties.registry import FunctionProperty

    extra = FunctionProperty("test.always-holds", "holds", "test", "1",
                             lambda trace, options: properties.Verdict("test.always-holds", Status.HOLDS, 1.0, "ok"))
    before = properties.property_ids()
    with properties.temporarily_registered(extra) as ids:
        assert ids == ("test.always-holds",) and properties.select("test") == ids
    assert properties.property_ids() == before
    with pytest.raises(RuntimeError), properties.temporarily_registered(extra):
        raise RuntimeError("the block fails")
    assert "test.always-holds" not in properties.property_ids()
    with pytest.raises(properties.PropertyError):
        properties.select("test")


def test_a_temporary_registration_replaces_a_registered_property_only_when_told():
    from properties.registry import FunctionProperty

    stand_in = FunctionProperty("safety.agents", "stand-in", "test", "1",
                                lambda trace, options: properties.Verdict("safety.agents", Status.HOLDS, 1.0, "ok"))
    built_in = properties.get_property("safety.agents")
    with pytest.raises(properties.PropertyError, match="already registered"), \
            properties.temporarily_registered(stand_in):
        pass
    with properties.temporarily_registered(stand_in, replace=True):
        assert properties.get_property("safety.agents") is stand_in
        assert properties.property_ids()[0] == "safety.agents"      # in its place in the order
    assert properties.get_property("safety.agents") is built_in
