"""The optimizers behind ``--optimizer``: they use the whole budget, they climb, they repeat per seed."""

from __future__ import annotations

import numpy as np
import pytest

from falsify.search.engines.optimizers import DEFAULT_OPTIMIZER, INITIAL_DESIGN, OPTIMIZERS, make_optimizer


class _Spent(Exception):
    pass


class _Problem:
    """A black box on [0, 1]^dim: ``f(x) = ||x - centre||``, ended after ``budget`` calls or below ``goal``."""

    def __init__(self, dim: int, budget: int, *, centre=None, goal: float = -1.0, valid=lambda x: True,
                 flat: bool = False) -> None:
        self.dim, self.budget, self.goal, self.flat = dim, budget, goal, flat
        self.centre = np.full(dim, 0.8) if centre is None else np.asarray(centre, float)
        self.valid_rule = valid
        self.points: list[np.ndarray] = []
        self.first_below: int | None = None

    def valid(self, x: np.ndarray) -> bool:
        return bool(self.valid_rule(np.asarray(x)))

    def objective(self, x: np.ndarray) -> float:
        if len(self.points) >= self.budget:
            raise _Spent
        x = np.asarray(x, float)
        assert x.shape == (self.dim,) and np.all((x >= 0.0) & (x <= 1.0)), x
        self.points.append(x.copy())
        value = 1.0 if self.flat else float(np.linalg.norm(x - self.centre))
        if value < self.goal:
            self.first_below = len(self.points)
            raise _Spent
        return value


def _run(name: str, problem: _Problem, seed: int = 0) -> _Problem:
    with pytest.raises(_Spent):
        make_optimizer(name).run(problem, np.random.default_rng(seed))
    return problem


@pytest.mark.parametrize("name", list(OPTIMIZERS))
@pytest.mark.parametrize("dim", [1, 6])
def test_every_optimizer_spends_its_whole_budget(name: str, dim: int) -> None:
    # a flat objective converges every method at once: each must restart, not return
    problem = _run(name, _Problem(dim, 400, flat=True))
    assert len(problem.points) == 400


@pytest.mark.parametrize("name", list(OPTIMIZERS))
def test_the_same_seed_proposes_the_same_points_and_another_seed_others(name: str) -> None:
    first, again, other = (_run(name, _Problem(4, 60), seed).points for seed in (3, 3, 4))
    np.testing.assert_array_equal(np.array(first), np.array(again))
    assert not np.array_equal(np.array(first), np.array(other))


def test_random_samples_only_valid_points_and_covers_the_valid_set() -> None:
    problem = _run("random", _Problem(3, 500, valid=lambda x: x[0] < 0.25))
    points = np.array(problem.points)
    assert points[:, 0].max() < 0.25
    # uniform over the valid set: each quarter of [0, 0.25) holds about a quarter of the points
    counts = np.histogram(points[:, 0], bins=4, range=(0.0, 0.25))[0]
    assert counts.min() > 80, counts


@pytest.mark.parametrize("name", [n for n in OPTIMIZERS if not n.endswith("random")])
def test_each_optimizer_climbs_faster_than_random_sampling(name: str) -> None:
    # reach within 0.15 of a point in 6 dimensions: uniform sampling needs ~1e5 draws on average
    def calls(optimizer: str, seed: int) -> int:
        problem = _run(optimizer, _Problem(6, 3000, goal=0.15), seed)
        return problem.first_below or 10**9

    median = np.median([calls(name, seed) for seed in range(5)])
    assert median < 1500, median
    assert np.median([calls("random", seed) for seed in range(5)]) == 10**9  # random does not get there


def _half(x) -> bool:
    return x[0] < 0.5


@pytest.mark.parametrize("name", ["cma", "de", "annealing"])
def test_an_optimizer_begins_with_the_points_random_sampling_draws_first(name: str) -> None:
    # only x[0] < 0.5 is valid: both reject the same invalid draws, so the designs are equal point for point
    points = _run(name, _Problem(4, 60, centre=np.full(4, 0.3), valid=_half), seed=7).points
    uniform = _run("random", _Problem(4, 60, centre=np.full(4, 0.3), valid=_half), seed=7).points
    np.testing.assert_array_equal(np.array(points[:INITIAL_DESIGN]), np.array(uniform[:INITIAL_DESIGN]))
    assert all(_half(x) for x in points[:INITIAL_DESIGN])
    assert not np.array_equal(points[INITIAL_DESIGN], uniform[INITIAL_DESIGN])  # then it climbs its own way


def test_annealing_starts_from_the_best_point_of_the_design() -> None:
    points = _run("annealing", _Problem(4, 60, centre=np.full(4, 0.3)), seed=7).points
    best = min(points[:INITIAL_DESIGN], key=lambda x: float(np.linalg.norm(np.asarray(x) - 0.3)))
    np.testing.assert_array_equal(points[INITIAL_DESIGN], best)


def test_cma_climbs_from_the_best_point_of_the_design() -> None:
    cma = _run("cma", _Problem(4, 60, centre=np.full(4, 0.3), valid=_half), seed=7).points
    # the first generation after the design is drawn around the design's best point, not the cube's centre
    distance = lambda x: float(np.linalg.norm(np.asarray(x) - 0.3))
    best = min(cma[:INITIAL_DESIGN], key=distance)
    after = np.array(cma[INITIAL_DESIGN:INITIAL_DESIGN + 6])
    assert np.linalg.norm(after.mean(axis=0) - best) < np.linalg.norm(after.mean(axis=0) - 0.5)


def test_an_unknown_optimizer_names_the_known_ones() -> None:
    with pytest.raises(KeyError, match="unknown optimizer 'newton'.*random, de, cma, annealing"):
        make_optimizer("newton")
    assert DEFAULT_OPTIMIZER in OPTIMIZERS
