"""Non-finite numbers in the suite's JSON files: one rule for all of them.

JSON has no NaN and no infinity (``json.dumps`` would write ``NaN`` and
``Infinity``, which other readers reject).  Every file the suite writes
spells them alike: a finite number as it is, +-infinity as the strings
``"inf"`` / ``"-inf"`` (a margin with nothing to measure), NaN (not
applicable, not computed) as ``null``.  :func:`number_from_json` reads those
and the spellings older files used (``"nan"``, ``"+inf"``).

``summary.json`` of a trace is the one exception, by its documented format
(docs/trace-format.md): its headline distances are ``null`` when infinite.
"""

from __future__ import annotations

import enum
import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

__all__ = ["json_number", "json_value", "number_from_json"]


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


def number_from_json(value: Any) -> float:
    """The inverse of :func:`json_number`: None is NaN, the strings are parsed.

    Raises
    ------
    ValueError
        For a value that is not a number, a number's string, or None.
    """
    if value is None:
        return math.nan
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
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
