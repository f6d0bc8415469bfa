"""reference.metrics against the properties package's own computations (the independent oracle).

The sample-time minimum distances and lambda2 of the proximity graph are
computed twice, by ``reference.metrics`` (summary, series, outcomes) and by
``properties`` (signals, safety, graphs); on generated traces they agree to
1e-9, and so do the clearances ``2 d_m`` and ``d_m``.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import properties
import reference
from properties.graphs import lambda2 as oracle_lambda2
from properties.graphs import proximity_edges as oracle_edges
from properties.signals import trace_signals
from reference import metrics

TOL = 1e-9
_AT_SAMPLES = properties.Options(between_samples=False)
_OBSTACLES = (reference.Circle((0.0, 4.0), 0.5), reference.Box((3.0, -1.0), (4.0, 1.0)),
              reference.Polygon(((-4.0, -1.0), (-3.0, -1.5), (-2.5, 0.5))))


@st.composite
def traces(draw: st.DrawFn) -> reference.Trace:
    """A short trace of 1-7 agents in 1-2 groups: valid starts, then drawn positions (some inside obstacles)."""
    n = draw(st.integers(1, 7))
    k = draw(st.integers(0, 5))
    radius = draw(st.sampled_from((1.6, 1.7, 2.5)))
    groups = [draw(st.integers(0, 1)) if i >= 2 else i % 2 for i in range(n)] if draw(st.booleans()) else [0] * n
    starts = [(0.25 * i - 1.5, -3.0, 0.0) for i in range(n)]
    agents = tuple(reference.Agent(s, (0.25 * i - 1.5, 3.0), g) for i, (s, g) in enumerate(zip(starts, groups)))
    obstacles = tuple(o for o, keep in zip(_OBSTACLES, draw(st.lists(st.booleans(), min_size=3, max_size=3))) if keep)
    scenario = reference.Scenario("metrics", reference.Params(sensing_radius=radius), agents, obstacles)
    coords = st.floats(-4.5, 4.5, allow_nan=False)
    later = np.array(draw(st.lists(st.lists(st.tuples(coords, coords), min_size=n, max_size=n), min_size=k, max_size=k)),
                     dtype=float).reshape(k, n, 2)
    positions = np.concatenate((scenario.starts[None, :, :2], later))
    if k and n >= 2 and draw(st.booleans()):  # two agents exactly R_s apart: the rule's boundary
        positions[-1, 1] = positions[-1, 0] + np.array([radius, 0.0])
    poses = np.concatenate((positions, np.zeros((k + 1, n, 1))), axis=-1)
    return reference.Trace(scenario=scenario, t=np.arange(k + 1) * scenario.params.dt, poses=poses,
                           controls=np.zeros((k, n, 2)), goals=np.broadcast_to(scenario.goals, (k + 1, n, 2)).copy(),
                           edges=None, qp=None, events=None, columns={})


def _agree(trace: reference.Trace) -> None:
    s, poses = trace.scenario, trace.poses
    signals = trace_signals(trace, ["dmin", "omin"])
    np.testing.assert_allclose(metrics.sample_agent_distances(poses), signals["dmin"], atol=TOL, rtol=0)
    np.testing.assert_allclose(metrics.sample_obstacle_distances(s, poses), signals["omin"], atol=TOL, rtol=0)
    agents = properties.check_agent_safety(trace, _AT_SAMPLES)
    if trace.n_agents >= 2:
        assert metrics.min_agent_distance(poses) == pytest.approx(agents.worst.value, abs=TOL)
        assert agents.details["threshold_m"] + _AT_SAMPLES.safety_slack == pytest.approx(s.params.agent_clearance, abs=TOL)
    else:
        assert metrics.min_agent_distance(poses) == np.inf and not agents.applicable
    obstacles = properties.check_obstacle_safety(trace, _AT_SAMPLES)
    if s.obstacles:
        assert metrics.min_obstacle_distance(s, poses) == pytest.approx(obstacles.worst.value, abs=TOL)
        assert obstacles.details["threshold_m"] + _AT_SAMPLES.safety_slack == pytest.approx(s.params.obstacle_clearance,
                                                                                            abs=TOL)
    ours = metrics.proximity_lambda2(s, poses)
    radius = s.params.sensing_radius
    for col, g in enumerate(s.group_ids):
        members = s.group_members(g)
        if len(members) < 2:
            assert np.all(ours[:, col] == np.inf)
            continue
        theirs = [oracle_lambda2(len(members), oracle_edges(frame[members, :2], radius)) for frame in poses]
        np.testing.assert_allclose(ours[:, col], theirs, atol=TOL, rtol=0)


@settings(max_examples=60)
@given(traces())
def test_metrics_agree_with_the_properties_on_generated_traces(trace: reference.Trace) -> None:
    _agree(trace)


@pytest.mark.parametrize("name, controller, steps", [("crossing", "cbfqp", 25), ("apartment", "nominal", 15)])
def test_metrics_agree_with_the_properties_on_simulations(name: str, controller: str, steps: int) -> None:
    scenario = reference.builtin_scenario(name)
    solver = "osqp" if controller == "cbfqp" else None
    trace = reference.simulate(scenario, reference.make_controller(controller, scenario, solver=solver), steps=steps,
                               controller_name=controller, solver=solver)
    _agree(trace)
    assert trace.summary["min_agent_distance"] == metrics.min_agent_distance(trace.poses)


def test_clearances_are_problem_1_1s() -> None:
    p = reference.Params(safety_distance=0.125)
    assert (p.agent_clearance, p.obstacle_clearance) == (0.25, 0.125)


def test_mean_speed_trailing_count_and_at_goal() -> None:
    controls = np.array([[[0.2, 1.0], [-0.4, 0.0]], [[0.0, 0.5], [0.01, 0.0]], [[0.0, 0.0], [0.0, 0.0]]])
    np.testing.assert_allclose(metrics.mean_speed(controls), [0.3, 0.005, 0.0])
    assert metrics.mean_speed(controls[0]) == pytest.approx(0.3)
    assert metrics.trailing_count(metrics.mean_speed(controls) < 0.02) == 2
    assert metrics.trailing_count(np.ones(4, bool)) == 4 and metrics.trailing_count(np.zeros(0, bool)) == 0
    poses = np.array([[0.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    assert metrics.at_goal(poses, np.array([[0.0, 0.05], [2.0, 1.0]]), 0.05).tolist() == [True, False]
