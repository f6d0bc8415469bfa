"""Near-duplicate counterexamples."""

from __future__ import annotations

import copy

from falsify.search.duplicates import near_duplicates, same_shape_within


def _cex(x: float = 0.5, prop: str = "safety.agents") -> dict:
    return {"property": prop, "controller": {"kind": "nominal"}, "steps": 100,
            "scenario": {"name": "head-on", "agents": [{"start": [x, 0.0, 0.0], "goal": [1.0, 0.0], "group": 0}],
                         "obstacles": []}}


def test_numbers_within_the_tolerance_are_the_same() -> None:
    assert near_duplicates(_cex(0.5), _cex(0.5004))
    assert not near_duplicates(_cex(0.5), _cex(0.502))
    assert not near_duplicates(_cex(0.5), _cex(0.5, prop="safety.obstacles"))


def test_structure_strings_and_flags_must_match_exactly() -> None:
    other = copy.deepcopy(_cex())
    other["scenario"]["agents"].append(other["scenario"]["agents"][0])
    assert not near_duplicates(_cex(), other)
    assert not same_shape_within({"a": "x"}, {"a": "y"}, 1.0)
    assert not same_shape_within([True], [1], 1.0)
    assert not same_shape_within({"a": 1}, {"b": 1}, 1.0)
    assert same_shape_within(float("inf"), float("inf"), 0.0) and not same_shape_within(float("inf"), 1e308, 1e9)
