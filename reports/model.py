"""The data of a report, as loaded from stored results (frozen records).

A :class:`Report` is what every output (Markdown, HTML, JUnit XML, JSON) is
rendered from; it is built by a loader (:mod:`reports.loading`) from the
files of a result directory and holds no figures -- those are drawn from the
trace directories it points to (:mod:`reports.figures`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

__all__ = ["Fact", "TableRow", "Violation", "Report", "Figure", "ReportPaths"]


@dataclass(frozen=True)
class Fact:
    """One line of the "what was tried" overview.

    Attributes
    ----------
    key : str
        Stable machine name (``budget``, ``families``, ...).
    label : str
        What a person reads (``Budget``).
    value : Any
        JSON value for machines.
    text : str
        The value as a person reads it, with units.
    """

    key: str
    label: str
    value: Any
    text: str


@dataclass(frozen=True)
class TableRow:
    """One cell group of the summary table: a property on a scenario family.

    Attributes
    ----------
    property : str
        Property id (``safety.agents``, ...).
    family : str
        Scenario family (campaign, gate) or scenario name (trace directory).
    runs : int
        Runs on which the property was applicable.
    violations : int
        Runs that violated it.
    min_margin : float or None
        Smallest margin over those runs (negative = violated), in ``units``;
        None when not applicable anywhere; may be +-inf.
    units : str
        Units of the margin (``m``, ``1``, ``m/s``, ``count``).
    status : str
        ``violated``, ``holds`` or ``not_applicable``.
    labels : tuple of str
        Reference labels of its counterexamples (``confirmed``,
        ``divergence``, ``unchecked``), sorted, without repetition.
    counterexamples : tuple of str
        Ids of the :class:`Violation` sections about this row.
    message : str
        One line of detail (the verdict message of a trace).
    """

    property: str
    family: str
    runs: int
    violations: int
    min_margin: float | None
    units: str = ""
    status: str = "holds"
    labels: tuple[str, ...] = ()
    counterexamples: tuple[str, ...] = ()
    message: str = ""


@dataclass(frozen=True)
class Violation:
    """One violation: a counterexample of a campaign, or a violated property
    of a trace directory.

    Attributes
    ----------
    id : str
        Stable section id, e.g. ``safety.agents-dc0bb1fbd676`` (the
        counterexample file's stem) or the property id for a trace.
    property : str
    title : str
        What the property claims, with its source in the paper.
    margin : float or None
        Signed robustness (negative), in ``units``.
    units : str
    step : int or None
        Sample index k of the witness (or of its period [t_k, t_{k+1})).
    t : float or None
        Time of the witness (s).
    agents : tuple of int
        The violating agents.
    obstacle : int or None
        Index of the obstacle involved.
    group : int or None
    value : float or None
        The property's quantity at the witness (a distance in m, a lambda2,
        a mean speed in m/s, ...).
    semantics : str or None
        ``sample``, ``between_samples``, ``window`` or ``record``.
    note : str
        The witness's human-readable note or the verdict message.
    label : str
        ``confirmed``, ``divergence``, ``inconclusive``, ``unchecked`` or ``""`` (trace).
    reference : mapping or None
        The reference's verdict: step-wise ``conformance`` (its report) and
        its own closed-loop re-run (solver, margin, violated, error).
    family, engine : str
        Where the search found it (empty for a trace).
    controller : mapping
        ``kind``, ``solver``, ``options``.
    seed : int or None
    steps : int or None
        Simulated control periods (None = the scenario's ``max_steps``).
    params : mapping
        The scenario's ``params`` (dt, R_s, d_m, v_max, ...).
    n_agents, n_obstacles : int
    violated : tuple of str
        Every property the same run violates.
    case : str
        The gate case (corpus entry, generated case or trace) it was found in.
    file : str or None
        The counterexample file, relative to the report directory.
    trace : str or None
        Its trace directory, relative to the report directory ("." for the
        report of a trace directory itself).
    replay : str or None
        The command that reproduces it.
    """

    id: str
    property: str
    title: str
    margin: float | None
    units: str
    step: int | None = None
    t: float | None = None
    agents: tuple[int, ...] = ()
    obstacle: int | None = None
    group: int | None = None
    value: float | None = None
    semantics: str | None = None
    note: str = ""
    label: str = ""
    reference: Mapping[str, Any] | None = None
    family: str = ""
    engine: str = ""
    controller: Mapping[str, Any] = field(default_factory=dict)
    seed: int | None = None
    steps: int | None = None
    params: Mapping[str, Any] = field(default_factory=dict)
    n_agents: int = 0
    n_obstacles: int = 0
    violated: tuple[str, ...] = ()
    case: str = ""
    file: str | None = None
    trace: str | None = None
    replay: str | None = None


@dataclass(frozen=True)
class Report:
    """Everything a report says, independent of the output format.

    Attributes
    ----------
    kind : str
        ``campaign``, ``gate``, ``trace`` or a registered loader's kind.
    directory : Path
        The result directory (outputs are written into it).
    title : str
    facts : tuple of Fact
        The overview: what was tried (campaign) or what was run (trace).
    rows : tuple of TableRow
        The summary table, property x family.
    violations : tuple of Violation
        One section each, in report order.
    notes : tuple of str
        Remarks for the reader (missing traces, interrupted campaign, ...).
    suites : tuple of (str, float)
        JUnit test suites: family (or scenario) and its wall time (s).
    """

    kind: str
    directory: Path
    title: str
    facts: tuple[Fact, ...] = ()
    rows: tuple[TableRow, ...] = ()
    violations: tuple[Violation, ...] = ()
    notes: tuple[str, ...] = ()
    suites: tuple[tuple[str, float], ...] = ()

    def fact(self, key: str) -> Fact | None:
        """The overview fact named ``key``, if any."""
        return next((f for f in self.facts if f.key == key), None)


@dataclass(frozen=True)
class Figure:
    """One rendered plot.

    Attributes
    ----------
    name : str
        File name (``<section id>-trajectories.png``), unique in the report.
    section : str
        Id of the section it belongs to (a violation id, or ``run``).
    title : str
    alt : str
        Text alternative for the image.
    png : bytes
        The PNG image.
    """

    name: str
    section: str
    title: str
    alt: str
    png: bytes = field(repr=False)


@dataclass(frozen=True)
class ReportPaths:
    """The files :func:`reports.render_directory` wrote.

    Attributes
    ----------
    directory : Path
    kind : str
    markdown, html, junit, json : Path
        ``report.md``, ``report.html``, ``junit.xml``, ``results.json``.
    figures : Path
        The directory of the PNG files the Markdown report links to.
    """

    directory: Path
    kind: str
    markdown: Path
    html: Path
    junit: Path
    json: Path
    figures: Path
