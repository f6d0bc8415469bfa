"""One rule for non-finite numbers in the suite's JSON files (reference.json_numbers)."""

from __future__ import annotations

import enum
import json
import math
from pathlib import Path

import numpy as np
import pytest

from falsify.evaluate import Evaluation
from falsify.search.engines.result import decode_margin, encode_margin
from reference.json_numbers import json_finite, json_number, json_text, json_value, number_from_json


@pytest.mark.parametrize("x, encoded", [(1.5, 1.5), (-0.0, -0.0), (3, 3.0), (np.float32(2.0), 2.0),
                                        (math.inf, "inf"), (-math.inf, "-inf"), (math.nan, None), (None, None)])
def test_json_number(x, encoded):
    assert json_number(x) == encoded and type(json_number(x)) is type(encoded)


@pytest.mark.parametrize("x", [1.5, -2.0, math.inf, -math.inf])
def test_numbers_read_back(x):
    assert number_from_json(json.loads(json.dumps(json_number(x)))) == x


@pytest.mark.parametrize("old, value", [("nan", math.nan), ("+inf", math.inf), (None, math.nan), ("-inf", -math.inf)])
def test_older_spellings_are_read(old, value):
    got = number_from_json(old)
    assert (math.isnan(got) and math.isnan(value)) or got == value


@pytest.mark.parametrize("bad", [True, [1.0], {"x": 1}, "fast"])
def test_what_is_not_a_number_is_refused(bad):
    with pytest.raises(ValueError):
        number_from_json(bad)


class _Colour(enum.Enum):
    RED = "red"


def test_json_value_converts_recursively():
    data = {1: (np.int64(2), np.bool_(True), {3.0, 1.0}), "a": np.array([1.0, np.inf, np.nan]),
            "e": _Colour.RED, "p": Path("x") / "y"}
    assert json_value(data) == {"1": [2, True, [1.0, 3.0]], "a": [1.0, "inf", None], "e": "red", "p": "x/y"}
    json.dumps(json_value(data), allow_nan=False)


def test_a_nan_margin_is_written_as_null_not_as_minus_infinity():
    ev = Evaluation(margins={"p": math.nan, "q": -math.inf}, violated=(), verdicts=(), steps=1, wall_time=0.0,
                    robustness={"p": math.nan, "q": 2.0})
    data = ev.to_json()
    assert data["margins"] == {"p": None, "q": "-inf"} and data["robustness"] == {"p": None, "q": 2.0}
    assert encode_margin(math.nan) is None and math.isnan(decode_margin(encode_margin(math.nan)))


@pytest.mark.parametrize("x, encoded", [(1.5, 1.5), (math.inf, None), (-math.inf, None), (math.nan, None), (None, None)])
def test_json_finite_writes_null_for_every_non_finite_value(x, encoded):
    assert json_finite(x) == encoded


@pytest.mark.parametrize("old", ["Infinity", "+inf", "inf"])
def test_the_older_infinities_are_read(old):
    assert number_from_json(old) == math.inf and number_from_json("-" + old.lstrip("+")) == -math.inf


def test_null_means_infinity_where_the_format_says_so():
    assert number_from_json(None, null=math.inf) == math.inf and number_from_json(2.0, null=math.inf) == 2.0
    assert number_from_json(json_finite(math.inf), null=math.inf) == math.inf


def test_bare_nan_and_infinity_tokens_of_older_files_still_load():
    data = json.loads('{"a": NaN, "b": Infinity, "c": -Infinity}')
    assert math.isnan(number_from_json(data["a"])) and number_from_json(data["b"]) == math.inf
    assert number_from_json(data["c"]) == -math.inf


def test_json_text_writes_no_bare_nan_or_infinity():
    text = json_text({"m": [math.nan, math.inf, -math.inf, 1.0]}, indent=2)
    assert "NaN" not in text and "Infinity" not in text
    assert json.loads(text) == {"m": [None, "inf", "-inf", 1.0]}
    assert json_text({"a": (1, 2.5)}, separators=(",", ":")) == json.dumps({"a": [1, 2.5]}, separators=(",", ":"))


def test_a_nan_margin_reads_back_from_a_checkpoint_as_nan_not_as_a_violation(tmp_path):
    from falsify.search.checkpoint import RunLog
    from falsify.search.engines.result import RunPhase, RunRecord

    record = RunRecord("open-field", RunPhase.GENERATE, "k", 2, 0, {"p": math.nan, "q": -math.inf, "r": 0.5}, ("q",),
                       robustness={"p": math.nan})
    log = RunLog(tmp_path / "log.jsonl", {"index": 0})
    log.append(record.to_json())
    back = RunRecord.from_json(log.read()[0])
    assert math.isnan(back.margins["p"]) and math.isnan(back.robustness["p"])
    assert back.margins["q"] == -math.inf and back.margins["r"] == 0.5
    assert '"p":null' in (tmp_path / "log.jsonl").read_text()


def test_every_stored_counterexample_still_loads():
    from falsify.search.counterexample import Counterexample

    files = sorted((Path(__file__).parents[2] / "falsify" / "corpus" / "counterexamples").glob("*.json"))
    assert files
    for path in files:
        cex = Counterexample.load(path)
        assert cex.margin < 0, path
