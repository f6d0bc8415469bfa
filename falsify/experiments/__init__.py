"""Experiments on the reference: the paper's evaluation (``falsify paper``),
the sweep over its readings (``falsify readings``), the timings of the QP
solvers (``falsify bench``), the falsification benchmark of the search
engines (``falsify search-bench``) and the solution map of a ``continuity``
jump.  Each produces records and JSON; ``reports`` renders them.
"""

from ..lazy import lazy_names as _lazy_names

# Imported on first use (falsify.lazy): a command line that only parses its options
# does not pay for SciPy and the QP stack.
_LAZY = {
    "PaperConfig": "paper", "run_paper": "paper", "Outcome": "outcomes",
    "SweepConfig": "reading_sweep", "run_sweep": "reading_sweep",
    "BenchResult": "bench", "Throughput": "throughput", "run_throughput": "throughput", "grid_scenario": "grid",
    "EngineSummary": "search_bench", "SolutionMap": "solution_map",
}

__all__ = sorted(_LAZY)

__getattr__ = _lazy_names(__name__, _LAZY)
