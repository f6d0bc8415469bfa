"""The outcome grid of a readings sweep (``falsify readings``), drawn on the
Agg canvas of :mod:`reports.canvas` into PNG bytes (no pyplot state).

Rendering only: :func:`sweep_grid_png` draws the rows of a sweep
(``falsify.experiments.reading_report.Row``) as they were scored.
"""

from __future__ import annotations

from typing import Any, Sequence

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from .canvas import _png
from .text import reading_text

__all__ = ["OUTCOME_COLORS", "SWEEP_CONTROLLERS", "outcome_grid_png", "sweep_grid_png"]

OUTCOME_COLORS = {
    "completed": "#2ca02c", "deadlocked": "#ff7f0e", "capped": "#bcbd22", "timed out": "#8c564b",
    "collided": "#d62728", "disconnected": "#9467bd", "error": "#000000", "unavailable": "#7f7f7f",
    "missing": "#ffffff",
}


def outcome_grid_png(rows: Sequence[str], columns: Sequence[str], cells: Sequence[Sequence[str]], *, title: str,
                     dpi: int = 90) -> bytes:
    """A grid of coloured cells, one row per combination and one column per
    (scenario, controller), coloured by outcome (:data:`OUTCOME_COLORS`).

    Parameters
    ----------
    rows : sequence of str, length R
    columns : sequence of str, length C
    cells : R sequences of C outcome strings (``falsify.experiments.outcomes.Outcome`` values or ``"missing"``)
    title : str
    """
    names = list(OUTCOME_COLORS)
    known = [[c if c in OUTCOME_COLORS else "error" for c in row] for row in cells]
    index = [[names.index(c) for c in row] for row in known] or [[names.index("missing")] * len(columns)]
    label = max((len(r) for r in rows), default=4)
    width, height = 3.4 + 0.9 * len(columns) + 0.065 * label, 1.6 + 0.22 * max(len(rows), 1)
    left, right = (0.25 + 0.065 * label) / width, 1 - 1.5 / width      # room for the labels and the legend
    bottom, top = 0.25 / height, 1 - 1.3 / height
    fig = Figure(figsize=(width, height), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((left, bottom, right - left, top - bottom))
    ax.imshow(index, cmap=ListedColormap([OUTCOME_COLORS[n] for n in names]), vmin=-0.5, vmax=len(names) - 0.5,
              aspect="auto", interpolation="nearest")
    ax.set_xticks(range(len(columns)), labels=columns, fontsize=8)
    ax.set_yticks(range(len(rows)), labels=rows, fontsize=7)
    ax.set_xticks([x - 0.5 for x in range(1, len(columns))], minor=True)
    ax.set_yticks([y - 0.5 for y in range(1, len(rows))], minor=True)
    ax.grid(which="minor", color="white", linewidth=0.8)
    ax.tick_params(which="minor", length=0)
    ax.xaxis.tick_top()
    ax.set_title(title, fontsize=9, pad=22)
    present = sorted({c for row in known for c in row}, key=names.index)
    ax.legend(handles=[Patch(facecolor=OUTCOME_COLORS[n], edgecolor="0.5", label=n) for n in present],
              loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    return _png(fig, dpi)


SWEEP_CONTROLLERS = ("hierarchical", "cbfqp")
"""The two runs of a sweep on each scenario: the hierarchical controller (H) and the CBF-QP baseline (C)."""


def sweep_grid_png(table: Sequence[Any], config: Any, *, dpi: int = 90) -> bytes:
    """The outcome grid of a readings sweep: one row per combination, one column per (scenario, controller).

    Parameters
    ----------
    table : sequence of falsify.experiments.reading_report.Row
        Each row's ``index``, ``varied`` readings (the row label) and
        ``outcomes`` per (scenario, controller); a missing run is ``"missing"``.
    config : falsify.experiments.reading_sweep.SweepConfig
        Its ``scenarios`` (the columns, each with H and C), ``name`` and
        ``vary`` (the title).
    dpi : int, optional

    Returns
    -------
    bytes
        The PNG image (:func:`outcome_grid_png`).
    """
    labels = [f"{row.index}: " + (" / ".join(reading_text(n, v) for n, v in row.varied.items()) or "base set")
              for row in table]
    columns = [f"{s}\n{k[0].upper()}" for s in config.scenarios for k in SWEEP_CONTROLLERS]
    cells = [[row.outcomes.get((s, k), "missing") for s in config.scenarios for k in SWEEP_CONTROLLERS]
             for row in table]
    return outcome_grid_png(labels, columns, cells, title=f"Outcome per reading ({config.name}): "
                                                          f"{' / '.join(config.vary)}", dpi=dpi)
