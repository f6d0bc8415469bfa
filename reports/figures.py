"""Draw the figures of a report from the trace directories it points to.

Campaign-like reports get two figures per counterexample (trajectories at
the violation, time series); a trace directory's report gets the time
series of the run with every violation marked and one trajectory figure per
violation (or one at the last sample when nothing is violated).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import sys
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import reference

from .model import Figure, Report, Violation
from .plots import DEFAULT_DPI, Mark, timeseries_png, trajectory_png
from .series import trace_series
from .text import agents_text, fmt_margin

__all__ = ["RUN_SECTION", "ReportFigures", "report_figures", "default_workers"]

# Section id of the run-level figures of a trace directory's report.
RUN_SECTION = "run"


@dataclass(frozen=True)
class ReportFigures:
    """The figures of a report, by section, and what could not be drawn.

    Attributes
    ----------
    by_section : tuple of (str, tuple of Figure)
        Section id (a violation id, or ``run``) and its figures, in order.
    notes : tuple of str
        Traces that could not be read (the section says so instead).
    """

    by_section: tuple[tuple[str, tuple[Figure, ...]], ...] = ()
    notes: tuple[str, ...] = ()

    def of(self, section: str) -> tuple[Figure, ...]:
        """The figures of ``section`` (empty when it has none)."""
        return next((figs for sid, figs in self.by_section if sid == section), ())

    @property
    def all(self) -> tuple[Figure, ...]:
        return tuple(f for _, figs in self.by_section for f in figs)


def _mark(v: Violation) -> Mark:
    return Mark(property=v.property, step=v.step, t=v.t, agents=v.agents, obstacle=v.obstacle, value=v.value,
                semantics=v.semantics)


def _caption(v: Violation) -> str:
    return f"{v.property}, margin {fmt_margin(v.margin, v.units)}, agents {agents_text(v.agents)}"


def _violation_figures(trace: reference.Trace, v: Violation, dpi: int) -> tuple[Figure, ...]:
    mark = _mark(v)
    series = trace_series(trace, tuple(s for s in (v.step,) if s is not None))
    where = f"step {v.step}" if v.step is not None else "last sample"
    return (
        Figure(f"{v.id}-trajectories.png", v.id, f"Trajectories and graph at the violation ({where})",
               f"Paths, obstacles, goals and communication graph of {_caption(v)}",
               trajectory_png(trace, mark, title=f"{v.property}: plane at {where}", dpi=dpi)),
        Figure(f"{v.id}-timeseries.png", v.id, "Distances to the safety bounds, lambda2 and mean speed",
               f"Time series of {_caption(v)}",
               timeseries_png(trace, series, (mark,), title=f"{v.property}: over time", dpi=dpi)),
    )


def _run_figures(trace: reference.Trace, report: Report, dpi: int) -> list[tuple[str, tuple[Figure, ...]]]:
    marks = tuple(_mark(v) for v in report.violations)
    series = trace_series(trace, tuple(m.step for m in marks if m.step is not None))
    name = trace.scenario.name
    sections = [(RUN_SECTION, (Figure(
        f"{RUN_SECTION}-timeseries.png", RUN_SECTION, "Distances to the safety bounds, lambda2 and mean speed",
        f"Time series of the run of {name}" + (f" with {len(marks)} violation(s) marked" if marks else ""),
        timeseries_png(trace, series, marks, title=f"{name}: over time", dpi=dpi)),))]
    if not report.violations:
        sections[0] = (RUN_SECTION, (Figure(
            f"{RUN_SECTION}-trajectories.png", RUN_SECTION, "Trajectories (graph at the last sample)",
            f"Paths, obstacles and goals of the run of {name}",
            trajectory_png(trace, None, title=f"{name}: plane at the last sample", dpi=dpi)),) + sections[0][1])
    for v in report.violations:
        where = f"step {v.step}" if v.step is not None else "last sample"
        sections.append((v.id, (Figure(
            f"{v.id}-trajectories.png", v.id, f"Trajectories and graph at the violation ({where})",
            f"Paths, obstacles, goals and communication graph of {_caption(v)}",
            trajectory_png(trace, _mark(v), title=f"{v.property}: plane at {where}", dpi=dpi)),)))
    return sections


def _draw_counterexample(job: tuple[str, Violation, int]) -> tuple[str, tuple[Figure, ...], str | None]:
    """Worker: the figures of one counterexample (a top-level function, for process pools)."""
    directory, v, dpi = job
    try:
        trace = reference.read_trace(Path(directory) / str(v.trace))
    except reference.TraceError as exc:
        return v.id, (), f"{v.trace}: no plots, the trace cannot be read ({exc})"
    return v.id, _violation_figures(trace, v, dpi), None


def _available_cpus() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def default_workers(jobs: int) -> int:
    """Processes for ``jobs`` counterexamples: 1 below 8, else up to the available CPUs (at most 4)."""
    if jobs < 8:
        return 1
    return max(1, min(_available_cpus(), 4, jobs // 4))


def _pool_context():
    """``fork`` on Linux (the workers inherit the imported modules: no start-up
    cost, and no re-import of the caller's main module); ``spawn`` elsewhere."""
    if sys.platform.startswith("linux"):
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context("spawn")


def _draw_parallel(jobs: list, workers: int) -> list | None:
    """Draw ``jobs`` on a process pool; None when no pool can be had (then the caller draws serially)."""
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=_pool_context()) as pool:
            return list(pool.map(_draw_counterexample, jobs, chunksize=max(1, len(jobs) // (4 * workers))))
    except (BrokenProcessPool, OSError, RuntimeError, pickle.PicklingError):
        return None


def report_figures(report: Report, *, dpi: int = DEFAULT_DPI, workers: int | None = None) -> ReportFigures:
    """Draw every figure of ``report`` (reading its trace directories).

    Parameters
    ----------
    report : Report
    dpi : int
        Resolution of the PNG images.
    workers : int, optional
        Processes drawing counterexamples in parallel (default:
        :func:`default_workers`); 1 draws in this process.

    Returns
    -------
    ReportFigures
    """
    if report.kind == "trace":
        try:
            trace = reference.read_trace(report.directory)
        except reference.TraceError as exc:
            return ReportFigures((), (f"no plots: the trace cannot be read ({exc})",))
        return ReportFigures(tuple(_run_figures(trace, report, dpi)), ())
    jobs = [(str(report.directory), v, dpi) for v in report.violations if v.trace is not None]
    n = default_workers(len(jobs)) if workers is None else max(1, int(workers))
    results = _draw_parallel(jobs, n) if n > 1 and len(jobs) > 1 else None
    if results is None:
        results = [_draw_counterexample(job) for job in jobs]
    sections = tuple((sid, figs) for sid, figs, _ in results if figs)
    return ReportFigures(sections, tuple(note for _, _, note in results if note))
