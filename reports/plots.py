"""The plots of a report, drawn with matplotlib's Agg canvas into PNG bytes.

* :func:`trajectory_png` (``reports.trajectory_plot``) -- the paths in the
  plane with the obstacles (and their d_m margin), the goals in force, the
  communication graph and the agents' footprints (discs of radius d_m) at
  the violation instant, the violating agents marked.
* :func:`timeseries_png` (``reports.timeseries_plot``) -- against time: the
  smallest inter-agent distance with 2 d_m, the smallest obstacle distance
  with d_m (Problem 1.1), lambda2 of each group's graph with the bound 0
  (Problem 1.2) and each group's mean speed with u_min (Algorithm 1), the
  violation instants marked.

:class:`Mark` (``reports.marks``) is a violation to mark; the canvas, the
PNG encoding and the figures reused between counterexamples are in
``reports.canvas``.
"""

from __future__ import annotations

from .canvas import DEFAULT_DPI
from .marks import Mark
from .timeseries_plot import timeseries_png
from .trajectory_plot import trajectory_png

__all__ = ["Mark", "DEFAULT_DPI", "trajectory_png", "timeseries_png"]
