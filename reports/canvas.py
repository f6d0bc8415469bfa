"""The canvas of the report's figures: matplotlib's Agg canvas, PNG bytes.

Figures are built as ``matplotlib.figure.Figure`` objects on an Agg canvas,
never through pyplot, so no global backend or figure registry is touched and
nothing has to be closed.  Axes are placed in inches on a fixed layout, and
the figure of a layout is reused from one counterexample to the next
(:func:`_template`); :func:`_png` returns the image.  The style the figures
share (fonts, the colour of a violation, few ticks) is here too.
"""

from __future__ import annotations

import io

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

__all__ = ["DEFAULT_DPI"]

DEFAULT_DPI = 90
_BAD = "#d62728"
_FONT = {"font.size": 10, "axes.titlesize": 10.5, "axes.labelsize": 10, "legend.fontsize": 9, "xtick.labelsize": 9,
         "ytick.labelsize": 9}
_STEPS = (1, 2, 2.5, 5, 10)


def _png(fig: Figure, dpi: int) -> bytes:
    FigureCanvasAgg(fig)
    buffer = io.BytesIO()
    # zlib level 3: a third faster than the default 6 for ~10 % larger files
    fig.savefig(buffer, format="png", dpi=dpi, metadata={"Software": None}, pil_kwargs={"compress_level": 3})
    return buffer.getvalue()


def _new_figure(width: float, height: float, dpi: int) -> Figure:
    # Fixed layout (axes placed in inches by the callers): constrained or
    # tight layout would draw every figure twice, the dominant cost of a
    # report with many counterexamples.
    return Figure(figsize=(width, height), dpi=dpi)


def _axes(fig: Figure, left: float, bottom: float, width: float, height: float, **kwargs):
    """Axes at a rectangle given in inches from the lower left corner."""
    w, h = fig.get_size_inches()
    return fig.add_axes((left / w, bottom / h, width / w, height / h), **kwargs)


# Figures with their axes, reused from one counterexample to the next (by
# layout): creating axes and their ticks is a third of the drawing time of a
# report with many counterexamples. Not thread-safe (neither is a report).
_TEMPLATES: dict[tuple, tuple[Figure, list]] = {}


def _template(key: tuple, make) -> tuple[Figure, list]:
    """The figure and axes of layout ``key``, emptied of data artists; ``make()`` builds it the first time."""
    entry = _TEMPLATES.get(key)
    if entry is None:
        entry = _TEMPLATES[key] = make()
        return entry
    fig, axes = entry
    for legend in list(fig.legends):
        legend.remove()
    for ax in axes:
        for artist in (*ax.lines, *ax.collections, *ax.patches, *ax.texts, *ax.images):
            artist.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        for loc in ("center", "left", "right"):
            ax.set_title("", loc=loc)
    return entry


def _few_ticks(ax, x: bool = True) -> None:
    """At most about six ticks per axis (tick labels dominate the drawing time)."""
    if x:
        ax.xaxis.set_major_locator(MaxNLocator(6, steps=_STEPS))
    ax.yaxis.set_major_locator(MaxNLocator(5, steps=_STEPS))
