"""Verdicts: the outcome of one property on one trace.

Every verdict carries a status, a signed robustness margin (negative exactly
when the property is violated, docs/architecture.md "every verdict has a margin") and
a witness saying where: step, time, agents, obstacle, group, the value there,
and for the continuous-time properties whether the witness is at a sampling
instant or only between samples (docs/architecture.md "continuous time matters").
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, Mapping

from reference.json_numbers import json_number, json_value, number_from_json

__all__ = ["Status", "Semantics", "Witness", "Verdict"]


class Status(enum.Enum):
    """Outcome of a property.

    ``NOT_APPLICABLE`` means the trace lacks the data the property needs (no
    ``edges.csv``, no ``qp.csv``, no solver, fewer than two agents); it is
    never a pass in disguise.
    """

    HOLDS = "holds"
    VIOLATED = "violated"
    NOT_APPLICABLE = "not_applicable"


class Semantics(enum.Enum):
    """What kind of evidence a witness is.

    ``SAMPLE``: at a sampling instant t_k (the recorded pose).
    ``BETWEEN_SAMPLES``: strictly inside a period (t_k, t_{k+1}), on the arc
    of the held input, while the samples at both ends satisfy the property.
    ``WINDOW``: over a window of consecutive steps (deadlock, livelock).
    ``RECORD``: a recorded diagnostic -- a ``qp.csv`` row, an event, a
    column of ``states.csv`` -- rather than the motion.
    """

    SAMPLE = "sample"
    BETWEEN_SAMPLES = "between_samples"
    WINDOW = "window"
    RECORD = "record"


@dataclass(frozen=True)
class Witness:
    """Where a property is violated (or, when it holds, where it is tightest).

    Attributes
    ----------
    step : int or None
        Index k of the sample t_k, or of the period [t_k, t_{k+1}).
    t : float or None
        Time (s) of the witness; strictly inside the period for
        ``BETWEEN_SAMPLES``.
    agents : tuple of int
        The agents involved (a pair for inter-agent safety).
    obstacle : int or None
        Index of the obstacle in ``scenario.obstacles``.
    group : int or None
        The group, for connectivity and planner properties.
    value : float or None
        The property's quantity at the witness (a distance in m, a lambda2,
        a speed in m/s, ...); the verdict's ``units`` apply only to the margin.
    semantics : Semantics or None
    note : str
        One line of human-readable detail.
    """

    step: int | None = None
    t: float | None = None
    agents: tuple[int, ...] = ()
    obstacle: int | None = None
    group: int | None = None
    value: float | None = None
    semantics: Semantics | None = None
    note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "agents", tuple(int(a) for a in self.agents))
        if self.step is not None:
            object.__setattr__(self, "step", int(self.step))
        for name in ("t", "value"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, float(v))
        for name in ("obstacle", "group"):
            v = getattr(self, name)
            if v is not None:
                object.__setattr__(self, name, int(v))

    def to_json(self) -> dict[str, Any]:
        return {
            "step": self.step,
            "t": json_number(self.t),
            "agents": list(self.agents),
            "obstacle": self.obstacle,
            "group": self.group,
            "value": json_number(self.value),
            "semantics": None if self.semantics is None else self.semantics.value,
            "note": self.note,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Witness":
        """The inverse of :meth:`to_json`; an absent field takes its default."""
        semantics = data.get("semantics")
        t, value = data.get("t"), data.get("value")
        return cls(step=data.get("step"), t=None if t is None else number_from_json(t),
                   agents=tuple(data.get("agents") or ()), obstacle=data.get("obstacle"), group=data.get("group"),
                   value=None if value is None else number_from_json(value),
                   semantics=None if semantics is None else Semantics(semantics), note=str(data.get("note", "")))

    def describe(self) -> str:
        """A short phrase: ``step 12 (t=1.23 s, between samples) agents 3,9``."""
        parts = []
        if self.step is not None:
            where = f"step {self.step}"
            extra = []
            if self.t is not None:
                extra.append(f"t={self.t:.6g} s")
            if self.semantics is not None:
                extra.append(self.semantics.value.replace("_", " "))
            parts.append(where + (f" ({', '.join(extra)})" if extra else ""))
        if self.group is not None:
            parts.append(f"group {self.group}")
        if self.agents:
            shown = ",".join(map(str, self.agents[:6])) + (f",... (+{len(self.agents) - 6})" if len(self.agents) > 6 else "")
            parts.append(("agent " if len(self.agents) == 1 else "agents ") + shown)
        if self.obstacle is not None:
            parts.append(f"obstacle {self.obstacle}")
        return " ".join(parts)


@dataclass(frozen=True)
class Verdict:
    """The outcome of one property on one trace.

    Attributes
    ----------
    property_id : str
        The stable id (``safety.agents``, ...).
    status : Status
    margin : float
        Signed robustness: ``< 0`` exactly when ``status`` is VIOLATED,
        ``>= 0`` when it HOLDS (``+inf`` when nothing constrains it), NaN when
        NOT_APPLICABLE.  Each property documents its units and definition
        (``docs/properties.md``).
    message : str
        One line for a person.
    witness : Witness or None
        The first violation in time when VIOLATED; the tightest point when
        it HOLDS; None when NOT_APPLICABLE.
    worst : Witness or None
        Where the margin is attained (the deepest violation); may differ
        from ``witness``, which is the *first* one.
    units : str
        Units of ``margin`` (``m``, ``1``, ``m/s``, ``count``).
    count : int
        Number of violating items (pair-samples, steps, records, ...).
    details : mapping
        Further figures (read-only), e.g. the margin at the samples only.
    robustness : float
        The search robustness: a quantity continuous in the scenario that
        grades how close the trace comes to a violation before it happens
        (distances in m, speeds in m/s; ``docs/properties.md`` defines it
        per property).  It has the margin's sign -- ``< 0`` exactly when
        the verdict is VIOLATED -- but not its value: it does not decide
        the verdict (:meth:`graded` keeps the sign).  Defaults to the margin
        when the property has no better graded quantity; NaN when
        NOT_APPLICABLE.
    """

    property_id: str
    status: Status
    margin: float
    message: str
    witness: Witness | None = None
    worst: Witness | None = None
    units: str = ""
    count: int = 0
    details: Mapping[str, Any] = field(default_factory=dict)
    robustness: float = math.nan

    def __post_init__(self) -> None:
        object.__setattr__(self, "margin", float(self.margin))
        robustness = float(self.robustness)
        if math.isnan(robustness) and self.status is not Status.NOT_APPLICABLE:
            robustness = self.margin
        object.__setattr__(self, "robustness", robustness)
        object.__setattr__(self, "count", int(self.count))
        object.__setattr__(self, "details", MappingProxyType(dict(self.details)))
        m = self.margin
        if self.status is Status.VIOLATED and not m < 0:
            raise ValueError(f"{self.property_id}: a violated verdict needs a negative margin, got {m!r}")
        if self.status is Status.HOLDS and not m >= 0:
            raise ValueError(f"{self.property_id}: a holding verdict needs a non-negative margin, got {m!r}")
        r = self.robustness
        if self.status is Status.VIOLATED and not r < 0:
            raise ValueError(f"{self.property_id}: a violated verdict needs a negative robustness, got {r!r}")
        if self.status is Status.HOLDS and not r >= 0:
            raise ValueError(f"{self.property_id}: a holding verdict needs a non-negative robustness, got {r!r}")

    def graded(self, robustness: float) -> "Verdict":
        """This verdict with the search robustness ``robustness``, its sign made the verdict's.

        A graded quantity sampled more coarsely than the verdict decides (the
        arcs at a few instants, say) can sit on the wrong side of 0 by a
        rounding or a sampling gap; the verdict decides, so the value is
        clipped to ``[0, inf]`` when it holds and below 0 when it is violated.
        A NOT_APPLICABLE verdict is returned unchanged.
        """
        if not self.applicable or math.isnan(robustness):
            return self
        if self.violated:
            return replace(self, robustness=min(float(robustness), -math.ulp(0.0)))
        return replace(self, robustness=max(float(robustness), 0.0))

    @property
    def holds(self) -> bool:
        return self.status is Status.HOLDS

    @property
    def violated(self) -> bool:
        return self.status is Status.VIOLATED

    @property
    def applicable(self) -> bool:
        return self.status is not Status.NOT_APPLICABLE

    @classmethod
    def not_applicable(cls, property_id: str, message: str, units: str = "", **details: Any) -> "Verdict":
        """A NOT_APPLICABLE verdict (margin NaN) saying what data is missing."""
        return cls(property_id, Status.NOT_APPLICABLE, math.nan, message, units=units, details=details)

    def to_json(self) -> dict[str, Any]:
        """The ``summary.json`` entry of this verdict."""
        w = self.witness
        out: dict[str, Any] = {
            "verdict": self.status.value,
            "margin": json_number(self.margin),
            "robustness": json_number(self.robustness),
            "units": self.units,
            "count": self.count,
            "message": self.message,
            "step": None if w is None else w.step,
            "t": None if w is None else json_number(w.t),
            "agents": [] if w is None else list(w.agents),
            "obstacle": None if w is None else w.obstacle,
            "group": None if w is None else w.group,
            "value": None if w is None else json_number(w.value),
            "semantics": None if w is None or w.semantics is None else w.semantics.value,
            "witness": None if w is None else w.to_json(),
            "worst": None if self.worst is None else self.worst.to_json(),
            "details": json_value(dict(self.details)),
        }
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any], property_id: str | None = None) -> "Verdict":
        """The inverse of :meth:`to_json` (the step, t, agents, ... of the
        witness are read from ``witness``); ``property_id`` defaults to the
        entry's ``property``.  An absent field takes its default, so that a
        shorter record (a run log's) reads too.

        Raises
        ------
        ValueError
            For an unknown verdict, a number that is not one, or margins whose
            sign contradicts the verdict.
        """
        pid = str(data["property"]) if property_id is None else property_id
        witness, worst = data.get("witness"), data.get("worst")
        return cls(pid, Status(data["verdict"]), number_from_json(data.get("margin")), str(data.get("message", "")),
                   witness=None if witness is None else Witness.from_json(witness),
                   worst=None if worst is None else Witness.from_json(worst), units=str(data.get("units", "")),
                   count=int(data.get("count", 0)), details=dict(data.get("details") or {}),
                   robustness=number_from_json(data.get("robustness")))
