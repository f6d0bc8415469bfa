"""Bounded primitives that shrink toward round numbers.

Every coordinate is an integer multiple of a resolution, drawn as an integer,
so that hypothesis shrinks it toward 0 and toward coarse values; headings are
multiples of pi/8 offset by an integer number of milliradians.
"""

from __future__ import annotations

import math

from hypothesis import strategies as st

__all__ = ["lengths", "headings", "points"]


def lengths(*, min_value: float, max_value: float, resolution: float = 0.01) -> st.SearchStrategy[float]:
    """Lengths in [min_value, max_value] (m), multiples of ``resolution``,
    shrinking toward ``min_value``."""
    lo, hi = math.ceil(min_value / resolution - 1e-9), math.floor(max_value / resolution + 1e-9)
    return st.integers(lo, hi).map(lambda k: round(k * resolution, 10))


def headings(*, exact: bool = False) -> st.SearchStrategy[float]:
    """Headings in [-pi, pi): a multiple of pi/8 plus up to +-0.2 rad
    (omitted when ``exact``), shrinking toward 0."""
    base = st.integers(-8, 7).map(lambda k: k * math.pi / 8)
    if exact:
        return base
    return st.tuples(base, st.integers(-200, 200)).map(lambda t: (t[0] + t[1] / 1000 + math.pi) % (2 * math.pi) - math.pi)


def points(*, min_coord: float, max_coord: float, resolution: float = 0.01) -> st.SearchStrategy[tuple[float, float]]:
    """Points of the square [min_coord, max_coord]^2 on a grid of ``resolution``."""
    c = lengths(min_value=min_coord, max_value=max_coord, resolution=resolution)
    return st.tuples(c, c)
