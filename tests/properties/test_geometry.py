"""Obstacle geometry of the properties: shapes read from the scenario, distances from points and
segments, with values worked out by hand (3-4-5 triangles, obstacles away from the origin)."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

import reference
from properties.errors import PropertyError
from properties.geometry import point_distances, segment_distances, segment_origin_distances, shapes

DISC = reference.Circle((7, -3), 1)  # integer data, as a scenario file may give it
BOX = reference.Box((10, 2), (12, 5))
TRIANGLE = reference.Polygon(((20, 0), (24, 0), (20, 3)))


def test_shapes_keep_the_index_kind_and_data_of_each_obstacle():
    disc, box, tri = shapes([DISC, BOX, TRIANGLE])
    assert (disc.index, disc.kind, disc.radius) == (0, "circle", 1.0) and disc.center.tolist() == [7.0, -3.0]
    assert (box.index, box.kind) == (1, "box") and [b.tolist() for b in box.bounds] == [[10.0, 2.0], [12.0, 5.0]]
    assert (tri.index, tri.kind) == (2, "polygon") and tri.geometry.area == pytest.approx(6.0)


def test_an_obstacle_of_no_known_kind_is_named():
    with pytest.raises(PropertyError, match=r"obstacles\[1\]: unknown obstacle kind 'cone'"):
        shapes([DISC, SimpleNamespace(kind="cone")])
    with pytest.raises(PropertyError, match=r"obstacles\[0\]: unknown obstacle kind None"):
        shapes([object()])


def test_point_distances_by_kind():
    disc, box, tri = shapes([DISC, BOX, TRIANGLE])
    assert point_distances(disc, [[10.0, 1.0], [7.0, -3.5]]).tolist() == [4.0, 0.0]  # 5 - 1; inside
    # box: 3-4-5 from the corner (12, 5), straight above the top side, inside
    assert point_distances(box, [[15.0, 9.0], [11.0, 7.0], [11.0, 3.0]]).tolist() == [5.0, 2.0, 0.0]
    # triangle: below its bottom side, on a vertex, beyond the hypotenuse 3 x + 4 y = 72 (foot (23.84, 0.12))
    d = point_distances(tri, [[22.0, -2.0], [20.0, 0.0], [26.0, 3.0]])
    assert d[:2].tolist() == [2.0, 0.0] and d[2] == pytest.approx((3 * 26 + 4 * 3 - 72) / 5)
    assert point_distances(tri, [[19.0, 1.0]]).tolist() == [1.0]  # a single point
    for g in (disc, box, tri):
        assert point_distances(g, np.empty((0, 2))).shape == (0,)


def test_segment_distances_and_closest_parameters_by_kind():
    disc, box, tri = shapes([DISC, BOX, TRIANGLE])
    # disc (7, -3) r = 1: a horizontal segment 3 below the centre, closest at its middle; one that ends
    # 5 from the centre (3-4-5) and points away from it; a degenerate one
    a = np.array([[5.0, -6.0], [10.0, 1.0], [7.0, -1.0]])
    b = np.array([[9.0, -6.0], [13.0, 5.0], [7.0, -1.0]])
    d, f = segment_distances(disc, a, b)
    assert d.tolist() == [2.0, 4.0, 1.0] and f.tolist() == [0.5, 0.0, 0.0]
    # box [10, 12] x [2, 5]: a segment of length 1/2 above the top, 1 m away from x = 10 on (f >= 1/4);
    # one crossing the box
    a = np.array([[9.875, 6.0], [9.0, 3.0]])
    b = np.array([[10.375, 6.0], [13.0, 3.0]])
    d, f = segment_distances(box, a, b)
    assert d.tolist() == [1.0, 0.0]
    assert 0.25 <= f[0] <= 1.0 and 0.25 <= f[1] <= 0.75  # any point of the crossing [10, 12] is closest
    # triangle: a vertical segment from (19, -4) to (19, 4), 1 m left of the side x = 20
    d, f = segment_distances(tri, np.array([[19.0, -4.0]]), np.array([[19.0, 4.0]]))
    assert d.tolist() == [1.0] and 0.5 <= f[0] <= 0.875
    # a segment whose closest point is its start: the parameter is 0
    d, f = segment_distances(tri, np.array([[18.0, 1.0]]), np.array([[14.0, 1.0]]))
    assert d.tolist() == [2.0] and f.tolist() == [0.0]
    d, f = segment_distances(tri, np.array([[15.0, 1.0]]), np.array([[18.0, 1.0]]))
    assert d.tolist() == [2.0] and f.tolist() == [1.0]
    for g in (box, tri):
        d, f = segment_distances(g, np.empty((0, 2)), np.empty((0, 2)))
        assert d.shape == f.shape == (0,)


def test_segment_parameter_of_a_short_segment_and_of_a_point():
    box = shapes([BOX])[0]
    # from (12.5, 5.5) to (12.5, 6): 0.5 long, closest to the corner (12, 5) at its start
    d, f = segment_distances(box, np.array([[12.5, 5.25]]), np.array([[12.5, 5.75]]))
    assert d[0] == pytest.approx(math.hypot(0.5, 0.25)) and f.tolist() == [0.0]
    # from (11, 5.75) to (11.5, 5.75) above the top side: every point is 0.75 away
    d, f = segment_distances(box, np.array([[11.0, 5.75], [13.0, 4.0]]), np.array([[11.5, 5.75], [13.0, 4.0]]))
    assert d.tolist() == [0.75, 1.0] and 0.0 <= f[0] <= 1.0 and f[1] == 0.0


def test_segment_origin_distances():
    d, f = segment_origin_distances(np.array([[-3.0, 4.0], [3.0, 4.0], [6.0, 8.0]]),
                                    np.array([[3.0, 4.0], [6.0, 8.0], [6.0, 8.0]]))
    assert d.tolist() == [4.0, 5.0, 10.0] and f.tolist() == [0.5, 0.0, 0.0]
