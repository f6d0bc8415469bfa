"""Which of an implementation's property violations are its own defects.

A property the implementation violates on a case where the reference keeps
it is a regression -- unless the implementation's trajectory conforms to the
reference step by step (``falsify.conformance``): then it is an execution of
the controller as specified, through near-ties or through differences below
the tolerance that the closed loop amplified, and the violation is a
property of the specification, reported as known ("violation through a
near-tie at step k"), not as a failure of the implementation.
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

import numpy as np

import properties
import reference

from ..conformance import ConformanceReport
from .checks import Finding

__all__ = ["compare_verdicts", "bounds_finding", "conformance_finding"]


def _excuse(report: ConformanceReport | None, witness_step: int | None) -> str | None:
    """Why a violation on a conforming trajectory is the specification's (None: it is not excused)."""
    if report is None or not report.conforms:
        return None
    before = [b for b in report.taken if witness_step is None or b.step <= witness_step]
    if before:
        last = before[-1]
        return (f"violation through a near-tie at step {last.step} ({last.record.kind.value} "
                f"{last.record.test}, margin {last.record.margin:.3g}): the trajectory conforms to the reference")
    return ("the trajectory conforms to the reference at every step (a branch of the controller's own dynamics, "
            "below the control tolerance at each step)")


def compare_verdicts(impl: Mapping[str, properties.Verdict], ref_verdict: Callable[[str], str | None], check: str,
                     case: str, ids: Sequence[str],
                     conformance: ConformanceReport | None = None) -> tuple[list[Finding], list[Finding]]:
    """(findings, known): the implementation's violations, split by whether
    they are its own (the reference keeps the property and the trajectory
    does not conform) or known (the reference violates it too, or the
    trajectory conforms)."""
    findings, known = [], []
    for pid in ids:
        v = impl.get(pid)
        if v is None or v.status is not properties.Status.VIOLATED:
            continue
        witness = v.witness.step if v.witness is not None else None
        text = f"{v.message} (margin {v.margin:.4g} {v.units})"
        if ref_verdict(pid) == "violated":
            known.append(Finding(check, pid, case, text + "; the reference violates it too", witness,
                                 {"margin": v.margin, "known": "reference"}))
            continue
        excuse = _excuse(conformance, witness)
        if excuse is not None:
            known.append(Finding(check, pid, case, f"{text}; {excuse}", witness,
                                 {"margin": v.margin, "known": "conforming"}))
            continue
        findings.append(Finding(check, pid, case, text, witness, {"margin": v.margin}))
    return findings, known


def bounds_finding(raw_controls: np.ndarray | None, scenario: reference.Scenario, case: str,
                   check: str) -> Finding | None:
    """The simulator clips controls; the gate also judges what was asked for."""
    if raw_controls is None or not len(raw_controls):
        return None
    p = scenario.params
    excess = np.maximum(np.abs(raw_controls[..., 0]) - p.v_max, np.abs(raw_controls[..., 1]) - p.omega_max)
    k, a = np.unravel_index(np.argmax(excess), excess.shape)
    if excess[k, a] <= 1e-9:
        return None
    return Finding(check, "input-bounds", case, f"agent {a} asked for (v, omega) = {raw_controls[k, a].tolist()} "
                   f"beyond the bounds ({p.v_max}, {p.omega_max})", int(k))


def conformance_finding(report: ConformanceReport, case: str, rows: Sequence[str] = ()) -> Finding:
    """The finding of a trajectory that does not conform (its first non-conforming step)."""
    first = report.first
    assert first is not None
    details = {"agent": first.agent, "aspect": first.aspect,
               "differences": [d.to_json() for d in first.differences],
               "near_ties": [r.to_json() for r in first.near_ties], "branches_tried": first.branches_tried}
    if first.problem is not None:
        details["problem"] = dict(first.problem)
    message = first.describe()
    if rows:
        details["rows"] = list(rows)
        message += f"; constraint rows that differ: {', '.join(rows)}"
    return Finding("conformance", "nonconforming", case, message, first.step, details)
