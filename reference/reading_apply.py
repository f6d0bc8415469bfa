"""How a selection of readings (``reference.readings``) becomes a run.

A run reads the ``default`` set (:data:`reference.readings.DEFAULT`) where
nothing is selected, and the selected values elsewhere.  The two are applied
with different force:

* a **selected** reading sets its controller options (an explicit controller
  option that says otherwise is an error), its scenario gains (None removes
  the gain) and its scenario parameters;
* a **default** reading sets its controller options where the controller's
  explicit options do not, and its gains only where the scenario sets none
  and the value differs from the built-in one -- so that a scenario's own
  gains and parameters, and a run without any selection, stay as they were.

Only readings that concern the controller apply (:class:`Level`): QP readings
to ``hierarchical`` and ``cbfqp``, planner readings to ``hierarchical``,
problem readings (u_min, goal_tolerance) to every controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from .readings import (DEFAULT, READING_SETS, READINGS, Level, Reading, ReadingError, Relative, format_value,
                       reading)
from .scenario import Scenario

__all__ = ["Prepared", "applies", "select", "resolve", "prepare", "selection_label"]

_QP_CONTROLLERS = ("hierarchical", "cbfqp")


def applies(r: Reading, kind: str) -> bool:
    """Whether reading ``r`` concerns the controller ``kind`` (a built-in name or a plug-in)."""
    if r.level is Level.PROBLEM:
        return True
    if r.level is Level.QP:
        return kind in _QP_CONTROLLERS
    return kind == "hierarchical"


def _holds(r: Reading, values: Mapping[str, Any]) -> bool:
    return r.requires is None or values.get(r.requires[0]) == r.requires[1]


def resolve(selection: Mapping[str, Any], kind: str) -> dict[str, Any]:
    """``selection`` checked and completed: values parsed, every reading that
    requires a selected value added from the default set.

    Raises
    ------
    ReadingError
        An unknown reading or value, a reading that does not concern ``kind``,
        or one whose required reading has another value.
    """
    values = {name: reading(name).parse(value) for name, value in selection.items()}
    for name in values:
        r = reading(name)
        if not applies(r, kind):
            raise ReadingError(f"reading {name!r} ({r.level.value}) does not concern controller {kind!r} "
                               f"(readings it takes: {', '.join(x.name for x in READINGS if applies(x, kind))})")
    context = {**DEFAULT, **values}
    for r in READINGS:
        if r.requires is None:
            continue
        if r.name in values and not _holds(r, context):
            raise ReadingError(f"reading {r.name!r} applies only with {r.requires[0]}={r.requires[1]} "
                               f"(in force: {r.requires[0]}={context.get(r.requires[0])})")
        if r.name not in values and r.requires[0] in values and _holds(r, values) and applies(r, kind):
            values[r.name] = DEFAULT[r.name]
    return {r.name: values[r.name] for r in READINGS if r.name in values}


def select(set_name: str | None, overrides: Mapping[str, Any], kind: str) -> dict[str, Any]:
    """A named set (restricted to what concerns ``kind``) with ``overrides`` on top, resolved."""
    base: dict[str, Any] = {}
    if set_name is not None:
        if set_name not in READING_SETS:
            raise ReadingError(f"unknown reading set {set_name!r} (known: {', '.join(READING_SETS)})")
        base = {k: v for k, v in READING_SETS[set_name].items() if applies(reading(k), kind)}
    for name in overrides:
        reading(name)
    merged = {**base, **overrides}
    kept = {k: v for k, v in merged.items() if k in overrides or _holds(reading(k), merged)}
    return resolve(kept, kind)


@dataclass(frozen=True)
class Prepared:
    """A scenario and controller options under a selection of readings.

    Attributes
    ----------
    scenario : Scenario
        With the readings' gains and parameters.
    options : dict
        Controller options (the explicit ones and the readings').
    readings : dict
        Every reading in force for the controller and its value (``"custom"``
        where the options or the scenario match none of its alternatives).
    """

    scenario: Scenario
    options: dict[str, Any]
    readings: dict[str, Any]


def _in_force(kind: str, selected: Mapping[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for r in READINGS:
        if not applies(r, kind):
            continue
        if r.name in selected:
            out[r.name] = selected[r.name]
        elif r.name in DEFAULT and _holds(r, out):
            out[r.name] = DEFAULT[r.name]
    return out


def _builtin_gain(params: Any, key: str) -> float:
    from .qp.problem import QPParams  # the QP stack loads when a gain is read, not with the CLI

    bare = params.replace(gains={k: v for k, v in params.gains.items() if k != key})
    return float(getattr(QPParams.from_params(bare), key))


def prepare(scenario: Scenario, kind: str, selected: Mapping[str, Any], options: Mapping[str, Any]) -> Prepared:
    """Apply the readings ``selected`` (resolved, see :func:`resolve`) and the
    default set to ``scenario`` and the controller ``options`` (module docstring)."""
    options = dict(options)
    gains = dict(scenario.params.gains)
    changes: dict[str, float] = {}
    for name, value in _in_force(kind, selected).items():
        alt = reading(name).alternative(value)
        hard = name in selected
        for key, v in alt.options.items():
            if hard and key in options and options[key] != v:
                raise ReadingError(f"reading {name}={format_value(value)} sets option {key}={v!r}, "
                                   f"but the controller options say {options[key]!r}")
            if hard or key not in options:
                options[key] = v
        for key, v in alt.gains.items():
            if hard:
                gains.pop(key, None)
                if v is not None:
                    gains[key] = v.value(scenario.params) if isinstance(v, Relative) else float(v)
            elif v is not None and key not in gains:
                number = v.value(scenario.params) if isinstance(v, Relative) else float(v)
                if number != _builtin_gain(scenario.params, key):
                    gains[key] = number
        if hard:
            changes.update({key: float(v) for key, v in alt.params.items()})
    params = scenario.params.replace(gains=gains, **changes)
    prepared = scenario if params == scenario.params else scenario.replace(params=params)
    return Prepared(prepared, options, _describe(prepared, kind, options, selected))


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(float(a), float(b), rel_tol=1e-12, abs_tol=1e-15)
    return a == b


def _describe(scenario: Scenario, kind: str, options: Mapping[str, Any], selected: Mapping[str, Any]) -> dict[str, Any]:
    """The value of every reading in force, read back from the options and the scenario."""
    params = scenario.params
    out: dict[str, Any] = {}
    for r in READINGS:
        if not applies(r, kind) or not _holds(r, out):
            continue
        if r.name in selected:
            out[r.name] = selected[r.name]
            continue
        if r.numeric is not None:
            n = r.numeric
            if n.target == "params":
                out[r.name] = float(getattr(params, n.key))
            elif n.target == "gains":
                out[r.name] = float(params.gains.get(n.key, _builtin_gain(params, n.key)))
            elif n.key in options:
                out[r.name] = float(options[n.key])
            continue
        out[r.name] = next((a.value for a in r.alternatives if _matches(a, scenario, options)), "custom")
    return out


def _matches(alt: Any, scenario: Scenario, options: Mapping[str, Any]) -> bool:
    params = scenario.params
    if any(key not in options or not _same(options[key], v) for key, v in alt.options.items()):
        return False
    for key, v in alt.gains.items():
        have = params.gains.get(key)
        want = v.value(params) if isinstance(v, Relative) else v
        if not ((have is None and want is None) or (have is not None and want is not None and _same(have, want))):
            return False
    return all(_same(getattr(params, key), v) for key, v in alt.params.items())


def selection_label(selected: Mapping[str, Any], kind: str) -> str:
    """``literal`` or ``default`` when ``selected`` is that set (for ``kind``),
    ``default + name=value, ...`` when it is a set with a few readings
    changed, else ``name=value, ...``; empty when nothing is selected."""
    if not selected:
        return ""

    def text(values: Mapping[str, Any]) -> str:
        return ", ".join(f"{k}={format_value(v, reading(k).numeric.units if reading(k).numeric else '')}"
                         for k, v in values.items())

    best = None
    for name in READING_SETS:
        base = select(name, {}, kind)
        if not set(base) - set(selected) <= {k for k in base if reading(k).requires}:
            continue    # a reading of the set is not selected at all
        changed = {k: v for k, v in selected.items() if base.get(k) != v}
        if best is None or len(changed) < len(best[1]):
            best = (name, changed)
    if best is None or len(best[1]) > len(selected) // 2:
        return text(selected)
    return best[0] + (f" + {text(best[1])}" if best[1] else "")
