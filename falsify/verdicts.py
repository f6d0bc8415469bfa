"""Verdicts of a trace as ``simulate`` and ``check`` print and record them.

Every applicable property of :mod:`properties` is evaluated (at and between
samples); ``simulate``'s exit code is decided by a *gate*, a selection of
property ids (by default Problem 1.1 and 1.2: safety and connectivity).
The text printed of them is drawn by :mod:`reports.verdict_table`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Mapping

import properties
import reference

__all__ = ["DEFAULT_GATE", "Verdicts", "trace_verdicts", "summary_entries", "merged_summary_fields"]

# Problem 1.1 (safety) and 1.2 (connectivity), the guarantees a run must keep.
DEFAULT_GATE = ("safety", "connectivity")


@dataclass(frozen=True)
class Verdicts:
    """The property verdicts of one trace and the ids that decide the exit code.

    Attributes
    ----------
    verdicts : tuple of properties.Verdict
    gate : tuple of str
        Property ids whose violation makes the run fail.
    """

    verdicts: tuple[properties.Verdict, ...]
    gate: tuple[str, ...]

    @property
    def failures(self) -> tuple[properties.Verdict, ...]:
        """Violated verdicts within the gate."""
        return tuple(v for v in self.verdicts if v.violated and v.property_id in self.gate)

    @property
    def violated(self) -> bool:
        return bool(self.failures)

    def summary_fields(self) -> dict[str, Any]:
        """``properties``, ``violations`` and ``gate`` for ``summary.json``."""
        return {**merged_summary_fields({}, self.verdicts), "gate": list(self.gate)}


def summary_entries(verdicts: Iterable[properties.Verdict]) -> dict[str, Any]:
    """The ``properties`` object of ``summary.json``: id -> verdict JSON."""
    return {v.property_id: v.to_json() for v in verdicts}


def merged_summary_fields(summary: Mapping[str, Any], verdicts: Iterable[properties.Verdict]) -> dict[str, Any]:
    """``properties`` (the stored ones updated with ``verdicts``) and ``violations``
    (``"id: message"`` of every stored violated property)."""
    stored = summary.get("properties")
    merged = dict(stored) if isinstance(stored, Mapping) else {}
    merged.update(summary_entries(verdicts))
    violations = [f"{pid}: {entry.get('message', '')}" for pid, entry in merged.items()
                  if isinstance(entry, Mapping) and entry.get("verdict") == properties.Status.VIOLATED.value]
    return {"properties": merged, "violations": violations}


def trace_verdicts(trace: reference.Trace, *, gate: Iterable[str] = DEFAULT_GATE,
                   options: properties.Options | Mapping[str, Any] | None = None) -> Verdicts:
    """Every property on ``trace``; ``gate`` (selectors) decides ``violated``."""
    return Verdicts(properties.check_trace(trace, options=options), properties.select(list(gate)))
