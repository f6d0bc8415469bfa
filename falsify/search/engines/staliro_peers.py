"""psy-taliro (the Python S-TaLiRo, 3.x) as peer optimizers, when it is installed.

psy-taliro is an optional dependency: nothing else needs it.  Its optimizers
drive the very black box the others do -- the unit cube of perturbations,
repaired before simulation, the same budget in simulations, the same
search robustness as the cost -- through its public API: a cost function
(``staliro.costfunc``) over the static inputs ``x0 .. x{dim-1}`` in [0, 1],
an optimizer, ``staliro.TestOptions`` and ``staliro.staliro``.  Each of its
runs ends when our objective raises (budget spent or violation found); a run
that ends its own iterations first is followed by another with a new seed,
as the other optimizers restart.

``staliro-random``
    psy-taliro's ``UniformRandom`` (uniform over the cube: invalid points are
    repaired, not rejected as ``random`` does);
``staliro-annealing``
    psy-taliro's ``DualAnnealing`` (SciPy's dual annealing without local
    search, the optimizer of psy-taliro's own benchmarks).
"""

from __future__ import annotations

import importlib.util
from typing import TYPE_CHECKING, Callable

import numpy as np

if TYPE_CHECKING:
    from .optimizer_protocol import SearchProblem

__all__ = ["PEERS", "available", "PsyTaliroOptimizer"]

_ITERATIONS = 10_000
"""Iterations asked of one psy-taliro run: more than any budget, so that our objective ends it."""


def available() -> bool:
    """Whether psy-taliro can be imported (found without importing it)."""
    return importlib.util.find_spec("staliro") is not None


class PsyTaliroOptimizer:
    """One of psy-taliro's optimizers behind the :class:`~falsify.search.engines.optimizer_protocol.Optimizer` protocol."""

    def __init__(self, kind: str) -> None:
        if kind not in ("random", "annealing"):
            raise ValueError(f"psy-taliro optimizer: expected 'random' or 'annealing', got {kind!r}")
        self.kind = kind
        self.name = f"staliro-{kind}"

    def _optimizer(self):
        from staliro.optimizers import DualAnnealing, UniformRandom

        return UniformRandom() if self.kind == "random" else DualAnnealing()

    def run(self, problem: SearchProblem, rng: np.random.Generator) -> None:
        import staliro

        names = [f"x{i}" for i in range(problem.dim)]

        @staliro.costfunc
        def cost(inputs) -> float:
            x = np.clip(np.array([inputs.static[n] for n in names], float), 0.0, 1.0)
            return float(problem.objective(x))

        while True:
            options = staliro.TestOptions(runs=1, iterations=_ITERATIONS, seed=int(rng.integers(2**31 - 1)),
                                          static_inputs={n: (0.0, 1.0) for n in names})
            staliro.staliro(cost, self._optimizer(), options)


PEERS: dict[str, Callable[[], PsyTaliroOptimizer]] = {
    "staliro-random": lambda: PsyTaliroOptimizer("random"),
    "staliro-annealing": lambda: PsyTaliroOptimizer("annealing"),
}
"""The peer optimizers, registered with the others only when psy-taliro is installed (``available()``)."""
