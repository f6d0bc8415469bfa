"""Trace directory round trip, refusal to overwrite, atomic writes, and
validation of traces written by other implementations."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

import reference
from reference import TraceError


def _trace(steps: int = 30) -> reference.Trace:
    s = reference.builtin_scenario("apartment")
    return reference.simulate(s, reference.make_controller("nominal", s), steps=steps, controller_name="nominal")


def test_round_trip_is_exact(tmp_path) -> None:
    trace = _trace()
    reference.write_trace(trace, tmp_path / "t")
    again = reference.read_trace(tmp_path / "t")
    np.testing.assert_array_equal(again.poses, trace.poses)
    np.testing.assert_array_equal(again.controls, trace.controls)
    np.testing.assert_array_equal(again.goals, trace.goals)
    np.testing.assert_array_equal(again.t, trace.t)
    assert again.summary == trace.summary
    assert again.scenario.to_json() == trace.scenario.to_json()


def test_states_csv_has_the_contract_columns_and_pandas_reads_it(tmp_path) -> None:
    trace = _trace(5)
    reference.write_trace(trace, tmp_path / "t")
    frame = pd.read_csv(tmp_path / "t" / "states.csv")
    assert list(frame.columns[:10]) == list(reference.STATE_COLUMNS)
    assert len(frame) == (trace.n_steps + 1) * trace.n_agents
    last = frame[frame.step == trace.n_steps]
    assert last[["v", "omega"]].isna().all().all()
    assert frame[frame.step < trace.n_steps][["v", "omega"]].notna().all().all()


def test_each_pose_follows_from_the_previous_under_the_recorded_control() -> None:
    trace = _trace(40)
    for k in range(trace.n_steps):
        nxt = reference.integrate(trace.poses[k], trace.controls[k], trace.scenario.params.dt)
        np.testing.assert_allclose(nxt, trace.poses[k + 1], atol=1e-12)


def test_existing_trace_is_not_overwritten_without_force(tmp_path) -> None:
    trace = _trace(5)
    reference.write_trace(trace, tmp_path / "t")
    before = (tmp_path / "t" / "states.csv").read_bytes()
    with pytest.raises(TraceError, match="already holds a trace; pass --force"):
        reference.write_trace(_trace(8), tmp_path / "t")
    assert (tmp_path / "t" / "states.csv").read_bytes() == before
    reference.write_trace(_trace(8), tmp_path / "t", force=True)
    assert reference.read_trace(tmp_path / "t").n_steps == 8


def test_a_failed_write_leaves_the_old_directory_intact(tmp_path, monkeypatch) -> None:
    trace = _trace(5)
    reference.write_trace(trace, tmp_path / "t")
    before = sorted(p.name for p in (tmp_path / "t").iterdir())

    written = []

    def fail_on_third(path, text):
        written.append(path.name)
        if len(written) == 3:
            raise OSError("disk full")
        path.write_text(text)

    monkeypatch.setattr(reference.trace, "_write_file", fail_on_third)
    with pytest.raises(OSError):
        reference.write_trace(_trace(8), tmp_path / "t", force=True)
    assert sorted(p.name for p in (tmp_path / "t").iterdir()) == before
    assert reference.read_trace(tmp_path / "t").n_steps == 5
    assert [p.name for p in tmp_path.iterdir()] == ["t"]


def _write(tmp_path, states: str, scenario: reference.Scenario | None = None):
    d = tmp_path / "foreign"
    d.mkdir()
    s = scenario or reference.scenario_from_json({
        "schema": "scenario/1", "name": "two",
        "agents": [{"start": [0, 0, 0], "goal": [1, 0]}, {"start": [0, 0.5, 0], "goal": [1, 0.5]}],
    })
    (d / "scenario.json").write_text(s.dumps())
    (d / "states.csv").write_text(states)
    return d


GOOD = """step,t,agent,x,y,theta,v,omega,goal_x,goal_y
0,0.0,0,0,0,0,0.1,0,1,0
0,0.0,1,0,0.5,0,0.1,0,1,0.5
1,0.1,0,0.01,0,0,,,1,0
1,0.1,1,0.01,0.5,0,,,1,0.5
"""


def test_hand_written_trace_is_read(tmp_path) -> None:
    trace = reference.read_trace(_write(tmp_path, GOOD))
    assert trace.n_steps == 1 and trace.n_agents == 2
    np.testing.assert_allclose(trace.poses[1, :, 0], [0.01, 0.01])
    assert trace.edges is None and trace.qp is None and trace.events is None


@pytest.mark.parametrize("text,message", [
    (GOOD.replace("goal_y", "gy"), "missing column(s) goal_y"),
    (GOOD.replace("0,0.0,1,0,0.5", "0,0.0,1,0,nan"), "column 'y', row 3: expected a finite number"),
    (GOOD.replace("1,0.1,1,", "1,0.1,0,"), "step 1 lists agents [0, 0], expected each of 0..1 once"),
    (GOOD.replace("0.1,0,1,0\n0,0.0,1", ",0,1,0\n0,0.0,1"), "step 0, agent 0: v and omega must be finite"),
    (GOOD.replace("1,0.1,0,", "2,0.1,0,").replace("1,0.1,1,", "2,0.1,1,"), "steps must run 0, 1, 2"),
    ("step,t\n", "missing column(s)"),
    (GOOD.replace("0,0.0,1,0,0.5", "0,0.0,x,0,0.5"), "column 'agent', row 3"),
])
def test_bad_foreign_traces_are_refused_with_a_clear_message(tmp_path, text, message) -> None:
    with pytest.raises(TraceError) as info:
        reference.read_trace(_write(tmp_path, text))
    assert message in str(info.value)


def test_missing_scenario(tmp_path) -> None:
    (tmp_path / "d").mkdir()
    with pytest.raises(TraceError, match="scenario.json: missing"):
        reference.read_trace(tmp_path / "d")


def test_edges_round_trip(tmp_path) -> None:
    trace = _trace(3)
    edges = (np.array([[0, 1], [1, 2]]), np.array([[0, 1]]), np.empty((0, 2), int))
    with_edges = reference.Trace(**{**trace.__dict__, "edges": edges})
    reference.write_trace(with_edges, tmp_path / "t")
    again = reference.read_trace(tmp_path / "t")
    assert [e.tolist() for e in again.edges] == [e.tolist() for e in edges]
