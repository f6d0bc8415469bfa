"""Near-duplicate counterexamples: the same property on the same shrunk
scenario, up to a tolerance.

Shards shrink independently, so two of them often end at scenarios that
differ only in the last digits of a coordinate; a campaign keeps the first
(in shard order) and lists the others under it.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

__all__ = ["TOLERANCE", "same_shape_within", "near_duplicates"]

TOLERANCE = 1e-3
"""Largest difference of any number (m, rad, s) between near-duplicate scenarios."""


def same_shape_within(a: Any, b: Any, tolerance: float) -> bool:
    """Whether two JSON values have the same structure, equal strings and
    booleans, and numbers within ``tolerance`` of each other."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return a.keys() == b.keys() and all(same_shape_within(a[k], b[k], tolerance) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same_shape_within(x, y, tolerance) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return a == b or (math.isfinite(a) and math.isfinite(b) and abs(a - b) <= tolerance)
    return a == b


def near_duplicates(first: Mapping[str, Any], other: Mapping[str, Any], tolerance: float = TOLERANCE) -> bool:
    """Whether counterexample JSON ``other`` repeats ``first``: same property,
    controller and steps, scenarios equal up to ``tolerance``."""
    return (first["property"] == other["property"] and first["controller"] == other["controller"]
            and first.get("steps") == other.get("steps")
            and same_shape_within(first["scenario"], other["scenario"], tolerance))
