"""Black-box optimizers behind one interface, for the optimizer engine.

Each optimizer minimises ``problem.objective(x)`` over the unit cube
``[0, 1]^dim`` and never returns on its own: when its method has converged
(or its library says it should stop) it restarts, so that it uses the whole
budget.  The search ends when ``objective`` raises (the budget is spent or
a violation was found).  ``problem.valid(x)`` says whether a point is a
valid scenario; the objective repairs invalid points before it simulates,
so an optimizer may propose anything in the cube; uniform random sampling
rejects invalid points instead, so that its samples stay uniform over the
valid set.

Optimizers:

``random``
    uniform random sampling (the baseline every result is compared to);
``de``
    differential evolution (rand/1/bin, F = 0.7, CR = 0.9, a population of
    ``max(5, min(dim + 1, 10))``), its first population the best points of
    the uniform initial design, restarted from a fresh population (the best
    point kept) when the population's values or points have converged;
``cma``
    CMA-ES of the ``cma`` package (N. Hansen's ``cma.CMAEvolutionStrategy``,
    ask/tell with box bounds, sigma0 = 0.3), started from the best point of
    the uniform initial design and restarted from a random mean whenever its
    own termination criteria fire;
``annealing``
    dual annealing of SciPy (``scipy.optimize.dual_annealing``, with its
    L-BFGS-B local search on finite differences, as psy-taliro runs it:
    every difference is a simulation and counts), started from the best
    point of the uniform initial design and restarted from a random point
    when it ends its iterations;
``staliro-random``, ``staliro-annealing``
    psy-taliro's optimizers (:mod:`.staliro_peers`), registered only when
    psy-taliro is installed.

The *uniform initial design* is the first ``INITIAL_DESIGN`` points (at
least a population, for ``de``) that ``random`` draws with the same
generator: every optimizer sees random's first points before it climbs.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from . import staliro_peers
from .optimizer_protocol import Optimizer, SearchProblem

__all__ = ["SearchProblem", "Optimizer", "OPTIMIZERS", "DEFAULT_OPTIMIZER", "make_optimizer",
           "UniformRandom", "DifferentialEvolution", "CMAES", "DualAnnealing"]

_REJECTION_TRIES = 1000
"""Uniform draws before random sampling falls back on a repaired point (a nearly void valid set)."""

INITIAL_DESIGN = 10
"""Points of the uniform initial design (module docstring) the optimizers evaluate before they climb.

