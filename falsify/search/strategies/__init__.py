"""Public hypothesis strategies: scenario families for the falsifier; one agent's
local QP (3) instance in :mod:`.qp` (``local_qp_problems``, ``qp_params``)."""

from .families import (
    FAMILIES,
    PREMISE_MARGIN,
    antipodal_circles,
    discs_ahead,
    doorways,
    family_names,
    head_on_swaps,
    obstacle_fields,
    obstacles_facing,
    open_fields,
    perturbed_builtins,
    scenarios,
    turn_arounds,
)
from .primitives import headings, lengths, points

__all__ = [
    "FAMILIES", "PREMISE_MARGIN", "antipodal_circles", "discs_ahead", "doorways", "family_names", "head_on_swaps", "headings", "lengths",
    "obstacle_fields", "obstacles_facing", "open_fields", "perturbed_builtins", "points", "scenarios", "turn_arounds",
]
