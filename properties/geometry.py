"""Distances to the obstacles, computed here (shapely for polygons and for
segments to boxes, closed forms for discs and for points to boxes), not with
``reference.obstacles``.

The scenario's obstacles are read as data (centre and radius, corners,
vertices).  Distance is the Euclidean distance to the closed set, 0 inside
(Problem 1.1: ``min_{p in O_l} ||p_i - p||``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely

from .errors import PropertyError

__all__ = ["Shape", "shapes", "point_distances", "segment_distances", "segment_origin_distances"]


@dataclass(frozen=True, eq=False)
class Shape:
    """One obstacle as geometry.

    Attributes
    ----------
    index : int
        Position in ``scenario.obstacles``.
    kind : str
        ``circle``, ``box`` or ``polygon``.
    center, radius : ndarray (2,), float
        For a circle.
    geometry : shapely geometry or None
        For a box or polygon (prepared for fast repeated queries).
    bounds : (ndarray (2,), ndarray (2,)) or None
        A box's corners, for the closed-form point distance.
    """

    index: int
    kind: str
    center: np.ndarray | None = None
    radius: float = 0.0
    geometry: Any = None
    bounds: tuple[np.ndarray, np.ndarray] | None = None


def shapes(obstacles: Any) -> tuple[Shape, ...]:
    """Geometry of ``scenario.obstacles`` (circles, boxes, convex polygons)."""
    out = []
    for index, o in enumerate(obstacles):
        kind = getattr(o, "kind", None)
        if kind == "circle":
            out.append(Shape(index, kind, center=np.asarray(o.center, dtype=float), radius=float(o.radius)))
        elif kind == "box":
            g = shapely.box(o.min[0], o.min[1], o.max[0], o.max[1])
            shapely.prepare(g)
            out.append(Shape(index, kind, geometry=g, bounds=(np.asarray(o.min, float), np.asarray(o.max, float))))
        elif kind == "polygon":
            g = shapely.Polygon(np.asarray(o.vertices, dtype=float))
            shapely.prepare(g)
            out.append(Shape(index, kind, geometry=g))
        else:
            raise PropertyError(f"obstacles[{index}]: unknown obstacle kind {kind!r}")
    return tuple(out)


def point_distances(shape: Shape, points: np.ndarray) -> np.ndarray:
    """Distances (m) from ``points`` (P, 2) to the obstacle, 0 inside; shape (P,)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if shape.kind == "circle":
        return np.maximum(np.linalg.norm(points - shape.center, axis=1) - shape.radius, 0.0)
    if shape.kind == "box":  # closed form: the distance to the clipped point
        lo, hi = shape.bounds
        return np.linalg.norm(points - np.clip(points, lo, hi), axis=1)
    if len(points) == 0:
        return np.empty(0)
    return shapely.distance(shape.geometry, shapely.points(points))


def _closest_fraction(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Parameter in [0, 1] of the point of segment [a, b] closest to c (all (P, 2))."""
    d = b - a
    dd = np.einsum("pk,pk->p", d, d)
    safe = np.where(dd > 0, dd, 1.0)
    return np.where(dd > 0, np.clip(np.einsum("pk,pk->p", c - a, d) / safe, 0.0, 1.0), 0.0)


def segment_origin_distances(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from the origin to the segments [a, b] (P, 2), and the parameter of the closest point."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    f = _closest_fraction(a, b, np.zeros_like(a))
    return np.linalg.norm(a + f[:, None] * (b - a), axis=1), f


def segment_distances(shape: Shape, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distance from the obstacle to the segments [a, b] (P, 2) and the parameter in [0, 1]
    of a closest point on each segment."""
    a = np.asarray(a, dtype=float).reshape(-1, 2)
    b = np.asarray(b, dtype=float).reshape(-1, 2)
    if shape.kind == "circle":
        c = np.broadcast_to(shape.center, a.shape)
        f = _closest_fraction(a, b, c)
        closest = a + f[:, None] * (b - a)
        return np.maximum(np.linalg.norm(closest - c, axis=1) - shape.radius, 0.0), f
    if len(a) == 0:
        return np.empty(0), np.empty(0)
    segments = shapely.linestrings(np.stack((a, b), axis=1))
    dist = shapely.distance(shape.geometry, segments)
    near = shapely.get_coordinates(shapely.shortest_line(segments, shape.geometry)).reshape(-1, 2, 2)[:, 0]
    length = np.linalg.norm(b - a, axis=1)
    f = np.where(length > 0, np.linalg.norm(near - a, axis=1) / np.where(length > 0, length, 1.0), 0.0)
    return dist, np.clip(f, 0.0, 1.0)
