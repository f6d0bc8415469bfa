"""The paper's guarantees as pure functions of a trace: verdict, signed
robustness margin (negative = violated) and witness.

>>> verdicts = check_trace(reference.read_trace("runs/x"))   # doctest: +SKIP
>>> [(v.property_id, v.status.value, v.margin) for v in verdicts]   # doctest: +SKIP

Geometry and graphs are computed here (shapely, own arcs, own graph
search), never with the controller's helpers (docs/architecture.md, independent oracles); the definitions
are in ``docs/properties.md``.
"""

from importlib import import_module

from .errors import OptionError, PropertyError, UnknownPropertyError
from .options import Options
from .registry import (PROPERTIES, FunctionProperty, Property, check_trace, get_property, property_ids, register_property,
                       select, temporarily_registered)
# Imported with the package: the name safe_neighbours is also the module's, which
# the import of the module would otherwise bind in place of the function.
from .safe_neighbours import safe_neighbour_sets, safe_neighbours, two_hop_neighbourhood
from .verdict import Semantics, Status, Verdict, Witness

# The checks import SciPy, shapely, pandas and networkx: they are imported on
# first use (PEP 562), so that listing or selecting ids stays cheap.
_LAZY = {
    "check_safe_sets": "auction", "check_single_removal": "auction", "check_edge_range": "connectivity",
    "check_maintained_connectivity": "connectivity", "check_proximity_connectivity": "connectivity",
    "Continuity": "continuity", "strict_complementarity": "continuity", "ExhaustiveReport": "exhaustive",
    "SimultaneousFailure": "exhaustive", "verify_single_removal": "exhaustive", "check_feasibility": "feasibility",
    "check_goal_permutation": "goals", "check_goal_reaching": "goals", "check_swap_events": "goals",
    "check_dynamics": "inputs", "check_input_bounds": "inputs", "check_no_deadlock": "motion",
    "check_no_livelock": "motion", "mean_speeds": "motion", "check_planner_tree": "planner",
    "check_planner_trigger": "planner", "check_agent_safety": "safety", "check_obstacle_safety": "safety",
}


def __getattr__(name: str):
    if name not in _LAZY:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(import_module(f".{_LAZY[name]}", __name__), name)
    globals()[name] = value
    return value


__all__ = [
    "Continuity", "ExhaustiveReport", "FunctionProperty", "OptionError", "Options", "PROPERTIES", "Property",
    "PropertyError", "Semantics", "SimultaneousFailure", "Status", "UnknownPropertyError", "Verdict", "Witness",
    "check_agent_safety", "check_dynamics", "check_edge_range", "check_feasibility", "check_goal_permutation",
    "check_goal_reaching", "check_input_bounds", "check_maintained_connectivity", "check_no_deadlock",
    "check_no_livelock", "check_obstacle_safety", "check_planner_tree", "check_planner_trigger", "check_proximity_connectivity",
    "check_safe_sets", "check_single_removal", "check_swap_events", "check_trace", "get_property", "mean_speeds",
    "property_ids", "register_property", "safe_neighbour_sets", "safe_neighbours", "select", "temporarily_registered",
    "strict_complementarity", "two_hop_neighbourhood", "verify_single_removal",
]
