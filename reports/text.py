"""Formatting shared by the Markdown, HTML and JUnit writers: numbers with
units, semantics in words, the stored JSON numbers (``"inf"``, null)."""

from __future__ import annotations

import math
from typing import Any, Iterable

from reference.json_numbers import number_from_json
from reference.readings import format_value, reading

__all__ = ["number", "fmt_number", "fmt_margin", "fmt_seconds", "semantics_text", "agents_text", "label_text",
           "compact_ints", "where_text", "reading_text", "duration_text"]

_SEMANTICS = {
    "sample": "at a sample",
    "between_samples": "between samples (on the held-input arc)",
    "window": "over a window of steps",
    "record": "from a recorded diagnostic",
}


def number(x: Any) -> float | None:
    """A stored number as a float (``reference.json_numbers.number_from_json``), None/NaN and non-numbers as None."""
    try:
        value = number_from_json(x)
    except ValueError:
        return None
    return None if math.isnan(value) else value


def fmt_number(x: Any, digits: int = 4) -> str:
    """``x`` with ``digits`` significant digits, ``+inf``/``-inf``, or ``n/a``."""
    value = number(x)
    if value is None:
        return "n/a"
    if math.isinf(value):
        return "+inf" if value > 0 else "-inf"
    return f"{value:.{digits}g}"


def fmt_margin(x: Any, units: str) -> str:
    """A margin with its units: ``-0.2 m``, ``3 (dimensionless)``, ``-2 count``."""
    text = fmt_number(x)
    if text == "n/a":
        return text
    if units in ("", "1"):
        return text + ("" if units == "" else " (dimensionless)")
    return f"{text} {units}"


def fmt_seconds(x: Any) -> str:
    """A duration in s, or ``n/a``."""
    value = number(x)
    return "n/a" if value is None else f"{value:.3g} s"


def semantics_text(semantics: str | None) -> str:
    """The witness semantics in words (``at a sample``, ``between samples ...``)."""
    if not semantics:
        return "n/a"
    return _SEMANTICS.get(semantics, semantics.replace("_", " "))


def agents_text(agents: Iterable[int]) -> str:
    """``0, 1`` or ``-``."""
    agents = list(agents)
    return ", ".join(str(a) for a in agents) if agents else "-"


def label_text(label: str) -> str:
    """What the reference label means."""
    return {
        "confirmed": "confirmed: the trajectory conforms to the reference step by step",
        "divergence": "divergence: the trajectory leaves the reference at some step (a defect of the build)",
        "inconclusive": "inconclusive: step-wise conformance could not decide",
        "unchecked": "unchecked (no reference counterpart)",
    }.get(label, label or "-")


def compact_ints(values: Iterable[int], limit: int = 12) -> str:
    """``1, 2, 3, ... (+n more)`` for long lists."""
    values = list(values)
    shown = ", ".join(str(v) for v in values[:limit])
    return shown + (f", ... (+{len(values) - limit} more)" if len(values) > limit else "")


def where_text(step: Any, t: Any, semantics: str | None) -> str:
    """``step 14, t = 1.4 s, at a sample``."""
    parts = []
    if step is not None:
        parts.append(f"step {step}")
    if number(t) is not None:
        parts.append(f"t = {fmt_number(t, 6)} s")
    if semantics:
        parts.append(semantics_text(semantics))
    return ", ".join(parts) if parts else "n/a"


def reading_text(name: str, value: Any) -> str:
    """A value of the reading ``name`` of the paper with its units (``reference.readings``): ``0.5 m``, ``radius``."""
    r = reading(name)
    return format_value(value, r.numeric.units if r.numeric else "")


def duration_text(seconds: float) -> str:
    """``45 s``, ``3 min 20 s``, ``2 h 5 min``."""
    seconds = max(int(round(seconds)), 0)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60} s"
    return f"{seconds // 3600} h {seconds % 3600 // 60} min"
