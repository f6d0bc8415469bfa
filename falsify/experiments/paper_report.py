"""Write the ``falsify paper`` comparison: JSON, CSV and the Markdown of :mod:`reports.paper_text`.

Files in the output directory: ``paper.md`` (the table, the outcome
definitions and the caps), ``paper.json`` (configuration, environment and
one record per run, :data:`falsify.experiments.paper.RESULT_COLUMNS`), ``paper.csv``
(the same records, one row each).
"""

from __future__ import annotations

import csv
import os
import platform
from pathlib import Path
from typing import Any, Sequence

import casadi

import reference
from reference import schemas
from reference.json_numbers import json_text
from reports.paper_text import paper_markdown

from .paper import RESULT_COLUMNS, PaperConfig, RunResult

__all__ = ["write_report", "environment"]


def environment() -> dict[str, Any]:
    """Tool versions and core count recorded with the results (no paths)."""
    return {
        "suite": reference.__version__,
        "python": platform.python_version(),
        "casadi": casadi.__version__,
        "machine": platform.machine(),
        "processor": platform.processor() or None,
        "cpu_count": os.cpu_count(),
    }


def write_report(results: Sequence[RunResult], config: PaperConfig, out: Path, *, wall_time: float) -> dict[str, Path]:
    """Write ``paper.md``, ``paper.json`` and ``paper.csv`` into ``out``.

    Parameters
    ----------
    results : sequence of RunResult
    config : PaperConfig
    out : Path
        Created if missing.
    wall_time : float
        Wall time of the whole command (s).

    Returns
    -------
    dict of str to Path
        ``{"markdown": ..., "json": ..., "csv": ...}``.
    """
    out.mkdir(parents=True, exist_ok=True)
    records = [r.to_json() for r in results]
    paths = {"markdown": out / "paper.md", "json": out / "paper.json", "csv": out / "paper.csv"}
    with open(paths["csv"], "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, fieldnames=list(RESULT_COLUMNS))
        writer.writeheader()
        for rec in records:
            writer.writerow({k: "" if v is None else v for k, v in rec.items()})
    document = {
        "schema": schemas.PAPER_RESULTS,
        "config": config.name,
        "deadlock_window": config.deadlock_window,
        "readings": {"set": config.reading_set, "overrides": dict(config.reading_overrides)},
        "wall_time_s": round(wall_time, 3),
        "environment": environment(),
        "runs": records,
    }
    paths["json"].write_text(json_text(document, indent=2) + "\n", encoding="utf-8")
    paths["markdown"].write_text(paper_markdown(results, config, wall_time=wall_time), encoding="utf-8")
    return paths
