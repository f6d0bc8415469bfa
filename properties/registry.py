"""The properties by stable id, and :func:`check_trace`.

Ids are stable (they are keys of ``summary.json`` and of reports); a
selector is an id, a family (``safety`` selects ``safety.agents`` and
``safety.obstacles``) or ``all``.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from importlib import import_module
from typing import Any, Callable, Iterable, Iterator, Mapping, Protocol, runtime_checkable

from .continuity import Continuity
from .errors import PropertyError, UnknownPropertyError
from .options import Options
from .verdict import Verdict

__all__ = ["Property", "FunctionProperty", "PROPERTIES", "property_ids", "get_property", "select", "check_trace",
           "register_property", "temporarily_registered"]


class _LazyModule:
    """A check module of this package, imported on the first check: listing and
    selecting ids must not import SciPy, shapely, pandas and networkx."""

    def __init__(self, name: str) -> None:
        self._name = name

    def __getattr__(self, function: str) -> Callable[[Any, Options], Verdict]:
        def check(trace: Any, options: Options) -> Verdict:
            return getattr(import_module(f".{self._name}", __package__), function)(trace, options)

        check.__name__ = check.__qualname__ = function
        return check


auction, connectivity, feasibility, goals, inputs, motion, planner, safety = map(_LazyModule, (
    "auction", "connectivity", "feasibility", "goals", "inputs", "motion", "planner", "safety"))


@runtime_checkable
class Property(Protocol):
    """A property: ``check(trace, options) -> Verdict``, with a stable ``id``."""

    id: str
    title: str
    source: str
    units: str

    def check(self, trace: Any, options: Options | None = None) -> Verdict:  # pragma: no cover - protocol
        ...


@dataclass(frozen=True)
class FunctionProperty:
    """A property that is a pure function of the trace and the options."""

    id: str
    title: str
    source: str
    units: str
    function: Callable[[Any, Options], Verdict]

    def check(self, trace: Any, options: Options | None = None) -> Verdict:
        return self.function(trace, Options.from_mapping(options))

    def __call__(self, trace: Any, options: Options | None = None) -> Verdict:
        return self.check(trace, options)


def _p(pid: str, title: str, source: str, units: str, fn: Callable[[Any, Options], Verdict]) -> FunctionProperty:
    return FunctionProperty(pid, title, source, units, fn)


PROPERTIES: dict[str, Property] = {
    p.id: p
    for p in (
        _p("safety.agents", "agents keep 2 d_m apart, at and between samples", "Problem 1.1", "m",
           safety.check_agent_safety),
        _p("safety.obstacles", "agents keep d_m from obstacles, at and between samples", "Problem 1.1", "m",
           safety.check_obstacle_safety),
        _p("connectivity.proximity", "each group's proximity graph stays connected (lambda2 > 0)", "Problem 1.2", "1",
           connectivity.check_proximity_connectivity),
        _p("connectivity.maintained", "each group's maintained graph stays connected after every auction",
           "Problem 1.2, Sec. III-C", "1", connectivity.check_maintained_connectivity),
        _p("connectivity.edge-range", "every maintained edge stays within R_s", "Sec. II, (3f)", "m",
           connectivity.check_edge_range),
        _p("feasibility", "every local QP solved to optimality", "Theorem 1", "count", feasibility.check_feasibility),
        _p("no-deadlock", "no stop of the team away from the goals", "Appendix I", "m/s", motion.check_no_deadlock),
        _p("no-livelock", "no motion without progress toward the goals", "Appendix I (companion)", "m",
           motion.check_no_livelock),
        _p("goal-reaching", "every agent ends at its current goal", "Problem 1.3", "m", goals.check_goal_reaching),
        _p("input-bounds", "controls within |v| <= v_max, |omega| <= omega_max", "(3j)", "1", inputs.check_input_bounds),
        _p("dynamics.consistency", "each pose is the end of the previous held-input arc", "A1", "m",
           inputs.check_dynamics),
        _p("goals.permutation", "the goals in force are a permutation of the original goals", "Sec. III-A", "count",
           goals.check_goal_permutation),
        _p("goals.swap-events", "every goal change is announced by a goal.swap event", "Sec. III-A", "count",
           goals.check_swap_events),
        _p("planner.tree", "leader-follower assignments are trees rooted at the leader", "Algorithm 1, (2)", "count",
           planner.check_planner_tree),
        _p("planner.trigger", "Algorithm 1 triggers whenever a group stalls away from its goals", "Algorithm 1",
           "count", planner.check_planner_trigger),
        _p("auction.single-removal", "one edge per auction, from the winner's safe set; none outside auctions",
           "Sec. III-C", "count", auction.check_single_removal),
        _p("auction.safe-sets", "recorded safe sets match the definition", "Sec. III-C, ref. [8]", "count",
           auction.check_safe_sets),
        Continuity(),
    )
}


def register_property(prop: Property, *, replace: bool = False) -> None:
    """Add a property under its id (a plug-in's own, or a replacement with ``replace``)."""
    if not isinstance(getattr(prop, "id", None), str) or not callable(getattr(prop, "check", None)):
        raise PropertyError(f"not a property: {prop!r} (needs an id and check(trace, options))")
    if prop.id in PROPERTIES and not replace:
        raise PropertyError(f"property {prop.id!r} is already registered")
    PROPERTIES[prop.id] = prop


@contextlib.contextmanager
def temporarily_registered(*props: Property, replace: bool = False) -> Iterator[tuple[str, ...]]:
    """Register ``props`` for the ``with`` block only (their ids are yielded); the registry is
    restored afterwards, whatever else the block registered and even when it raises.

    With ``replace``, a property of the same id (a built-in one too) is
    replaced meanwhile; without, such a property is refused (PropertyError).
    """
    saved = dict(PROPERTIES)
    try:
        for prop in props:
            register_property(prop, replace=replace)
        yield tuple(p.id for p in props)
    finally:
        PROPERTIES.clear()
        PROPERTIES.update(saved)


def property_ids() -> tuple[str, ...]:
    """The registered ids, in evaluation order."""
    return tuple(PROPERTIES)


def get_property(pid: str) -> Property:
    """The property with id ``pid``."""
    try:
        return PROPERTIES[pid]
    except KeyError:
        raise UnknownPropertyError(f"unknown property {pid!r} (known: {', '.join(PROPERTIES)})") from None


def select(selectors: Iterable[str] | str | None) -> tuple[str, ...]:
    """Ids selected by ids, families (``safety``) or ``all``; comma-separated strings allowed.

    Raises
    ------
    UnknownPropertyError
        For a selector that matches nothing.
    """
    if selectors is None:
        return property_ids()
    if isinstance(selectors, str):
        selectors = [selectors]
    out: list[str] = []
    for item in selectors:
        for sel in str(item).split(","):
            sel = sel.strip()
            if not sel:
                continue
            if sel == "all":
                matched = list(PROPERTIES)
            elif sel in PROPERTIES:
                matched = [sel]
            else:
                family = sel[:-2] if sel.endswith(".*") else sel
                matched = [p for p in PROPERTIES if p.startswith(family + ".")]
            if not matched:
                raise UnknownPropertyError(f"unknown property {sel!r} (known: {', '.join(PROPERTIES)}; "
                                           f"families: {', '.join(sorted({p.split('.')[0] for p in PROPERTIES if '.' in p}))})")
            out.extend(m for m in matched if m not in out)
    if not out:
        raise UnknownPropertyError("no property selected")
    return tuple(out)


def check_trace(trace: Any, ids: Iterable[str] | str | None = None,
                options: Options | Mapping[str, Any] | None = None) -> tuple[Verdict, ...]:
    """Evaluate properties on a trace.

    Parameters
    ----------
    trace : reference.Trace
        With its scenario.
    ids : iterable of str, str or None
        Selectors (:func:`select`); None evaluates every registered property.
    options : Options or mapping, optional

    Returns
    -------
    tuple of Verdict
        In the order of the selection.
    """
    opts = Options.from_mapping(options)
    return tuple(get_property(pid).check(trace, opts) for pid in select(ids))
