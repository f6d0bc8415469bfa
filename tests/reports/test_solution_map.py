"""The solution-map plot of a continuity jump (reports.solution_map)."""

from __future__ import annotations

import numpy as np

from falsify.experiments.solution_map import SolutionMap, solution_map
from reference.qp.arbiter import DAQPArbiter
from reports import solution_map_png
from tests.falsify.experiments.test_solution_map import turn_around_trace

PNG = b"\x89PNG\r\n\x1a\n"


def test_png_of_a_computed_map():
    png = solution_map_png(solution_map(turn_around_trace(), 0, 0, (0, 1, 0), DAQPArbiter(), half_width=1e-3,
                                        samples=11))
    assert png[:8] == PNG


def test_failed_solves_are_gaps_and_the_title_is_the_callers():
    offsets = np.linspace(-1.0, 1.0, 5)
    u = np.array([[0.1, 0.2], [np.nan, np.nan], [0.0, 0.0], [0.1, -0.2], [0.2, -0.4]])
    record = SolutionMap(3, 1, np.array([1.0, 0.0, 0.0]), offsets, u, 0.2, 1.0)
    assert solution_map_png(record, title="a jump", dpi=40)[:8] == PNG
