"""The gate's findings and checks' verdicts."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["Finding", "CheckResult"]


@dataclass(frozen=True)
class Finding:
    """One thing the implementation got wrong (or, in ``known``, a failure
    the reference shares).

    Attributes
    ----------
    check : str
        ``corpus``, ``conformance``, ``differential.closed-loop``,
        ``differential.qp``, ``properties`` or ``containment``.
    name : str
        What failed: a property id, ``nonconforming``, a fault kind, ...
    case : str
        The corpus entry or generated case.
    message : str
    step : int or None
    details : dict
    """

    check: str
    name: str
    case: str
    message: str
    step: int | None = None
    details: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"check": self.check, "name": self.name, "case": self.case, "message": self.message,
                "step": self.step, "details": self.details}


@dataclass(frozen=True)
class CheckResult:
    """The verdict of one check over all its cases."""

    name: str
    cases: tuple[str, ...]
    findings: tuple[Finding, ...] = ()
    known: tuple[Finding, ...] = ()
    note: str = ""
    info: tuple[tuple[str, str], ...] = ()  #: (case, what the check found there) for cases without findings

    @property
    def passed(self) -> bool:
        return not self.findings

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "verdict": "pass" if self.passed else "fail", "cases": list(self.cases),
                "findings": [f.to_json() for f in self.findings], "known": [f.to_json() for f in self.known],
                "note": self.note, "info": {case: text for case, text in self.info}}
