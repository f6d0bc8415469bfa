"""The paper's guarantees as pure functions of a trace: verdict, signed
robustness margin (negative = violated) and witness.

>>> verdicts = check_trace(reference.read_trace("runs/x"))   # doctest: +SKIP
>>> [(v.property_id, v.status.value, v.margin) for v in verdicts]   # doctest: +SKIP

Geometry and graphs are computed here (shapely, own arcs, own graph
search), never with the controller's helpers (docs/architecture.md, independent oracles); the definitions
are in ``docs/properties.md``.
"""

from .auction import check_safe_sets, check_single_removal
from .connectivity import check_edge_range, check_maintained_connectivity, check_proximity_connectivity
from .continuity import Continuity, strict_complementarity
from .errors import OptionError, PropertyError, UnknownPropertyError
from .exhaustive import ExhaustiveReport, SimultaneousFailure, verify_single_removal
from .feasibility import check_feasibility
from .goals import check_goal_permutation, check_goal_reaching, check_swap_events
from .inputs import check_dynamics, check_input_bounds
from .motion import check_no_deadlock, check_no_livelock, mean_speeds
from .options import Options
from .planner import check_planner_tree, check_planner_trigger
from .registry import PROPERTIES, FunctionProperty, Property, check_trace, get_property, property_ids, register_property, select
from .safe_neighbours import safe_neighbour_sets, safe_neighbours, two_hop_neighbourhood
from .safety import check_agent_safety, check_obstacle_safety
from .verdict import Semantics, Status, Verdict, Witness

__all__ = [
    "Continuity", "ExhaustiveReport", "FunctionProperty", "OptionError", "Options", "PROPERTIES", "Property",
    "PropertyError", "Semantics", "SimultaneousFailure", "Status", "UnknownPropertyError", "Verdict", "Witness",
    "check_agent_safety", "check_dynamics", "check_edge_range", "check_feasibility", "check_goal_permutation",
    "check_goal_reaching", "check_input_bounds", "check_maintained_connectivity", "check_no_deadlock",
    "check_no_livelock", "check_obstacle_safety", "check_planner_tree", "check_planner_trigger", "check_proximity_connectivity",
    "check_safe_sets", "check_single_removal", "check_swap_events", "check_trace", "get_property", "mean_speeds",
    "property_ids", "register_property", "safe_neighbour_sets", "safe_neighbours", "select",
    "strict_complementarity", "two_hop_neighbourhood", "verify_single_removal",
]
