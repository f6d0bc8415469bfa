"""The closest pair at the samples is found among the agents of one sample, however the positions are
spread: along a diagonal (x = y for every agent) or along one axis (no spread in y)."""

from __future__ import annotations

import math

import numpy as np

import reference
from properties import Options, Semantics, Status, check_agent_safety

from .builders import scenario, trace

SAMPLES_ONLY = Options(between_samples=False, safety_slack=0.0)
EXACT = Options(safety_slack=0.0)


def resting(starts, n_steps: int = 2) -> reference.Trace:
    goals = [(x + 40.0 + 3.0 * k, y + 40.0) for k, (x, y, _) in enumerate(starts)]
    s = scenario(starts, goals=goals, groups=range(len(starts)), dt=1.0)
    return trace(s, np.zeros((n_steps, len(starts), 2)))


def test_agents_on_the_diagonal_are_paired_with_each_other_not_with_themselves_later():
    # (12, 12), (15, 15), (19, 19): the closest pair is (0, 1), 3 sqrt 2 m apart; an agent is 1 s "away"
    # from itself at the next sample, which is no pair
    tr = resting([(12.0, 12.0, 0.0), (15.0, 15.0, 0.0), (19.0, 19.0, 0.0)])
    for opts in (EXACT, SAMPLES_ONLY):
        v = check_agent_safety(tr, opts)
        assert v.status is Status.HOLDS
        assert math.isclose(v.margin, 3.0 * math.sqrt(2.0) - 0.2, abs_tol=1e-12)
        w = v.worst
        assert (w.step, w.t, w.agents, w.semantics) == (0, 0.0, (0, 1), Semantics.SAMPLE)


def test_agents_on_a_horizontal_line_are_paired_with_each_other_not_with_themselves_later():
    # (10, 5), (14, 5), (19, 5): x spreads over 9 m, y not at all; the closest pair is (0, 1), 4 m apart
    tr = resting([(10.0, 5.0, 0.0), (14.0, 5.0, 0.0), (19.0, 5.0, 0.0)], n_steps=3)
    for opts in (EXACT, SAMPLES_ONLY):
        v = check_agent_safety(tr, opts)
        assert v.status is Status.HOLDS and v.margin == 4.0 - 0.2
        w = v.worst
        assert (w.step, w.t, w.agents, w.value) == (0, 0.0, (0, 1), 4.0)
