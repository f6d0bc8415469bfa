"""Count-valued verdicts for the combinatorial properties (records, events,
assignments): there is no distance to a violation, so the margin is
``+1`` when every checked item is consistent and ``-(number of defects)``
otherwise (units ``count``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .verdict import Semantics, Status, Verdict, Witness

__all__ = ["Defect", "count_verdict"]


@dataclass(frozen=True)
class Defect:
    """One inconsistent record: where, who, and what is wrong."""

    step: int | None
    note: str
    agents: tuple[int, ...] = ()
    group: int | None = None
    value: float | None = None
    t: float | None = None
    semantics: Semantics = Semantics.RECORD

    def witness(self) -> Witness:
        return Witness(step=self.step, t=self.t, agents=self.agents, group=self.group, value=self.value,
                       semantics=self.semantics, note=self.note)


def count_verdict(pid: str, defects: list[Defect], checked: int, holds_message: str, **details: Any) -> Verdict:
    """HOLDS (margin +1) without defects, else VIOLATED with margin -len(defects),
    the earliest defect as witness."""
    details = {"checked": checked, **details}
    if not defects:
        return Verdict(pid, Status.HOLDS, 1.0, holds_message, units="count", details=details)
    first = min(defects, key=lambda d: (d.step if d.step is not None else -1))
    more = f" (and {len(defects) - 1} more)" if len(defects) > 1 else ""
    where = f"step {first.step}: " if first.step is not None else ""
    msg = f"{where}{first.note}{more}"
    w = first.witness()
    return Verdict(pid, Status.VIOLATED, -float(len(defects)), msg, w, w, "count", len(defects), details)
