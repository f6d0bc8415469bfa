"""The registry of readings (reference.readings) and how a selection is applied
(reference.reading_apply)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

import reference
from reference.hierarchical import OPTION_NAMES, HierarchicalOptions
from reference.cbfqp import CBFQP_OPTION_NAMES
from reference.qp.problem import QPParams
from reference.reading_apply import applies, prepare, resolve, select, selection_label
from reference.reading_table import markdown_table
from reference.readings import (DEFAULT, LITERAL, READING_SETS, READINGS, Level, ReadingError, parse_value, reading,
                                reading_names)

DOC = Path(__file__).resolve().parents[2] / "docs" / "formalization.md"
APARTMENT = reference.builtin_scenario("apartment")


def _citations():
    for r in READINGS:
        for a in r.alternatives:
            yield r, a.value, a.reads
        if r.numeric is not None:
            yield r, "domain", r.numeric.reads


@pytest.mark.parametrize("r, value, cite", list(_citations()), ids=lambda x: getattr(x, "name", str(x)))
def test_every_alternative_cites_a_quote_or_a_documented_assumption(r, value, cite):
    text = DOC.read_text(encoding="utf-8")
    if cite.is_quote:
        assert len(cite.quote) >= 10 and cite.where  # a sentence, with its place in the paper
    else:
        assert re.fullmatch(r"A\d+[a-z]?", cite.where), cite
        assert f"**{cite.where} " in text or f"**{cite.where}." in text, f"{cite.where} is not in the formalization"
    for a in r.assumptions:
        assert f"**{a} " in text or f"**{a}." in text


def test_the_documented_table_is_the_registry():
    text = DOC.read_text(encoding="utf-8")
    table = text.split("<!-- readings-table -->\n", 1)[1].split("\n<!-- /readings-table -->", 1)[0]
    assert table == markdown_table()


def test_names_values_sets_and_keys_are_consistent():
    assert len(set(reading_names())) == len(READINGS)
    for r in READINGS:
        assert len(set(r.values)) == len(r.values), r.name
        if r.requires:  # a reading that requires another comes after it, and names one of its values
            other = reading(r.requires[0])
            assert reading_names().index(other.name) < reading_names().index(r.name)
            assert r.requires[1] in other.values
        if r.numeric is not None:
            assert all(r.numeric.low <= v <= r.numeric.high for v in r.numeric.grid)
        for a in r.alternatives:
            keys = set(a.options)
            assert keys <= set(OPTION_NAMES), (r.name, keys - set(OPTION_NAMES))
            if r.level is Level.QP:
                assert keys <= set(CBFQP_OPTION_NAMES), (r.name, keys)
            assert set(a.gains) <= set(QPParams.__dataclass_fields__)
            assert set(a.params) <= set(reference.Params.__dataclass_fields__)
    for name, values in READING_SETS.items():
        for k, v in values.items():
            assert reading(k).parse(v) == v, (name, k)


def test_the_default_set_is_what_the_controllers_do_today():
    """Applying the default set changes nothing: the same options as the
    controller's own defaults, no gain written, the scenario unchanged."""
    prepared = prepare(APARTMENT, "hierarchical", {}, {})
    assert prepared.scenario is APARTMENT
    assert HierarchicalOptions.build(APARTMENT.params, **prepared.options) == HierarchicalOptions.build(APARTMENT.params)
    assert prepared.readings == {**{k: v for k, v in DEFAULT.items() if k in prepared.readings},
                                 "d_min": 0.3, "u_min": 0.02, "goal_tolerance": 0.05}
    assert "heading_cone" not in prepared.readings      # requires heading_scope=cone
    assert "leader_max_steps" not in prepared.readings  # requires mode_end=reached
    assert prepared.readings["heading_radius"] == 0.5 and prepared.readings["mode_end"] == "untriggered"
    cbf = prepare(APARTMENT, "cbfqp", {}, {})
    assert cbf.options == {"heading_scope": "radius", "heading_radius": 0.5, "neighbour_velocity": "zero"}
    assert set(cbf.readings) == {r.name for r in READINGS if applies(r, "cbfqp")} - {"heading_cone"}


def test_literal_differs_from_default_where_the_text_is_read_literally():
    changed = {k for k in LITERAL if LITERAL[k] != DEFAULT.get(k)}
    assert changed == {"heading_scope", "neighbour_velocity", "temp_goal_filter", "tie_break", "follow_update",
                       "mode_end", "trigger_speed", "leader_pool"}
    assert selection_label(select("literal", {}, "hierarchical"), "hierarchical") == "literal"
    assert "leader_max_steps" not in select("literal", {}, "hierarchical")   # mode_end=never: no timeout
    assert set(select("literal", {}, "cbfqp")) == {"heading_scope", "theta_thr", "alpha_bounds", "connect_radius",
                                                   "neighbour_velocity"}


@pytest.mark.parametrize("text, value", [("pi/6", math.pi / 6), ("2*pi", 2 * math.pi), ("pi", math.pi),
                                         ("0.5", 0.5), (0.25, 0.25), ("3", 3.0)])
def test_parse_value(text, value):
    assert parse_value(text) == pytest.approx(value, rel=1e-15)