Started at the base scenario (the centre of the cube), CMA-ES's first generations
stay near a point that does not violate, where uniform sampling reaches the
corners at once; in the falsification benchmark that made it slower than
random on the problems random solves in a few simulations
(docs/search-bench.md)."""


def _uniform_valid(problem: SearchProblem, rng: np.random.Generator) -> np.ndarray:
    """A uniform point of the cube that is valid (else, after ``_REJECTION_TRIES`` draws, the last one)."""
    for _ in range(_REJECTION_TRIES):
        x = rng.uniform(size=problem.dim)
        if problem.valid(x):
            break
    return x


def _uniform_design(problem: SearchProblem, rng: np.random.Generator, size: int) -> tuple[np.ndarray, np.ndarray]:
    """``size`` valid uniform points (the very points ``random`` draws first with the same generator)
    and their values, best first.

    Returns
    -------
    points : ndarray, shape (size, dim)
    values : ndarray, shape (size,)
    """
    points = np.array([_uniform_valid(problem, rng) for _ in range(size)])
    values = np.array([problem.objective(x) for x in points])
    order = np.argsort(values, kind="stable")
    return points[order], values[order]


class UniformRandom:
    """Uniform samples of the valid part of the cube (rejection before simulation)."""

    name = "random"

    def run(self, problem: SearchProblem, rng: np.random.Generator) -> None:
        while True:
            problem.objective(_uniform_valid(problem, rng))


class DifferentialEvolution:
    """rand/1/bin differential evolution with restarts on convergence."""

    name = "de"

    def __init__(self, weight: float = 0.7, crossover: float = 0.9, value_tol: float = 1e-9,
                 point_tol: float = 1e-3) -> None:
        self.weight, self.crossover = weight, crossover
        self.value_tol, self.point_tol = value_tol, point_tol

    def _converged(self, pop: np.ndarray, values: np.ndarray) -> bool:
        spread = float(np.ptp(values)) if np.all(np.isfinite(values)) else np.inf
        return spread <= self.value_tol * (1.0 + float(np.abs(values).min())) or float(np.ptp(pop, axis=0).max()) <= self.point_tol

    def run(self, problem: SearchProblem, rng: np.random.Generator) -> None:
        dim = problem.dim
        size = max(5, min(dim + 1, 10))
        best: tuple[float, np.ndarray] | None = None
        design, design_values = _uniform_design(problem, rng, max(size, INITIAL_DESIGN))
        pop, values = design[:size].copy(), design_values[:size].copy()
        while True:
            if best is not None:
                pop = rng.uniform(size=(size, dim))
                pop[0] = best[1]  # a restart keeps the best point (already evaluated: answered from the cache)
                values = np.array([problem.objective(x) for x in pop])
            while not self._converged(pop, values):
                for i in range(size):
                    a, b, c = pop[rng.choice([k for k in range(size) if k != i], 3, replace=False)]
                    mutant = np.clip(a + self.weight * (b - c), 0.0, 1.0)
                    cross = rng.uniform(size=dim) < self.crossover
                    cross[rng.integers(dim)] = True
                    trial = np.where(cross, mutant, pop[i])
                    value = problem.objective(trial)
                    if value <= values[i]:
                        pop[i], values[i] = trial, value
            k = int(np.argmin(values))
            if best is None or values[k] < best[0]:
                best = (float(values[k]), pop[k].copy())


class CMAES:
    """CMA-ES (the ``cma`` package) from the best of a uniform design, with restarts."""

    name = "cma"

    def __init__(self, sigma0: float = 0.3, design: int = INITIAL_DESIGN) -> None:
        self.sigma0, self.design = sigma0, design

    def run(self, problem: SearchProblem, rng: np.random.Generator) -> None:
        import cma

        dim = problem.dim
        x0 = _uniform_design(problem, rng, self.design)[0][0]
        while True:
            # cma seeds numpy's global generator from its 'seed' option: drawn from ours, so runs repeat
            options = {"bounds": [0.0, 1.0], "seed": int(rng.integers(1, 2**31 - 1)), "verbose": -9,
                       "verb_log": 0, "verb_disp": 0}
            if dim == 1:
                x0 = np.append(x0, 0.5)  # cma needs two coordinates; the second is ignored
            es = cma.CMAEvolutionStrategy(x0, self.sigma0, options)
            while not es.stop():
                points = es.ask()
                es.tell(points, [problem.objective(np.asarray(p)[:dim]) for p in points])
            x0 = rng.uniform(size=dim)


class DualAnnealing:
    """SciPy's dual annealing (with its local search) with restarts."""

    name = "annealing"

    def run(self, problem: SearchProblem, rng: np.random.Generator) -> None:
        from scipy.optimize import dual_annealing

        dim = problem.dim
        x0 = _uniform_design(problem, rng, INITIAL_DESIGN)[0][0]
        while True:
            dual_annealing(lambda x: problem.objective(np.clip(x, 0.0, 1.0)), [(0.0, 1.0)] * dim, x0=x0,
                           seed=np.random.default_rng(int(rng.integers(2**32))))
            x0 = rng.uniform(size=dim)


OPTIMIZERS: dict[str, Callable[[], Optimizer]] = {
    "random": UniformRandom,
    "de": DifferentialEvolution,
    "cma": CMAES,
    "annealing": DualAnnealing,
    **(staliro_peers.PEERS if staliro_peers.available() else {}),
}
DEFAULT_OPTIMIZER = "cma"


def make_optimizer(name: str) -> Optimizer:
    """The optimizer registered under ``name``.

    Raises
    ------
    KeyError
        With the known names, for an unknown one.
    """
    try:
        return OPTIMIZERS[name]()
    except KeyError:
        raise KeyError(f"unknown optimizer {name!r} (known: {', '.join(OPTIMIZERS)})") from None
