"""psy-taliro's optimizers as peers: registered exactly when psy-taliro is installed, driving our black box."""

from __future__ import annotations

import numpy as np
import pytest

from falsify.search.engines import staliro_peers
from falsify.search.engines.optimizers import OPTIMIZERS, make_optimizer

from .test_optimizers import _Problem, _run


def test_the_peers_are_registered_exactly_when_psy_taliro_is_installed() -> None:
    assert all((name in OPTIMIZERS) == staliro_peers.available() for name in staliro_peers.PEERS)


def test_an_unknown_kind_is_refused() -> None:
    with pytest.raises(ValueError, match="expected 'random' or 'annealing', got 'cma'"):
        staliro_peers.PsyTaliroOptimizer("cma")


@pytest.mark.parametrize("name", list(staliro_peers.PEERS))
def test_a_peer_proposes_points_of_the_cube_per_seed_and_repeats(name: str) -> None:
    pytest.importorskip("staliro")
    first, again = (np.array(_run(name, _Problem(3, 40), 5).points) for _ in range(2))
    assert first.shape == (40, 3) and first.min() >= 0.0 and first.max() <= 1.0
    np.testing.assert_array_equal(first, again)
    # psy-taliro's uniform sampler spreads over the cube; its annealing starts there too
    assert np.ptp(first, axis=0).min() > 0.3


def test_psy_taliro_annealing_climbs() -> None:
    pytest.importorskip("staliro")
    problem = _run("staliro-annealing", _Problem(2, 400, goal=0.05))
    assert problem.first_below is not None and problem.first_below < 400
    assert isinstance(make_optimizer("staliro-annealing"), staliro_peers.PsyTaliroOptimizer)