@pytest.mark.parametrize("text", ["abc", True, "nan", "inf", "pi/0", ""])
def test_parse_value_refuses(text):
    assert parse_value(text) is None


@pytest.mark.parametrize("selection, kind, message", [
    ({"nope": 1}, "hierarchical", "unknown reading 'nope' (known: heading_scope, "),
    ({"heading_scope": "wide"}, "hierarchical", "unknown value 'wide' (known: all, radius, cone)"),
    ({"theta_thr": 2.0}, "cbfqp", "expected a number in [0.01, pi/2] rad, got 2.0 (grid: pi/12, pi/6, pi/4)"),
    ({"heading_cone": 1.0}, "hierarchical", "applies only with heading_scope=cone"),
    ({"probe": "turned"}, "cbfqp", "does not concern controller 'cbfqp'"),
    ({"d_min": 0.2}, "mpc", "does not concern controller 'mpc'"),
])
def test_bad_selections_name_what_is_known(selection, kind, message):
    with pytest.raises(ReadingError) as info:
        resolve(selection, kind)
    assert message in str(info.value)


def test_resolve_adds_the_readings_a_value_requires():
    assert resolve({"heading_scope": "radius"}, "cbfqp") == {"heading_scope": "radius", "heading_radius": 0.5}
    assert resolve({"heading_scope": "radius", "heading_radius": "1"}, "cbfqp")["heading_radius"] == 1.0
    assert resolve({"probe": "rollout"}, "hierarchical") == {"probe": "rollout", "probe_steps": 5.0}
    with pytest.raises(ReadingError):   # theta_thr is a QP reading
        resolve({"theta_thr": "pi/12"}, "mpc")


def test_selected_gains_and_parameters_are_set_and_removed():
    gained = APARTMENT.replace(params=APARTMENT.params.replace(gains={"alpha_min": -1.0, "theta_threshold": 0.3}))
    out = prepare(gained, "cbfqp", {"alpha_bounds": "free", "connect_radius": "inside", "u_min": 0.05}, {})
    assert out.scenario.params.gains == {"connect_radius": pytest.approx(1.6), "theta_threshold": 0.3}
    assert out.scenario.params.u_min == 0.05
    assert out.readings["theta_thr"] == 0.3          # the scenario's own gain, read back
    assert out.readings["connect_radius"] == "inside"
    soft = prepare(gained, "cbfqp", {}, {})           # the default set does not undo the scenario's gains
    assert soft.scenario.params.gains == {"alpha_min": -1.0, "theta_threshold": 0.3}
    assert soft.readings["alpha_bounds"] == "custom"  # alpha_min = -1 is neither free nor class-K
    assert QPParams.from_params(prepare(APARTMENT, "cbfqp", {"alpha_bounds": "class_k"}, {}).scenario.params).alpha_min == 0


def test_a_selected_reading_may_not_contradict_an_explicit_option():
    with pytest.raises(ReadingError, match="sets option neighbour_velocity='previous'"):
        prepare(APARTMENT, "cbfqp", {"neighbour_velocity": "previous"}, {"neighbour_velocity": "zero"})
    kept = prepare(APARTMENT, "cbfqp", {}, {"neighbour_velocity": "previous"})   # the default set yields
    assert kept.options["neighbour_velocity"] == "previous" and kept.readings["neighbour_velocity"] == "previous"


def test_every_default_grid_combination_is_a_valid_selection():
    from falsify.experiments.reading_sweep import full_config, plan

    combos = plan(full_config())
    assert len(combos) == 3 * 4 * 2 * 3 * 3
    for combo in combos[::17]:
        for (scenario, kind), run in combo.runs.items():
            prepare(reference.builtin_scenario(scenario), kind, run.readings, {})


def test_the_literal_set_reads_the_printed_text_wherever_an_alternative_quotes_it():
    from reference.readings import LITERAL, READINGS

    for r in READINGS:
        if r.numeric is not None:
            continue
        chosen = r.alternative(LITERAL[r.name])
        if any(a.reads.is_quote for a in r.alternatives):
            assert chosen.reads.is_quote, r.name


def test_the_default_is_the_sweeps_charitable_combination_and_the_other_sets_differ_where_named():
    from reference.readings import CHARITABLE, FORMER_DEFAULT, RUNNER_UP

    assert CHARITABLE == DEFAULT
    assert {k: v for k, v in DEFAULT.items() if FORMER_DEFAULT.get(k) != v} == {"heading_scope": "radius",
                                                                               "mode_end": "untriggered"}
    assert {k: v for k, v in RUNNER_UP.items() if DEFAULT.get(k) != v} == {"temp_goal_set": "disc", "mode_end": "never"}
    hierarchical = select("default", {}, "hierarchical")
    assert hierarchical["heading_radius"] == 0.5 and "leader_max_steps" not in hierarchical
    assert select("charitable", {}, "hierarchical") == hierarchical
    assert selection_label(select("former-default", {}, "hierarchical"), "hierarchical") == "former-default"
    assert select("former-default", {}, "hierarchical")["leader_max_steps"] == 200.0
    assert select("runner-up", {}, "cbfqp") == select("default", {}, "cbfqp")   # planner readings only
    assert select("former-default", {}, "cbfqp")["heading_scope"] == "all" and "mode_end" not in select(
        "former-default", {}, "cbfqp")
