"""Names and one-line descriptions of the search's scenario families, without
importing hypothesis: the command line lists and validates families before
it searches (``falsify scenarios``, ``--family`` choices).

The strategies themselves are ``falsify.search.strategies.FAMILIES``; a test keeps
the two in step (same names, same order, each description the first line of
the strategy's docstring).
"""

from __future__ import annotations

__all__ = ["FAMILY_DESCRIPTIONS", "FAMILY_NAMES"]

FAMILY_DESCRIPTIONS: dict[str, str] = {
    "open-field": "Agents in an open field: a start cluster, goals scattered up to 3 m away.",
    "obstacle-field": "An open field with 1-max_obstacles convex obstacles between cluster and goals.",
    "perturbed-builtin": "A built-in scenario with starts, headings and obstacle positions perturbed.",
    "head-on": "Pairs swapping places along parallel lines 1-1.6 m long (one group per side).",
    "antipodal": "n agents on a circle of radius 0.4-0.8 m, each going to the antipodal point.",
    "doorway": "A wall at x = 1 with one gap of width 0.3-1.0 m; cluster left, goals right.",
    "facing-obstacle": "Agents in a column at x = 0 facing a disc at x = 1.2; goals mirrored behind it.",
    "turn-around": "A cluster whose agents each face away from their goal, 1-3 m behind them, up to +-5 mrad off.",
    "disc-ahead": "A group of 3-5 abreast heading straight at a disc of radius 0.2-0.5 m in its way (Fig. 2).",
}

FAMILY_NAMES: tuple[str, ...] = tuple(FAMILY_DESCRIPTIONS)
