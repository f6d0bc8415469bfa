"""Options of the properties: thresholds, tolerances and the continuity probe.

Every threshold the discrete definitions need (what "stopped" means for a
deadlock, how long a window is) is an option with a documented default, so a
user can pick the other reading (``docs/properties.md``).  ``None`` means
"take it from the scenario's parameters".
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Mapping

from .errors import OptionError

__all__ = ["Options", "SPEED_SOURCES", "INITIAL_GRAPHS"]

SPEED_SOURCES = ("controls", "poses", "min")
INITIAL_GRAPHS = ("proximity", "none")


@dataclass(frozen=True)
class Options:
    """Thresholds and tolerances of the properties.

    Attributes
    ----------
    between_samples : bool
        Check safety and connectivity between samples on the held-input
        arcs (default True); False checks the samples only.
    safety_slack : float
        m. Distances this much below a safety bound still count as safe:
        controllers that slide along a barrier sit on the bound to their
        solver's accuracy (about 1e-10 m with the reference), which is not a
        failure of the claim (default 1e-9; 0 judges exactly).
    distance_tolerance : float
        m. The certified between-samples extrema are computed to this
        accuracy: a HOLDS for safety means the true minimum distance over
        continuous time is at least the threshold minus this (default 1e-9).
    time_tolerance : float
        s. Resolution of the instants at which an edge crosses R_s
        (between-samples connectivity; default 1e-7).
    max_depth : int
        Maximum bisection depth of the certified searches (default 60).
    input_tolerance : float
        Relative tolerance of ``input-bounds`` (default 1e-9).
    arc_tolerance : float
        m (and rad) allowed between the end of the held-input arc and the
        next recorded pose (``dynamics.consistency``; default 1e-6).
    goal_tolerance : float or None
        m; default ``params.goal_tolerance``.
    goal_match_tolerance : float
        m; a goal in force matches an original goal within this (default 1e-9).
    speed_source : {"controls", "poses", "min"}
        Speed |p_i'| of an agent over a period: |v| of the held control
        (exact on the arc), the chord ||p_{k+1} - p_k|| / dt, or the smaller
        of the two (default "controls").
    deadlock_speed : float
        m/s; the team is "stopped" while the mean speed is below it
        (default 1e-3).
    deadlock_window : float
        s; a deadlock is a stop at least this long while some agent is away
        from its goal (default 5.0).
    approach_radius : float
        m; search robustness of ``no-deadlock`` only: within this distance of
        its goal an agent's slowing is its arrival, not a stop (default 0.5).
    search_speed_window : float
        s; search robustness of ``no-deadlock`` only: the team's speed is
        averaged over windows this long (default 0.5).
    trigger_window : float
        s. A group stalled this long must see a planner trigger
        (``planner.trigger``, default 5).
    livelock_window : float
        s; length of the livelock window (default 30.0).
    livelock_speed : float or None
        m/s; the team is "moving" when its mean speed over the window is at
        least this (default ``params.u_min``).
    livelock_progress : float
        m; minimum decrease of the mean distance to the goals over a
        livelock window (default 0.05).
    initial_maintained : {"proximity", "none"}
        The maintained graph before step 0's auction, for
        ``auction.single-removal``: the same-group proximity graph at t_0
        (default), or none (step 0's edges are not compared).
    qp_solver : callable or LocalQPSolver or None
        ``solve(problem) -> LocalSolution`` for ``continuity``; None makes
        it NOT_APPLICABLE.
    continuity_points : tuple of (step, agent)
        Where to probe; empty = a seeded sample of ``continuity_steps``
        steps (step 0 always among them) x ``continuity_agents`` agents.
    continuity_steps, continuity_agents : int
        Size of the sample (defaults 4 and 2).
    continuity_random_directions : int
        Random probe directions in (x, y, theta) besides the six signed axes
        (default 2).
    continuity_radius, continuity_resolution : float
        Probe radius and the bisection width at which a jump is judged
        (defaults 1e-3 and 1e-8, in m and rad; 1e-8 tells a jump from a
        steep slope, up to slopes of ~1e5).
    continuity_jump : float
        Smallest change of u (m/s, rad/s) that may count as a jump, above
        solver noise (default 1e-3).
    continuity_factor : float
        A jump must also exceed this multiple of the local Lipschitz
        estimate times the width (default 100).
    neighbour_velocity : {"previous", "zero"}
        A11 for the reconstructed local problems (default "zero", as the controllers).
    heading_scope : object or None
        A38 for the reconstructed local problems, handed as it is to the
        problem builder injected into ``continuity`` (default None: the scope
        the trace's ``summary.json`` records among its readings, else the
        builder's default, the default reading's ``heading_scope=radius``).
    seed : int
        Seed of the continuity sample (default 0).
    """

    between_samples: bool = True
    safety_slack: float = 1e-9
    distance_tolerance: float = 1e-9
    time_tolerance: float = 1e-7
    max_depth: int = 60
    input_tolerance: float = 1e-9
    arc_tolerance: float = 1e-6
    goal_tolerance: float | None = None
    goal_match_tolerance: float = 1e-9
    speed_source: str = "controls"
    deadlock_speed: float = 1e-3
    deadlock_window: float = 5.0
    approach_radius: float = 0.5
    search_speed_window: float = 0.5
    trigger_window: float = 5.0
    livelock_window: float = 30.0
    livelock_speed: float | None = None
    livelock_progress: float = 0.05
    initial_maintained: str = "proximity"
    qp_solver: Any = None
    continuity_points: tuple[tuple[int, int], ...] = ()
    continuity_steps: int = 4
    continuity_agents: int = 2
    continuity_random_directions: int = 2
    continuity_radius: float = 1e-3
    continuity_resolution: float = 1e-8
    continuity_jump: float = 1e-3
    continuity_factor: float = 100.0
    neighbour_velocity: str = "zero"
    heading_scope: Any = None
    seed: int = 0

    def __post_init__(self) -> None:
        positive = ("distance_tolerance", "time_tolerance", "arc_tolerance", "goal_match_tolerance",
                    "deadlock_speed", "deadlock_window", "approach_radius", "search_speed_window", "livelock_window", "continuity_radius",
                    "continuity_resolution", "continuity_jump", "continuity_factor")
        for name in positive:
            _positive(name, getattr(self, name))
        for name in ("goal_tolerance", "livelock_speed"):
            if getattr(self, name) is not None:
                _positive(name, getattr(self, name))
        _non_negative("input_tolerance", self.input_tolerance)
        _non_negative("livelock_progress", self.livelock_progress)
        for name in ("max_depth", "continuity_steps", "continuity_agents", "continuity_random_directions", "seed"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0 or (name == "max_depth" and v < 1):
                raise OptionError(f"option {name}: expected a {'positive' if name == 'max_depth' else 'non-negative'} integer, got {v!r}")
        if self.speed_source not in SPEED_SOURCES:
            raise OptionError(f"option speed_source: expected one of {', '.join(SPEED_SOURCES)}, got {self.speed_source!r}")
        if self.initial_maintained not in INITIAL_GRAPHS:
            raise OptionError(f"option initial_maintained: expected one of {', '.join(INITIAL_GRAPHS)}, got {self.initial_maintained!r}")
        if self.neighbour_velocity not in ("previous", "zero"):
            raise OptionError(f"option neighbour_velocity: expected 'previous' or 'zero', got {self.neighbour_velocity!r}")
        if self.continuity_resolution >= self.continuity_radius:
            raise OptionError("option continuity_resolution: must be smaller than continuity_radius "
                              f"({self.continuity_resolution!r} >= {self.continuity_radius!r})")
        if not isinstance(self.between_samples, bool):
            raise OptionError(f"option between_samples: expected true or false, got {self.between_samples!r}")
        try:
            points = tuple((int(k), int(a)) for k, a in self.continuity_points)
        except (TypeError, ValueError):
            raise OptionError(f"option continuity_points: expected (step, agent) pairs, got {self.continuity_points!r}") from None
        object.__setattr__(self, "continuity_points", points)
        if self.qp_solver is not None and not (callable(self.qp_solver) or callable(getattr(self.qp_solver, "solve", None))):
            raise OptionError(f"option qp_solver: expected solve(problem) or an object with .solve, got {type(self.qp_solver).__name__}")

    def replace(self, **changes: Any) -> "Options":
        """A validated copy with ``changes`` applied."""
        unknown = sorted(set(changes) - set(field_names()))
        if unknown:
            raise OptionError(f"unknown option {unknown[0]!r} (known: {', '.join(field_names())})")
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any] | "Options" | None) -> "Options":
        """Options from a mapping of names to values (or an Options, or None)."""
        if values is None:
            return cls()
        if isinstance(values, Options):
            return values
        if not isinstance(values, Mapping):
            raise OptionError(f"options: expected a mapping or Options, got {type(values).__name__}")
        return cls().replace(**dict(values))

    @classmethod
    def parse(cls, assignments: list[str] | tuple[str, ...]) -> "Options":
        """Options from ``NAME=VALUE`` strings (the ``--option`` of ``falsify check``).

        Values are converted to the option's type; ``qp_solver`` and
        ``continuity_points`` cannot be set this way.
        """
        types = {f.name: f.type for f in dataclasses.fields(cls)}
        values: dict[str, Any] = {}
        for item in assignments:
            name, sep, text = item.partition("=")
            name = name.strip().replace("-", "_")
            if not sep:
                raise OptionError(f"option {item!r}: expected NAME=VALUE")
            if name not in types:
                raise OptionError(f"unknown option {name!r} (known: {', '.join(field_names())})")
            if name in ("qp_solver", "continuity_points"):
                raise OptionError(f"option {name}: cannot be set on the command line")
            values[name] = _convert(name, str(types[name]), text.strip())
        return cls.from_mapping(values)


def field_names() -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(Options))


def _convert(name: str, type_name: str, text: str) -> Any:
    if "bool" in type_name:
        lowered = text.lower()
        if lowered in ("1", "true", "yes", "on"):
            return True
        if lowered in ("0", "false", "no", "off"):
            return False
        raise OptionError(f"option {name}: expected true or false, got {text!r}")
    if "None" in type_name and text.lower() in ("none", "default", ""):
        return None
    if "int" in type_name and "float" not in type_name:
        try:
            return int(text)
        except ValueError:
            raise OptionError(f"option {name}: expected an integer, got {text!r}") from None
    if "float" in type_name:
        try:
            return float(text)
        except ValueError:
            raise OptionError(f"option {name}: expected a number, got {text!r}") from None
    return text


def _positive(name: str, v: Any) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise OptionError(f"option {name}: expected a positive finite number, got {v!r}")


def _non_negative(name: str, v: Any) -> None:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
        raise OptionError(f"option {name}: expected a non-negative finite number, got {v!r}")


