"""Stationary obstacles O_l (Sec. II): circles, axis-aligned boxes, convex polygons.

Each obstacle answers the one question the controller asks of it: the point
of the obstacle closest to a position, ``argmin_{p_o in O_l} ||p - p_o||``,
which defines B_{l,p} and theta_o in Sec. III-B.  The properties package
computes distances with its own code (shapely), not with these helpers.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence, Union

import numpy as np

from .errors import ScenarioError
from .fields import number, vector

__all__ = ["Circle", "Box", "Polygon", "Obstacle", "ObstacleArrays", "obstacle_arrays", "obstacle_from_json",
           "closest_points", "distances"]


@dataclass(frozen=True)
class Circle:
    """A disc with ``center`` (m) and ``radius`` (m)."""

    center: tuple[float, float]
    radius: float
    kind = "circle"

    def closest_point(self, points: np.ndarray) -> np.ndarray:
        """Closest points of the disc to ``points`` (..., 2); a point inside is its own."""
        points = np.asarray(points, dtype=float)
        c = np.asarray(self.center)
        d = points - c
        r = np.linalg.norm(d, axis=-1, keepdims=True)
        scale = np.where(r > self.radius, self.radius / np.where(r > 0, r, 1.0), 1.0)
        return c + d * scale

    def closest_feature(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closest points (P, 2) and distances (P,) to the centre of curvature there."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        return self.closest_point(points), np.linalg.norm(points - np.asarray(self.center), axis=1)

    def to_json(self) -> dict[str, Any]:
        return {"kind": "circle", "center": list(self.center), "radius": self.radius}

    def bounds(self) -> tuple[float, float, float, float]:
        x, y = self.center
        return (x - self.radius, y - self.radius, x + self.radius, y + self.radius)


@dataclass(frozen=True)
class Box:
    """An axis-aligned rectangle from ``min`` = (x0, y0) to ``max`` = (x1, y1) (m)."""

    min: tuple[float, float]
    max: tuple[float, float]
    kind = "box"

    def closest_point(self, points: np.ndarray) -> np.ndarray:
        """Closest points of the rectangle to ``points`` (..., 2) (a clip)."""
        return np.clip(np.asarray(points, dtype=float), np.asarray(self.min), np.asarray(self.max))

    def closest_feature(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closest points (P, 2) and distances (P,) to the centre of curvature
        there: the corner itself when both coordinates are clipped, +inf on a face."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        closest = self.closest_point(points)
        clipped = (points < np.asarray(self.min)) | (points > np.asarray(self.max))
        corner = clipped.all(axis=1)
        rho = np.where(corner, np.linalg.norm(points - closest, axis=1), np.inf)
        return closest, rho

    def to_json(self) -> dict[str, Any]:
        return {"kind": "box", "min": list(self.min), "max": list(self.max)}

    def bounds(self) -> tuple[float, float, float, float]:
        return (*self.min, *self.max)


@dataclass(frozen=True)
class Polygon:
    """A convex polygon with ``vertices`` ((x, y), ...) in either orientation (m)."""

    vertices: tuple[tuple[float, float], ...]
    kind = "polygon"

    def closest_point(self, points: np.ndarray) -> np.ndarray:
        """Closest points of the polygon (boundary or interior) to ``points`` (..., 2)."""
        points = np.asarray(points, dtype=float)
        flat = points.reshape(-1, 2)
        v = np.asarray(self.vertices)
        a, b = v, np.roll(v, -1, axis=0)
        edge = b - a  # (E, 2)
        rel = flat[:, None, :] - a[None]  # (P, E, 2)
        t = np.clip(np.einsum("pek,ek->pe", rel, edge) / np.einsum("ek,ek->e", edge, edge), 0.0, 1.0)
        proj = a[None] + t[..., None] * edge[None]  # (P, E, 2)
        dist2 = np.sum((flat[:, None, :] - proj) ** 2, axis=-1)
        best = proj[np.arange(len(flat)), np.argmin(dist2, axis=1)]
        orientation = np.sign(_signed_area(v))
        cross = edge[None, :, 0] * rel[..., 1] - edge[None, :, 1] * rel[..., 0]
        inside = np.all(orientation * cross >= 0, axis=1)
        best[inside] = flat[inside]
        return best.reshape(points.shape)

    def closest_feature(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closest points (P, 2) and distances (P,) to the centre of curvature
        there: the vertex itself when the closest point is a vertex, +inf on an edge."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        closest = self.closest_point(points)
        v = np.asarray(self.vertices)
        scale = max(1.0, float(np.abs(v).max()))
        at_vertex = (np.linalg.norm(closest[:, None] - v[None], axis=-1) <= 1e-12 * scale).any(axis=1)
        dist = np.linalg.norm(points - closest, axis=1)
        return closest, np.where(at_vertex & (dist > 0), dist, np.inf)

    def to_json(self) -> dict[str, Any]:
        return {"kind": "polygon", "vertices": [list(p) for p in self.vertices]}

    def bounds(self) -> tuple[float, float, float, float]:
        v = np.asarray(self.vertices)
        return (*v.min(axis=0).tolist(), *v.max(axis=0).tolist())


Obstacle = Union[Circle, Box, Polygon]


def closest_points(obstacle: Obstacle, points: np.ndarray) -> np.ndarray:
    """Closest points of ``obstacle`` to ``points`` (..., 2)."""
    return obstacle.closest_point(points)


def distances(obstacle: Obstacle, points: np.ndarray) -> np.ndarray:
    """Euclidean distances (m) from ``points`` (..., 2) to ``obstacle`` (0 inside)."""
    points = np.asarray(points, dtype=float)
    return np.linalg.norm(points - obstacle.closest_point(points), axis=-1)


class ObstacleArrays:
    """The geometry of a scenario's obstacles as stacked arrays, for the closest
    features of every obstacle to every agent at once (Sec. III-B: p_o and the
    curvature distance of B_{l,p} for all l in M and all agents).

    Circles and boxes are answered by one broadcast each, with the arithmetic
    of their own ``closest_feature`` element by element (so the same floats);
    polygons, whose vertex counts differ, one by one.
    """

    def __init__(self, obstacles: Sequence[Obstacle]) -> None:
        self.count = len(obstacles)
        self.circles = np.asarray([k for k, o in enumerate(obstacles) if isinstance(o, Circle)], dtype=int)
        self.boxes = np.asarray([k for k, o in enumerate(obstacles) if isinstance(o, Box)], dtype=int)
        self.polygons = [(k, o) for k, o in enumerate(obstacles) if isinstance(o, Polygon)]
        self.centers = np.asarray([obstacles[k].center for k in self.circles], dtype=float).reshape(-1, 1, 2)
        self.radii = np.asarray([obstacles[k].radius for k in self.circles], dtype=float).reshape(-1, 1, 1)
        self.mins = np.asarray([obstacles[k].min for k in self.boxes], dtype=float).reshape(-1, 1, 2)
        self.maxs = np.asarray([obstacles[k].max for k in self.boxes], dtype=float).reshape(-1, 1, 2)

    def closest_features(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Closest points (M, P, 2) of every obstacle to ``points`` (P, 2) and the
        distances (M, P) to the centre of curvature there (``closest_feature``)."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        closest, curvature = np.empty((self.count, len(p), 2)), np.empty((self.count, len(p)))
        if len(self.circles):  # Circle.closest_feature
            d = p[None] - self.centers
            r = np.linalg.norm(d, axis=-1, keepdims=True)
            scale = np.where(r > self.radii, self.radii / np.where(r > 0, r, 1.0), 1.0)
            closest[self.circles] = self.centers + d * scale
            curvature[self.circles] = r[..., 0]
        if len(self.boxes):  # Box.closest_feature
            clipped_to = np.clip(p[None], self.mins, self.maxs)
            clipped = (p[None] < self.mins) | (p[None] > self.maxs)
            corner = clipped[..., 0] & clipped[..., 1]
            closest[self.boxes] = clipped_to
            curvature[self.boxes] = np.where(corner, np.linalg.norm(p[None] - clipped_to, axis=-1), np.inf)
        for k, polygon in self.polygons:
            closest[k], curvature[k] = polygon.closest_feature(p)
        return closest, curvature


@functools.lru_cache(maxsize=16)
def obstacle_arrays(obstacles: tuple[Obstacle, ...]) -> ObstacleArrays:
    """The :class:`ObstacleArrays` of ``obstacles``, built once per obstacle set
    (obstacles are stationary, Sec. II)."""
    return ObstacleArrays(obstacles)


def _signed_area(v: np.ndarray) -> float:
    x, y = v[:, 0], v[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _point(where: str, value: Any) -> tuple[float, float]:
    return vector(where, value, 2, "x, y")  # type: ignore[return-value]


def obstacle_from_json(data: Any, where: str) -> Obstacle:
    """Parse and validate one obstacle object of the ``scenario/1`` format.

    Raises
    ------
    ScenarioError
        Naming ``where`` and the problem: unknown kind, missing field, bad
        number, non-positive radius, empty box, degenerate or non-convex polygon.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"{where}: expected an object, got {type(data).__name__}")
    kind = data.get("kind")
    fields = {"circle": ("center", "radius"), "box": ("min", "max"), "polygon": ("vertices",)}
    if not isinstance(kind, str) or kind not in fields:
        raise ScenarioError(f"{where}.kind: expected one of 'circle', 'box', 'polygon', got {kind!r}")
    expected = set(fields[kind]) | {"kind"}
    for name in fields[kind]:
        if name not in data:
            raise ScenarioError(f"{where}.{name}: missing (a {kind} needs {', '.join(fields[kind])})")
    extra = sorted(set(data) - expected)
    if extra:
        raise ScenarioError(f"{where}.{extra[0]}: unknown field for a {kind}")
    if kind == "circle":
        center = _point(f"{where}.center", data["center"])
        radius = number(f"{where}.radius", data["radius"])
        if radius <= 0:
            raise ScenarioError(f"{where}.radius: expected a positive radius, got {radius!r}")
        return Circle(center, radius)
    if kind == "box":
        lo = _point(f"{where}.min", data["min"])
        hi = _point(f"{where}.max", data["max"])
        if not (hi[0] > lo[0] and hi[1] > lo[1]):
            raise ScenarioError(f"{where}: max {list(hi)} must exceed min {list(lo)} in both coordinates")
        return Box(lo, hi)
    raw = data["vertices"]
    if not isinstance(raw, Sequence) or isinstance(raw, str) or len(raw) < 3:
        raise ScenarioError(f"{where}.vertices: expected at least 3 vertices, got {raw!r}")
    vertices = tuple(_point(f"{where}.vertices[{k}]", p) for k, p in enumerate(raw))
    _check_convex(where, np.asarray(vertices))
    return Polygon(vertices)


