"""What an optimizer of the optimizer engine sees and is (the plug-in point of :mod:`.optimizers`)."""

from __future__ import annotations

from typing import Protocol

import numpy as np

__all__ = ["SearchProblem", "Optimizer"]


class SearchProblem(Protocol):
    """What an optimizer sees: the dimension, the objective and the validity of a point."""

    dim: int

    def objective(self, x: np.ndarray) -> float:  # pragma: no cover - protocol
        """The value to minimise at ``x`` in [0, 1]^dim (one simulation); raises to end the search."""
        ...

    def valid(self, x: np.ndarray) -> bool:  # pragma: no cover - protocol
        ...


class Optimizer(Protocol):
    """``run(problem, rng)``: call ``problem.objective`` until it raises."""

    name: str

    def run(self, problem: SearchProblem, rng: np.random.Generator) -> None:  # pragma: no cover - protocol
        ...
