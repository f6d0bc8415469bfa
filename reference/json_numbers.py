"""Non-finite numbers in the suite's JSON files: one codec for all of them.

JSON has no NaN and no infinity (``json.dumps`` would write ``NaN`` and
``Infinity``, which other readers reject).  Every file the suite writes
spells them alike (:func:`json_number`): a finite number as it is,
+-infinity as the strings ``"inf"`` / ``"-inf"`` (a margin with nothing to
measure), NaN (not applicable, not computed) as ``null``.

A few fields document ``null`` for "nothing to measure" instead (the
headline distances of a trace's ``summary.json``, the margin of a decision
without a runner-up, the margins of an assessment, a campaign cell's
``min_margin``): they are written by :func:`json_finite` and read back with
``number_from_json(value, null=math.inf)``.

:func:`number_from_json` reads every spelling, including those older files
used: ``"nan"``, ``"+inf"``, ``"Infinity"``, and the bare ``NaN`` /
``Infinity`` that ``json.loads`` already turns into floats.  The formats are
described in docs/trace-format.md (section "Numbers in JSON").
"""

from __future__ import annotations

import enum
import json
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["json_number", "json_finite", "json_value", "json_text", "number_from_json"]


def json_number(x: Any) -> float | str | None:
    """A number for JSON: finite as a float, +-infinity as ``"inf"`` / ``"-inf"``, NaN and None as None."""
    if x is None:
        return None
    x = float(x)
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def json_finite(x: Any) -> float | None:
    """A number for a field whose format writes ``null`` for any non-finite value: finite as a float, else None.

    Read back with ``number_from_json(value, null=math.inf)`` where ``null`` means "nothing to measure".
    """
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def number_from_json(value: Any, *, null: float = math.nan) -> float:
    """The inverse of :func:`json_number` (and of :func:`json_finite`): the strings are parsed.

    Parameters
    ----------
    value : float, int, str or None
        The stored number: a JSON number, ``"inf"``, ``"-inf"``, or an older
        spelling (``"nan"``, ``"+inf"``, ``"Infinity"``), or null.
    null : float
        What ``null`` stands for: NaN (default, :func:`json_number`), or
        infinity for the fields :func:`json_finite` writes.

    Raises
    ------
    ValueError
        For a value that is not a number, a number's string, or None.
    """
    if value is None:
        return null
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, str, np.integer, np.floating)):
        raise ValueError(f"expected a number, got {value!r}")
    return float(value)


def json_value(x: Any) -> Any:
    """``x`` ready for ``json.dumps``: NumPy scalars and arrays, tuples, sets
    (sorted), enums (their values), paths (their text) converted, recursively,
    and every float by :func:`json_number`."""
    if isinstance(x, enum.Enum):
        return x.value
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return json_number(x)
    if isinstance(x, np.ndarray):
        return [json_value(v) for v in x.tolist()]
    if isinstance(x, Mapping):
        return {str(k): json_value(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, set, frozenset)):
        items = sorted(x) if isinstance(x, (set, frozenset)) else x
        return [json_value(v) for v in items]
    if isinstance(x, Path):
        return str(x)
    return x


def json_text(x: Any, **kwargs: Any) -> str:
    """``json.dumps(json_value(x), allow_nan=False, **kwargs)``: the text of a JSON file of the suite."""
    return json.dumps(json_value(x), allow_nan=False, **kwargs)
