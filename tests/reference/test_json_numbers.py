"""One rule for non-finite numbers in the suite's JSON files (reference.json_numbers)."""

from __future__ import annotations

import enum
import json
import math
from pathlib import Path

import numpy as np
import pytest

from falsify.engines.result import decode_margin, encode_margin
from falsify.evaluate import Evaluation
from reference.json_numbers import json_number, json_value, number_from_json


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
