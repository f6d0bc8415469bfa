"""Traces and the trace directory (``docs/trace-format.md``).

A trace is what one closed-loop run produced: poses at the sampling instants,
the controls held between them, the goals in force, and, where the
implementation provides them, the maintained graph, QP records and events.
The directory format is an interchange format: a trace written by any
implementation (a ROS node, a C++ port) is read and checked the same way.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import pandas as pd

from .atomic import replace_directory, write_json_atomic
from .errors import ScenarioError, TraceError
from .json_numbers import json_text
from .scenario import Scenario, scenario_from_json

__all__ = ["STATE_COLUMNS", "Trace", "trace_files", "write_files", "write_trace", "read_trace", "holds_trace",
           "update_summary"]

STATE_COLUMNS = ("step", "t", "agent", "x", "y", "theta", "v", "omega", "goal_x", "goal_y")
_TRACE_FILES = ("scenario.json", "states.csv", "summary.json")


@dataclass(frozen=True, eq=False)
class Trace:
    """One closed-loop run, K control periods of N agents.

    Attributes
    ----------
    scenario : Scenario
    t : ndarray, shape (K + 1,)
        Sampling instants t_k (s).
    poses : ndarray, shape (K + 1, N, 3)
        Pose at t_k: x, y (m), theta (rad).
    controls : ndarray, shape (K, N, 2)
        (v m/s, omega rad/s) held during [t_k, t_{k+1}).
    goals : ndarray, shape (K + 1, N, 2)
        Terminal goal of each agent in force at t_k (after goal swaps).
    edges : tuple of ndarray (E_k, 2), length K, or None
        The maintained graph after step k's auction; None if not recorded.
    qp : DataFrame or None
        One row per QP solve (``step``, ``agent``, ``status``, ...).
    events : tuple of dict, or None
        Planner, auction and goal-swap events, the JSON objects of
        ``events.jsonl`` (each with its ``step``; the built-in controllers'
        records of ``reference.events`` through their ``to_json``, read back
        by ``event_from_json``); None if not recorded.
    decisions : tuple of dict, or None
        Discrete decisions with their margins (``decisions.jsonl``: near-ties
        and the decisions behind events, ``reference.decisions``); None if
        not recorded.
    columns : mapping of str to ndarray (K + 1, N)
        Extra numeric per-agent columns of ``states.csv`` (e.g. ``leader``).
    summary : dict
        Headline figures and property verdicts (``summary.json``).
    step_times : ndarray, shape (K,), or None
        Controller wall time per step (s); in memory only.
    """

    scenario: Scenario
    t: np.ndarray
    poses: np.ndarray
    controls: np.ndarray
    goals: np.ndarray
    edges: tuple[np.ndarray, ...] | None = None
    qp: pd.DataFrame | None = None
    events: tuple[dict[str, Any], ...] | None = None
    decisions: tuple[dict[str, Any], ...] | None = None
    columns: Mapping[str, np.ndarray] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    step_times: np.ndarray | None = None

    @property
    def n_steps(self) -> int:
        """K, the number of control periods."""
        return int(self.controls.shape[0])

    @property
    def n_agents(self) -> int:
        return int(self.poses.shape[1])

    def states_frame(self) -> pd.DataFrame:
        """``states.csv`` as a DataFrame, one row per step and agent."""
        k1, n = self.poses.shape[:2]
        controls = np.full((k1, n, 2), np.nan)
        controls[: self.n_steps] = self.controls
        data = {
            "step": np.repeat(np.arange(k1), n),
            "t": np.repeat(self.t, n),
            "agent": np.tile(np.arange(n), k1),
            "x": self.poses[..., 0].ravel(),
            "y": self.poses[..., 1].ravel(),
            "theta": self.poses[..., 2].ravel(),
            "v": controls[..., 0].ravel(),
            "omega": controls[..., 1].ravel(),
            "goal_x": self.goals[..., 0].ravel(),
            "goal_y": self.goals[..., 1].ravel(),
        }
        for name, values in self.columns.items():
            flat = np.asarray(values, dtype=float).ravel()
            finite = flat[np.isfinite(flat)]
            integral = finite.size and np.array_equal(finite, np.round(finite))  # e.g. leader: 3, not 3.0
            data[name] = pd.array(np.where(np.isfinite(flat), flat, np.nan), dtype="Int64") if integral else flat
        return pd.DataFrame(data)


def holds_trace(path: str | Path) -> bool:
    """Whether ``path`` is a directory holding (part of) a trace."""
    path = Path(path)
    return path.is_dir() and any((path / name).exists() for name in _TRACE_FILES)


def trace_files(trace: Trace) -> dict[str, str]:
    """The files of ``trace``'s directory as texts, by name.

    Useful to ship a trace between processes as plain data; ``write_files``
    writes them.
    """
    files = {
        "scenario.json": trace.scenario.dumps() + "\n",
        "states.csv": trace.states_frame().to_csv(index=False),
    }
    if trace.edges is not None:
        rows = [(k, int(i), int(j)) for k, e in enumerate(trace.edges) for i, j in np.asarray(e).reshape(-1, 2)]
        files["edges.csv"] = pd.DataFrame(rows, columns=["step", "i", "j"]).to_csv(index=False)
    if trace.qp is not None:
        files["qp.csv"] = trace.qp.to_csv(index=False)
    if trace.events is not None:
        files["events.jsonl"] = "".join(json_text(event) + "\n" for event in trace.events)
    if trace.decisions is not None:
        files["decisions.jsonl"] = "".join(json_text(d) + "\n" for d in trace.decisions)
    files["summary.json"] = json_text(trace.summary, indent=2) + "\n"
    return files


def _write_file(path: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8")


def write_files(files: Mapping[str, str], out: str | Path, *, force: bool = False) -> Path:
    """Write a trace directory from ``trace_files`` texts, atomically.

    Raises
    ------
    TraceError
        When ``out`` is a file, or a non-empty directory and ``force`` is false.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise TraceError(f"{out}: exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not force:
        what = "already holds a trace" if holds_trace(out) else "is not empty"
        raise TraceError(f"{out}: {what}; pass --force to overwrite it")
    bad = [name for name in files if "/" in name or name.startswith(".")]
    if bad:
        raise TraceError(f"{out}: refusing to write file name {bad[0]!r}")
    with replace_directory(out) as tmp:
        for name, text in files.items():
            _write_file(tmp / name, text)
    return out


def write_trace(trace: Trace, out: str | Path, *, force: bool = False) -> Path:
    """Write ``trace`` as a trace directory, atomically (see ``write_files``)."""
    return write_files(trace_files(trace), out, force=force)


def update_summary(directory: str | Path, updates: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``updates`` into ``directory/summary.json`` atomically; returns the result."""
    path = Path(directory) / "summary.json"
    summary = _read_summary(path)
    summary.update(updates)
    write_json_atomic(path, summary)
    return summary


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceError(f"{path}: cannot read ({exc})") from None
    except json.JSONDecodeError as exc:
        raise TraceError(f"{path}: not JSON: {exc.msg} at line {exc.lineno}") from None


def _read_csv(path: Path) -> pd.DataFrame:
    try:
        # skipinitialspace: a header or row written as "step, t, agent" reads as "step,t,agent"
        frame = pd.read_csv(path, skipinitialspace=True)
        frame.columns = [str(c).strip() for c in frame.columns]
        return frame
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceError(f"{path}: cannot read ({exc})") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise TraceError(f"{path}: not a valid CSV file ({str(exc).strip()})") from None


def _numeric(frame: pd.DataFrame, path: Path, column: str, *, finite: bool = True) -> np.ndarray:
    values = pd.to_numeric(frame[column], errors="coerce").to_numpy(dtype=float)
    bad = np.flatnonzero(~np.isfinite(values)) if finite else np.flatnonzero(np.isnan(values) & frame[column].notna().to_numpy())
    if bad.size:
        row = int(bad[0])
        raise TraceError(f"{path}: column {column!r}, row {row + 2}: expected a finite number, got {frame[column].iloc[row]!r}")
    return values


@dataclass(frozen=True)
class _States:
    """What ``states.csv`` holds, validated (see :class:`Trace`)."""

    t: np.ndarray
    poses: np.ndarray
    controls: np.ndarray
    goals: np.ndarray
    columns: dict[str, np.ndarray]


def _read_summary(path: Path) -> dict[str, Any]:
    """``summary.json`` as a dict; empty when absent."""
    summary: dict[str, Any] = {}
    if path.exists():
        summary = _read_json(path)
        if not isinstance(summary, dict):
            raise TraceError(f"{path}: expected a JSON object")
    return summary


def _read_scenario(directory: Path) -> Scenario:
    """The trace directory's ``scenario.json``."""
    if not directory.is_dir():
        raise TraceError(f"{directory}: not a directory")
    scenario_path = directory / "scenario.json"
    if not scenario_path.exists():
        raise TraceError(f"{scenario_path}: missing (every trace directory holds its scenario)")
    try:
        return scenario_from_json(_read_json(scenario_path), str(scenario_path))
    except ScenarioError as exc:
        raise TraceError(str(exc)) from None


def _read_table(path: Path, columns: tuple[str, ...]) -> pd.DataFrame:
    """A CSV file of the trace that has each of ``columns``."""
    frame = _read_csv(path)
    missing = [c for c in columns if c not in frame.columns]
    if missing:
        raise TraceError(f"{path}: missing column(s) {', '.join(missing)}")
    return frame


def _states_frame(states_path: Path, n: int) -> pd.DataFrame:
    """``states.csv`` sorted by step and agent, each of the n agents once on every step 0, 1, 2, ..."""
    if not states_path.exists():
        raise TraceError(f"{states_path}: missing")
    frame = _read_table(states_path, STATE_COLUMNS)
    if frame.empty:
        raise TraceError(f"{states_path}: no rows")
    for column in ("step", "agent"):
        values = _numeric(frame, states_path, column)
        if np.any(values != np.round(values)):
            row = int(np.flatnonzero(values != np.round(values))[0])
            raise TraceError(f"{states_path}: column {column!r}, row {row + 2}: expected an integer")
        frame[column] = values.astype(int)
    frame = frame.sort_values(["step", "agent"], kind="stable").reset_index(drop=True)
    steps = np.unique(frame["step"].to_numpy())
    if steps[0] != 0 or np.any(np.diff(steps) != 1):
        raise TraceError(f"{states_path}: steps must run 0, 1, 2, ... without gaps (found {steps[:5].tolist()}...)")
    counts = frame.groupby("step")["agent"].apply(lambda a: tuple(a)).to_dict()
    expected = tuple(range(n))
    for k in steps:
        if counts[k] != expected:
            raise TraceError(
                f"{states_path}: step {k} lists agents {list(counts[k])[:10]}, expected each of 0..{n - 1} once "
                f"(scenario.json has {n} agents)"
            )
    return frame


def _read_states(states_path: Path, n: int) -> _States:
    """The sampling instants, poses, controls, goals and extra columns of ``states.csv``."""
    frame = _states_frame(states_path, n)
    k1 = len(np.unique(frame["step"].to_numpy()))

    def grid(column: str, finite: bool = True) -> np.ndarray:
        return _numeric(frame, states_path, column, finite=finite).reshape(k1, n)

    t = grid("t")[:, 0]
    if np.any(np.diff(t) <= 0):
        raise TraceError(f"{states_path}: column 't' must increase with the step")
    poses = np.stack((grid("x"), grid("y"), grid("theta")), axis=-1)
    goals = np.stack((grid("goal_x"), grid("goal_y")), axis=-1)
    v_all, w_all = grid("v", finite=False), grid("omega", finite=False)
    controls = np.stack((v_all, w_all), axis=-1)[: k1 - 1]
    if not np.all(np.isfinite(controls)):
        k, a = np.argwhere(~np.isfinite(controls).all(axis=-1))[0]
        raise TraceError(
            f"{states_path}: step {k}, agent {a}: v and omega must be finite on every step but the last"
        )
    extra = {}
    for column in frame.columns:
        if column in STATE_COLUMNS:
            continue
        values = pd.to_numeric(frame[column], errors="coerce")
        if values.notna().all() or values.notna().sum() == frame[column].notna().sum():
            extra[column] = values.to_numpy(dtype=float).reshape(k1, n)
    return _States(t=t, poses=poses, controls=controls, goals=goals, columns=extra)


def _read_edges(edges_path: Path, n: int, k1: int) -> tuple[np.ndarray, ...] | None:
    """The maintained graph of each step from ``edges.csv``; None when absent."""
    if not edges_path.exists():
        return None
    ef = _read_table(edges_path, ("step", "i", "j"))
    cols = {c: _numeric(ef, edges_path, c) for c in ("step", "i", "j")}
    for c, values in cols.items():
        if np.any(values != np.round(values)):
            raise TraceError(f"{edges_path}: column {c!r} must hold integers")
    s, i, j = (cols[c].astype(int) for c in ("step", "i", "j"))
    bad = np.flatnonzero((i < 0) | (i >= n) | (j < 0) | (j >= n) | (i == j))
    if bad.size:
        raise TraceError(f"{edges_path}: row {bad[0] + 2}: edge ({i[bad[0]]}, {j[bad[0]]}) is not between two distinct agents of 0..{n - 1}")
    bad = np.flatnonzero((s < 0) | (s >= max(k1 - 1, 1)))
    if bad.size:
        raise TraceError(f"{edges_path}: row {bad[0] + 2}: step {s[bad[0]]} outside 0..{k1 - 2}")
    pairs = np.column_stack((np.minimum(i, j), np.maximum(i, j)))
    return tuple(np.unique(pairs[s == k], axis=0).reshape(-1, 2) for k in range(k1 - 1))


def _read_qp(qp_path: Path) -> pd.DataFrame | None:
    """The QP records of ``qp.csv``; None when absent."""
    if not qp_path.exists():
        return None
    return _read_table(qp_path, ("step", "agent", "status"))


def read_trace(directory: str | Path) -> Trace:
    """Read and validate a trace directory written by any implementation.

    Raises
    ------
    TraceError
        Naming the file, the column and the row of the first problem.
    """
    directory = Path(directory)
    scenario = _read_scenario(directory)
    n = scenario.n_agents
    states = _read_states(directory / "states.csv", n)
    k1 = states.t.shape[0]
    edges = _read_edges(directory / "edges.csv", n, k1)
    qp = _read_qp(directory / "qp.csv")
    events = _read_jsonl(directory / "events.jsonl")
    decisions = _read_jsonl(directory / "decisions.jsonl")
    if decisions is not None:
        _check_decisions(directory / "decisions.jsonl", decisions, k1 - 1)
    summary = _read_summary(directory / "summary.json")
    return Trace(
        scenario=scenario, t=states.t, poses=states.poses, controls=states.controls, goals=states.goals,
        edges=edges, qp=qp, events=events, decisions=decisions, columns=states.columns, summary=summary,
    )


def _read_jsonl(path: Path) -> tuple[dict[str, Any], ...] | None:
    """The JSON objects of a ``.jsonl`` file, one per non-empty line; None when absent."""
    if not path.exists():
        return None
    items = []
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise TraceError(f"{path}: cannot read ({exc})") from None
    for lineno, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            item = json.loads(line)
        except json.JSONDecodeError as exc:
            raise TraceError(f"{path}: line {lineno}: not JSON ({exc.msg})") from None
        if not isinstance(item, dict):
            raise TraceError(f"{path}: line {lineno}: expected a JSON object")
        items.append(item)
    return tuple(items)


_DECISION_KEYS = ("step", "kind", "subject", "test", "chosen", "margin", "epsilon")


def _check_decisions(path: Path, items: tuple[dict[str, Any], ...], last_step: int) -> None:
    """Every decision record names its step, kind, subject, test, choice and margin."""
    from .decisions import DecisionKind

    kinds = {k.value for k in DecisionKind}
    for lineno, item in enumerate(items, 1):
        missing = [k for k in _DECISION_KEYS if k not in item]
        if missing:
            raise TraceError(f"{path}: record {lineno}: missing {', '.join(missing)}")
        step = item["step"]
        if isinstance(step, bool) or not isinstance(step, int) or not 0 <= step <= last_step:
            raise TraceError(f"{path}: record {lineno}: step {step!r} outside 0..{last_step}")
        if item["kind"] not in kinds:
            raise TraceError(f"{path}: record {lineno}: kind {item['kind']!r} is not one of {', '.join(sorted(kinds))}")
        subject = item["subject"]
        if not isinstance(subject, list) or not all(isinstance(x, int) and not isinstance(x, bool) for x in subject):
            raise TraceError(f"{path}: record {lineno}: subject must be a list of integers, got {subject!r}")
        for name in ("margin", "epsilon"):
            value = item[name]
            if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise TraceError(f"{path}: record {lineno}: {name} must be a number or null, got {value!r}")
