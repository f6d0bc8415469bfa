"""A search over the readings of the paper (``falsify readings``).

The grid is the product of the alternatives of the varied readings (a numeric
reading contributes its grid values; one that requires another reading's
value only where that holds), on top of a base set with fixed readings.
Every combination runs the hierarchical controller on each scenario of the
sweep, and the CBF-QP baseline under the same low-level readings -- the ones
that concern it (``reference.reading_apply.applies``) -- so that combinations
differing in planner readings share their CBF-QP runs.  Each run goes through
``falsify.experiments.paper.run_one``: it stops at completion or deadlock and is
classified by ``falsify.experiments.outcomes``.

A sweep directory holds::

    sweep.json                 the configuration of the last invocation
    runs/<key>.json            one file per run, written atomically
    combinations/<key>.json    one file per finished combination (its runs)
    readings.md, readings.json, readings.png   the table, written at the end

A scenario of the sweep is a built-in (``narrow``) or a family's seeded
example (``disc-ahead@3``: what ``falsify scenarios --show disc-ahead --seed 3``
prints), so the readings can be scored on generated situations such as the
paper's Fig. 2 too.

A run's key hashes everything that decides it (controller, scenario, resolved
readings, caps, deadlock window, solver), so a rerun -- with the same or a
larger grid -- skips every run already on disk and loses nothing when killed.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

import reference
from reference import schemas
from reference.atomic import write_json_atomic
from reference.reading_apply import applies, select
from reference.readings import READING_SETS, ReadingError, reading

from ..errors import FalsifyError
from ..pool import run_pool
from ..search.family_catalog import FAMILY_NAMES

__all__ = ["sweep_scenario", "family_of", "SweepConfig", "Run", "Combination", "quick_config", "full_config", "grid",
           "plan", "run_job", "run_sweep", "load_run", "sample", "restrict", "DEFAULT_VARY", "QUICK_VARY",
           "CONTROLLERS"]

DEFAULT_VARY = ("heading_scope", "probe", "temp_goal_set", "follower_target", "mode_end")
"""The readings the full grid varies by default (3 x 4 x 2 x 3 x 3 = 216 combinations)."""
QUICK_VARY = ("heading_scope", "probe", "follower_target")
_QUICK_VALUES = {"heading_scope": ("all", "radius"), "probe": ("step", "turned"), "follower_target": ("leader", "standoff")}
CONTROLLERS = ("hierarchical", "cbfqp")


def family_of(name: str) -> tuple[str, int] | None:
    """``(family, seed)`` of a drawn scenario name ``FAMILY@SEED``; None for any other name."""
    family, at, seed_text = name.partition("@")
    if not at or family not in FAMILY_NAMES or not seed_text.isdigit():
        return None
    return family, int(seed_text)


def sweep_scenario(name: str) -> reference.Scenario:
    """The scenario a sweep runs under ``name`` (module docstring)."""
    drawn = family_of(name)
    if drawn is None:
        return reference.builtin_scenario(name)
    from ..search.shard import family_example        # hypothesis loads in the worker, not with the CLI

    return family_example(*drawn)


@dataclass(frozen=True)
class SweepConfig:
    """What a sweep runs.

    Attributes
    ----------
    scenarios : tuple of str
        Built-in scenarios or family examples ``FAMILY@SEED`` (default: the
        paper's three).
    vary : tuple of str
        Readings whose alternatives form the grid.
    values : mapping of str to tuple
        Restricts a varied reading to these values (default: all of them).
    base_set : str
        Named set under the grid (``reference.readings.READING_SETS``).
    fixed : mapping
        Single readings fixed for every combination.
    steps : int or None
        Step cap of every run (None: the scenario's ``max_steps``).
    wall : float or None
        Wall-time cap of every run (s).
    deadlock_window : int
        Steps of mean speed below u_min that stop a run as deadlocked.
    solver : str
        Local-QP solver of every run.  Default ``exact``: the compiled
        kernel at the exact arbiter's KKT tolerances, so that a claim judged
        within the 1 nm safety slack (``falsify.experiments.outcomes.SAFETY_SLACK``) does
        not depend on a solver's acceptance tolerance (at the OSQP build's
        former primal tolerance of 1e-8, agents sliding along each other sank
        4.9 nm into their barrier on the crossing).
    name : str
        ``"quick"``, ``"full"`` or ``"custom"``.
    """

    scenarios: tuple[str, ...] = reference.PAPER_SCENARIOS
    vary: tuple[str, ...] = DEFAULT_VARY
    values: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)
    base_set: str = "default"
    fixed: Mapping[str, Any] = field(default_factory=dict)
    steps: int | None = None
    wall: float | None = None
    deadlock_window: int = 100
    solver: str = "exact"
    name: str = "full"

    def __post_init__(self) -> None:
        if self.solver not in reference.solver_names():
            raise FalsifyError(f"--solver: unknown solver {self.solver!r} (known: {', '.join(reference.solver_names())})")
        if self.base_set not in READING_SETS:
            raise FalsifyError(f"unknown reading set {self.base_set!r} (known: {', '.join(READING_SETS)})")
        unknown = [s for s in self.scenarios if s not in reference.builtin_names() and family_of(s) is None]
        if unknown or not self.scenarios:
            raise FalsifyError(f"--scenarios: unknown scenario {unknown[0] if unknown else ''!r} "
                               f"(known: {', '.join(reference.builtin_names())}, or FAMILY@SEED with a family of "
                               f"{', '.join(FAMILY_NAMES)})")
        try:
            for name in (*self.vary, *self.fixed, *self.values):
                reading(name)
            for name, values in self.values.items():
                for v in values:
                    reading(name).parse(v)
            for name, v in self.fixed.items():
                reading(name).parse(v)
        except ReadingError as exc:
            raise FalsifyError(str(exc)) from None
        clash = sorted(set(self.vary) & set(self.fixed))
        if clash:
            raise FalsifyError(f"reading {clash[0]!r} is both varied and fixed")

    def to_json(self) -> dict[str, Any]:
        return {"scenarios": list(self.scenarios), "vary": list(self.vary),
                "values": {k: list(v) for k, v in self.values.items()}, "base_set": self.base_set,
                "fixed": dict(self.fixed), "steps": self.steps, "wall": self.wall,
                "deadlock_window": self.deadlock_window, "solver": self.solver, "name": self.name}


def quick_config() -> SweepConfig:
    """``--quick``: 2 x 2 x 2 = 8 combinations, runs capped at 300 steps (30 s
    simulated) and 90 s of wall time, deadlock window 50 steps."""
    return SweepConfig(vary=QUICK_VARY, values=_QUICK_VALUES, steps=300, wall=90.0, deadlock_window=50, name="quick")


def full_config() -> SweepConfig:
    """The full grid (:data:`DEFAULT_VARY`) at full horizon, no wall cap."""
    return SweepConfig()


def _values(config: SweepConfig, name: str) -> tuple[Any, ...]:
    r = reading(name)
    chosen = config.values.get(name)
    return tuple(r.parse(v) for v in chosen) if chosen else r.values


def grid(config: SweepConfig) -> list[dict[str, Any]]:
    """Every combination of the varied readings (name -> value), in grid order;
    a reading that requires another's value appears only where that holds."""
    independent = [n for n in config.vary if reading(n).requires is None or reading(n).requires[0] not in config.vary]
    dependent = [n for n in config.vary if n not in independent]
    out: list[dict[str, Any]] = []
    for values in itertools.product(*(_values(config, n) for n in independent)):
        combo = dict(zip(independent, values))
        active = [n for n in dependent if combo.get(reading(n).requires[0]) == reading(n).requires[1]]
        for extra in itertools.product(*(_values(config, n) for n in active)):
            out.append({**combo, **dict(zip(active, extra))})
    return out


def _key(data: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Run:
    """One controller on one scenario under resolved readings."""

    controller: str
    scenario: str
    readings: Mapping[str, Any]
    steps: int | None
    wall: float | None
    deadlock_window: int
    solver: str

    def to_json(self) -> dict[str, Any]:
        return {"controller": self.controller, "scenario": self.scenario, "readings": dict(self.readings),
                "steps": self.steps, "wall": self.wall, "deadlock_window": self.deadlock_window, "solver": self.solver}

    @property
    def key(self) -> str:
        return _key(self.to_json())


@dataclass(frozen=True)
class Combination:
    """A point of the grid: its varied values and its runs per (scenario, controller)."""

    varied: Mapping[str, Any]
    runs: Mapping[tuple[str, str], Run]

    @property
    def key(self) -> str:
        return _key({f"{s}/{c}": r.key for (s, c), r in sorted(self.runs.items())})


def plan(config: SweepConfig) -> list[Combination]:
    """The combinations of ``config`` with their runs.

    Raises
    ------
    FalsifyError
        When a combination is not a valid selection (e.g. a fixed reading that
        requires a value the grid does not give it).
    """
    out = []
    for varied in grid(config):
        runs = {}
        for kind in CONTROLLERS:
            chosen = {k: v for k, v in {**config.fixed, **varied}.items() if applies(reading(k), kind)}
            try:
                resolved = select(config.base_set, chosen, kind)
            except ReadingError as exc:
                raise FalsifyError(f"combination {varied}: {exc}") from None
            for s in config.scenarios:
                runs[(s, kind)] = Run(kind, s, resolved, config.steps, config.wall, config.deadlock_window,
                                      config.solver)
        out.append(Combination(varied, runs))
    return out


def run_job(run_json: Mapping[str, Any]) -> dict[str, Any]:
    """Execute one run (a process-pool task): the ``falsify.experiments.paper`` result record."""
    from .paper import Budget, Method, run_one  # the simulation stack loads in the worker, not with the CLI

    run = Run(**{**run_json, "readings": dict(run_json["readings"])})
    scenario = sweep_scenario(run.scenario)
    method = Method(run.controller, run.controller, run.controller, run.solver)
    result = run_one(scenario, method, Budget(run.steps, run.wall), window=run.deadlock_window, readings=run.readings)
    return {"schema": schemas.READING_RUN, "key": run.key, "run": run.to_json(), "result": result.to_json()}


def _path(out: Path, folder: str, key: str) -> Path:
    return out / folder / f"{key}.json"


def load_run(out: Path, key: str) -> dict[str, Any] | None:
    """A finished run's record, None when absent (a damaged file is absent too: it is run again)."""
    path = _path(out, "runs", key)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("key") == key and "result" in data else None


def run_sweep(config: SweepConfig, out: str | Path, *, workers: int = 1, combinations: Sequence[Combination] | None = None,
              on_run: Callable[[dict[str, Any], int, int], None] | None = None) -> list[Combination]:
    """Run (or resume) ``config`` into ``out``; returns the combinations run.

    Parameters
    ----------
    combinations : sequence of Combination, optional
        A subset of ``plan(config)`` (e.g. a sample); default all of it.
    workers : int
        Local worker processes (1 runs in this process).
    on_run : callable(record, done, total), optional
        Called after each run is written.
    """
    out = Path(out)
    for folder in ("runs", "combinations"):
        (out / folder).mkdir(parents=True, exist_ok=True)
    write_json_atomic(out / "sweep.json", config.to_json())
    combos = list(plan(config) if combinations is None else combinations)
    runs: dict[str, Run] = {}
    for combo in combos:            # in grid order, so that combinations finish one after another
        for run in combo.runs.values():
            runs.setdefault(run.key, run)
    finished = {key for key in runs if load_run(out, key) is not None}
    pending = [r for key, r in runs.items() if key not in finished]
    containing: dict[str, list[Combination]] = {}
    for combo in combos:
        for run in combo.runs.values():
            containing.setdefault(run.key, []).append(combo)

    def finish(record: dict[str, Any]) -> None:
        write_json_atomic(_path(out, "runs", record["key"]), record)
        finished.add(record["key"])
        _write_finished(out, containing.get(record["key"], ()), finished)
        if on_run is not None:
            on_run(record, len(finished), len(runs))

    _write_finished(out, combos, finished)
    if workers <= 1:
        for run in pending:
            finish(run_job(run.to_json()))
    else:
        run_pool(run_job, [r.to_json() for r in pending], workers, finish)
    return combos


def _write_finished(out: Path, combos: Sequence[Combination], finished: set[str]) -> None:
    """The file of every combination in ``combos`` whose runs are all ``finished`` (once)."""
    for combo in combos:
        path = _path(out, "combinations", combo.key)
        if path.exists() or any(r.key not in finished for r in combo.runs.values()):
            continue
        records = {f"{s}/{c}": load_run(out, r.key) for (s, c), r in combo.runs.items()}
        write_json_atomic(path, {"schema": schemas.READING_COMBINATION, "key": combo.key, "varied": dict(combo.varied),
                                 "runs": {k: v["result"] for k, v in records.items() if v is not None}})


def sample(combos: Sequence[Combination], n: int, seed: int) -> list[Combination]:
    """``n`` combinations drawn without replacement (``numpy.random.Generator``), in grid order."""
    if n >= len(combos):
        return list(combos)
    picked = np.sort(np.random.default_rng(seed).choice(len(combos), size=n, replace=False))
    return [combos[int(k)] for k in picked]


def restrict(config: SweepConfig, **changes: Any) -> SweepConfig:
    """``config`` with ``changes``, named ``custom`` when anything changed."""
    changes = {k: v for k, v in changes.items() if v is not None}
    return replace(config, **changes, name=config.name + " (custom)") if changes else config
