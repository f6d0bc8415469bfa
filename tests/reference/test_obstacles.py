"""Closest points and curvature of obstacles against shapely."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely.geometry as sg
from hypothesis import given
from hypothesis import strategies as st

from reference import Box, Circle, Polygon
from reference.obstacles import obstacle_arrays

points = st.tuples(st.floats(-3, 3), st.floats(-3, 3))


def _regular(k: int, r: float, phase: float, clockwise: bool) -> Polygon:
    angles = [2 * math.pi * (i + phase) / k for i in range(k)]
    if clockwise:
        angles = angles[::-1]
    return Polygon(tuple((r * math.cos(a), r * math.sin(a)) for a in angles))


obstacles = st.one_of(
    st.builds(lambda x, y, r: Circle((x, y), r), st.floats(-1, 1), st.floats(-1, 1), st.floats(0.1, 1.5)),
    st.builds(lambda x, y, w, h: Box((x, y), (x + w, y + h)), st.floats(-1, 1), st.floats(-1, 1), st.floats(0.1, 2), st.floats(0.1, 2)),
    st.builds(_regular, st.integers(3, 8), st.floats(0.2, 1.5), st.floats(0, 1), st.booleans()),
)


def _shape(o):
    if isinstance(o, Circle):
        return sg.Point(o.center).buffer(o.radius, 2048)
    if isinstance(o, Box):
        return sg.box(*o.min, *o.max)
    return sg.Polygon(o.vertices)


@given(obstacles, st.lists(points, min_size=1, max_size=8))
def test_closest_point_distance_matches_shapely(obstacle, pts) -> None:
    pts = np.asarray(pts)
    closest = obstacle.closest_point(pts)
    shape = _shape(obstacle)
    for p, c in zip(pts, closest):
        expected = shape.distance(sg.Point(p))
        # the buffered circle is a polygon: allow its sagitta
        assert abs(np.linalg.norm(p - c) - expected) <= (1e-3 if isinstance(obstacle, Circle) else 1e-9)
        assert shape.buffer(1e-3).contains(sg.Point(c))


@given(obstacles, points)
def test_curvature_distance_identifies_faces_and_corners(obstacle, p) -> None:
    closest, rho = obstacle.closest_feature(np.asarray([p]))
    dist = float(np.linalg.norm(np.asarray(p) - closest[0]))
    if isinstance(obstacle, Circle):
        assert rho[0] == pytest.approx(np.linalg.norm(np.asarray(p) - np.asarray(obstacle.center)), rel=1e-12)
    elif dist == 0:
        assert rho[0] == np.inf
    else:
        # rho is the distance itself at a vertex, infinite on a flat edge
        vertices = np.asarray(obstacle.vertices if isinstance(obstacle, Polygon) else
                              [obstacle.min, (obstacle.max[0], obstacle.min[1]), obstacle.max, (obstacle.min[0], obstacle.max[1])])
        gaps = np.linalg.norm(vertices - closest[0], axis=1)
        k = int(np.argmin(gaps))
        if gaps[k] >= 1e-9:
            assert rho[0] == np.inf
        elif not np.isclose(rho[0], dist, rtol=1e-12):
            # on the normal line through the vertex, the face's one-sided value
            d = (np.asarray(p) - closest[0]) / dist
            edges = [vertices[(k + 1) % len(vertices)] - vertices[k], vertices[k] - vertices[k - 1]]
            assert rho[0] == np.inf
            assert min(abs(float(np.dot(d, e))) / np.linalg.norm(e) for e in edges) < 1e-9


def test_box_corner_and_face() -> None:
    box = Box((0.0, 0.0), (1.0, 1.0))
    closest, rho = box.closest_feature(np.array([[2.0, 2.0], [2.0, 0.5], [0.5, 0.5]]))
    np.testing.assert_allclose(closest, [[1, 1], [1, 0.5], [0.5, 0.5]])
    np.testing.assert_allclose(rho, [math.sqrt(2), np.inf, np.inf])


@given(st.lists(obstacles, max_size=6), st.lists(points, min_size=1, max_size=8))
def test_all_obstacles_at_once_are_each_obstacle(obs, pts) -> None:
    """ObstacleArrays.closest_features: each obstacle's closest_feature, bit for bit."""
    pts = np.asarray(pts + [o.center for o in obs if isinstance(o, Circle)] + [o.min for o in obs if isinstance(o, Box)])
    closest, rho = obstacle_arrays(tuple(obs)).closest_features(pts)
    assert closest.shape == (len(obs), len(pts), 2) and rho.shape == (len(obs), len(pts))
    for k, o in enumerate(obs):
        want_closest, want_rho = o.closest_feature(pts)
        assert closest[k].tobytes() == want_closest.tobytes() and rho[k].tobytes() == want_rho.tobytes()
