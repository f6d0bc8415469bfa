"""Validated JSON fields of the ``scenario/1`` format: each check names the
field (``agents[3].start[1]``) and the offending value in its error."""

from __future__ import annotations

import math
from typing import Any, Sequence

from .errors import ScenarioError

__all__ = ["number", "vector"]


def number(where: str, value: Any) -> float:
    """A finite number (not a bool), as float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(f"{where}: expected a number, got {value!r}")
    if not math.isfinite(value):
        raise ScenarioError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def vector(where: str, value: Any, n: int, names: str) -> tuple[float, ...]:
    """A list of ``n`` finite numbers; ``names`` spells them in the message."""
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != n:
        raise ScenarioError(f"{where}: expected [{names}], got {value!r}")
    return tuple(number(f"{where}[{k}]", v) for k, v in enumerate(value))
