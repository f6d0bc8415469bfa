"""The options of the hierarchical controller (``reference.hierarchical``), A19-A29.

Every choice the paper leaves open is a named option with the reading it
selects: the planner's (``PlannerParams``), the auction's
(``AuctionParams``), the goal swaps' (``SwapParams``) and the controller's
own (the enums below, the join, the probes, the fallback, the heading
scope).  :meth:`HierarchicalOptions.build` takes them as one flat set of
keywords (``OPTION_NAMES``), from a scenario's gains or a caller, and
names the option and the value it rejects.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any

from .auction import AuctionParams, BidRatio
from .errors import ControllerError
from .goal_swap import SwapParams
from .maintained_graph import JoinRule
from .params import Params
from .planner_params import FollowTarget, LeaderPool, LeaderSpeed, PlannerParams, TieRule, TriggerSpeed
from .planner_rules import FollowPoint, GoalSet, ModeEnd
from .probes import ProbeRule
from .qp.apply import FALLBACKS, Fallback
from .qp.build import NEIGHBOUR_VELOCITIES, NeighbourVelocity
from .qp.heading_scope import HeadingScope, HeadingScopeRule

__all__ = ["AuctionSchedule", "ProbeHeading", "TempGoalFilter", "OPTION_NAMES", "HierarchicalOptions"]


class AuctionSchedule(enum.Enum):
    """When a group runs the auction (A24)."""

    PERIODIC = "periodic"      #: every ``auction_every`` steps
    ON_TRIGGER = "on_trigger"  #: at the steps the group's planner triggers
    BOTH = "both"
    NEVER = "never"


class ProbeHeading(enum.Enum):
    """Heading of a speed probe's QP instance (A21).

    ``ACTUAL``: the agent's heading (the one-step QP speed, as in the paper).
    ``ALIGNED``: the heading turned toward the probe goal, so that a probe
    measures the free space in that direction rather than the current heading.
    """

    ACTUAL = "actual"
    ALIGNED = "aligned"


class TempGoalFilter(enum.Enum):
    """Which candidate temporary goals are probed (A21).

    ``CLEAR``: those at least ``probe_clearance`` from every obstacle and in
    line of sight.  ``NONE``: every point of B (+) p_lead, as printed.
    """

    CLEAR = "clear"
    NONE = "none"


# flat option name -> (group, field); numeric ones may also be set as scenario gains
_PLANNER = {
    "trigger_window": "trigger_window", "trigger_grace": "trigger_grace", "temp_goal_directions": "directions",
    "temp_goal_radius": "circle_radius", "leader_max_steps": "max_mode_steps", "temp_goal_reach": "reach_radius",
    "leader_speed_floor": "speed_floor", "leader_speed_tie": "speed_tie",
    "leader_speed": "leader_speed", "leader_pool": "leader_pool", "follow": "follow", "trigger_speed": "trigger_speed",
    "temp_goal_tie": "tie_rule", "follow_standoff": "follow_standoff", "temp_goal_set": "goal_set",
    "temp_goal_rings": "rings", "follow_target": "follow_point", "mode_end": "mode_end",
}
_AUCTION = {
    "auction_epsilon": "epsilon", "bid_cap": "bid_cap", "safe_hops": "safe_hops", "local_hops": "local_hops",
    "consensus_rounds": "rounds", "min_bid": "min_bid", "bid_ratio": "bid_ratio",
}
_SWAPS = {
    "swap_window": "window", "swap_block_distance": "block_distance", "swap_block_angle": "block_angle",
    "swap_at_goal_radius": "at_goal_radius", "swap_cooldown": "cooldown", "swap_same_group": "same_group",
    "goal_swaps": "enabled",
}
_TOP = ("join_rule", "join_margin", "auction_schedule", "auction_every", "apply_auction_now", "probe_heading",
        "probe_clearance", "fallback", "neighbour_velocity", "seed", "heading_scope", "heading_radius",
        "heading_cone", "probe_rule", "probe_steps", "temp_goal_filter")
_ENUMS: dict[str, type[enum.Enum]] = {
    "leader_speed": LeaderSpeed, "leader_pool": LeaderPool, "follow": FollowTarget, "bid_ratio": BidRatio,
    "trigger_speed": TriggerSpeed, "temp_goal_tie": TieRule,
    "join_rule": JoinRule, "auction_schedule": AuctionSchedule, "probe_heading": ProbeHeading,
    "temp_goal_set": GoalSet, "follow_target": FollowPoint, "mode_end": ModeEnd, "heading_scope": HeadingScope,
    "probe_rule": ProbeRule, "temp_goal_filter": TempGoalFilter,
}
_STR_ENUMS: dict[str, type[enum.StrEnum]] = {"fallback": Fallback, "neighbour_velocity": NeighbourVelocity}
"""Options whose enums equal their value strings; a bad value is named by ``build``."""
_INTS = {"seed", "trigger_window", "trigger_grace", "temp_goal_directions", "leader_max_steps", "safe_hops",
         "local_hops", "consensus_rounds", "swap_window", "swap_cooldown", "auction_every", "temp_goal_rings",
         "probe_steps"}
_BOOLS = {"swap_same_group", "goal_swaps", "apply_auction_now"}
OPTION_NAMES = tuple(sorted((*_PLANNER, *_AUCTION, *_SWAPS, *_TOP)))


@dataclass(frozen=True)
class HierarchicalOptions:
    """Every choice of the hierarchical controller (A19-A29).

    Attributes
    ----------
    planner : PlannerParams
    auction : AuctionParams
    swaps : SwapParams
    join_rule : JoinRule
    join_margin : float
        A same-group pair joins within R_s - join_margin (m) (A23).
    auction_schedule : AuctionSchedule
    auction_every : int
        Period (steps) of PERIODIC auctions (A24).
    apply_auction_now : bool
        The winner's edge is dropped from this step's QPs of its two agents (A24).
    probe_heading : ProbeHeading
    probe_clearance : float or None
        A unit-circle point closer than this (m) to an obstacle is not a
        candidate temporary goal (A21); None: 2 d_m; 0 admits every point.
    fallback : Fallback
        A13 (built from the enum or its value string, ``"stop"`` or ``"previous"``).
    seed : int
        Seed of the planner's random generator (``temp_goal_tie="random"``).
    neighbour_velocity : NeighbourVelocity
        A11 (built from the enum or its value string, ``"previous"`` or ``"zero"``).
    heading_scope : HeadingScope
        Which heading rows (3c), (3e) are imposed (A38).
    heading_radius, heading_cone : float
        Activation radius (m) and cone half-width (rad) of the heading scope.
    probe_rule : ProbeRule
        How ||p_dot_i|_p|| is measured (A21, ``reference.probes``).
    probe_steps : int
        Periods of a ``ROLLOUT`` probe.
    temp_goal_filter : TempGoalFilter
        Which candidate temporary goals are probed (A21).
    """

    planner: PlannerParams = field(default_factory=PlannerParams)
    auction: AuctionParams = field(default_factory=AuctionParams)
    swaps: SwapParams = field(default_factory=SwapParams)
    join_rule: JoinRule = JoinRule.CROSSING
    join_margin: float = 0.2
    auction_schedule: AuctionSchedule = AuctionSchedule.PERIODIC
    auction_every: int = 10
    apply_auction_now: bool = True
    probe_heading: ProbeHeading = ProbeHeading.ACTUAL
    probe_clearance: float | None = None
    fallback: Fallback = Fallback.STOP
    neighbour_velocity: NeighbourVelocity = NeighbourVelocity.ZERO
    seed: int = 0
    heading_scope: HeadingScope = HeadingScope.RADIUS
    heading_radius: float = 0.5
    heading_cone: float = math.pi / 2
    probe_rule: ProbeRule = ProbeRule.QP
    probe_steps: int = 5
    temp_goal_filter: TempGoalFilter = TempGoalFilter.CLEAR

    @property
    def heading(self) -> HeadingScopeRule:
        """The heading-barrier scope of QP (3) (A38)."""
        return HeadingScopeRule(self.heading_scope, self.heading_radius, self.heading_cone)

    @classmethod
    def build(cls, params: Params, **options: Any) -> "HierarchicalOptions":
        """Options from a scenario's parameters, its gains and keyword overrides.

        ``u_min``, ``d_min`` and ``goal_tolerance`` come from ``params``; each
        numeric option of ``OPTION_NAMES`` may be set as a scenario gain of the
        same name; keyword ``options`` win over gains.  Enum options take the
        enum or its value string.

        Raises
        ------
        ControllerError
            For an unknown option name or a bad value, naming both.
        """
        unknown = sorted(set(options) - set(OPTION_NAMES))
        if unknown:
            raise ControllerError(f"hierarchical: unknown option {unknown[0]!r} (known: {', '.join(OPTION_NAMES)})")
        merged: dict[str, Any] = {k: params.gains[k] for k in OPTION_NAMES if k in params.gains and k not in _ENUMS}
        merged.update(options)
        values = {k: _convert(k, v) for k, v in merged.items()}
        try:
            planner = PlannerParams(u_min=params.u_min, d_min=params.d_min, goal_tolerance=params.goal_tolerance,
                                    dt=params.dt,
                                    **{_PLANNER[k]: v for k, v in values.items() if k in _PLANNER})
            auction = AuctionParams(**{_AUCTION[k]: v for k, v in values.items() if k in _AUCTION})
            swaps = SwapParams(slow_speed=params.u_min, stuck_radius=params.d_min, at_goal_radius=params.d_min,
                               safety_margin=params.agent_clearance,
                               **{_SWAPS[k]: v for k, v in values.items() if k in _SWAPS})
        except ValueError as exc:
            raise ControllerError(f"hierarchical: {exc}") from None
        top = {k: v for k, v in values.items() if k in _TOP}
        if top.get("probe_clearance") is None:
            top["probe_clearance"] = params.agent_clearance
        out = cls(planner=planner, auction=auction, swaps=swaps, **top)
        if out.fallback not in FALLBACKS:
            raise ControllerError(f"hierarchical: fallback must be one of {FALLBACKS}, got {out.fallback!r}")
        if out.neighbour_velocity not in NEIGHBOUR_VELOCITIES:
            raise ControllerError(f"hierarchical: neighbour_velocity must be one of {NEIGHBOUR_VELOCITIES}, "
                                  f"got {out.neighbour_velocity!r}")
        if out.auction_every < 1:
            raise ControllerError(f"hierarchical: auction_every: expected >= 1, got {out.auction_every!r}")
        if not 0 <= out.join_margin < params.sensing_radius:
            raise ControllerError(f"hierarchical: join_margin: expected in [0, R_s), got {out.join_margin!r}")
        if out.probe_steps < 1:
            raise ControllerError(f"hierarchical: probe_steps: expected >= 1, got {out.probe_steps!r}")
        try:
            out.heading
        except ValueError as exc:
            raise ControllerError(f"hierarchical: {exc}") from None
        return out


def _convert(name: str, value: Any) -> Any:
    if name in _ENUMS:
        kind = _ENUMS[name]
        if isinstance(value, kind):
            return value
        try:
            return kind(value)
        except ValueError:
            known = ", ".join(m.value for m in kind)
            raise ControllerError(f"hierarchical: {name}: expected one of {known}, got {value!r}") from None
    if name in _STR_ENUMS:
        kind = _STR_ENUMS[name]
        return kind(value) if value in list(kind) else value  # HierarchicalOptions.build names a bad value
    if name == "probe_clearance" and value is None:
        return value
    if name == "consensus_rounds" and value is None:
        return None
    if isinstance(value, bool) and name not in _BOOLS:
        raise ControllerError(f"hierarchical: {name}: expected a number, got {value!r}")
    if name in _BOOLS:
        return bool(value)
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ControllerError(f"hierarchical: {name}: expected a finite number, got {value!r}")
    if name in _INTS:
        if float(value) != int(value):
            raise ControllerError(f"hierarchical: {name}: expected an integer, got {value!r}")
        return int(value)
    return float(value)