def _check_convex(where: str, v: np.ndarray) -> None:
    n = len(v)
    scale = max(1.0, float(np.abs(v).max()))
    area = _signed_area(v)
    if abs(area) <= 1e-9 * scale**2:
        raise ScenarioError(f"{where}.vertices: degenerate polygon (area {abs(area):.3g})")
    edges = np.roll(v, -1, axis=0) - v
    lengths = np.linalg.norm(edges, axis=1)
    if np.any(lengths <= 1e-9 * scale):
        k = int(np.argmin(lengths))
        raise ScenarioError(f"{where}.vertices[{(k + 1) % n}]: repeats vertex {k}")
    cross = edges[:, 0] * np.roll(edges, -1, axis=0)[:, 1] - edges[:, 1] * np.roll(edges, -1, axis=0)[:, 0]
    sign = np.sign(area)
    bad = np.flatnonzero(sign * cross <= 1e-12 * scale**2)
    if bad.size:
        k = int((bad[0] + 1) % n)
        raise ScenarioError(f"{where}.vertices[{k}]: polygon is not strictly convex at this vertex")
    # Consistent turning is not enough for a self-intersecting star: the
    # total turning of a simple convex polygon is exactly one full turn.
    angles = np.arctan2(edges[:, 1], edges[:, 0])
    turning = np.sum(np.angle(np.exp(1j * (np.roll(angles, -1) - angles))))
    if abs(abs(turning) - 2 * math.pi) > 1e-6:
        raise ScenarioError(f"{where}.vertices: polygon winds {abs(turning) / (2 * math.pi):.0f} times (self-intersecting)")
