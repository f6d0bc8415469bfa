"""The obstacle geometry reads every number as a double: integer scenario data and extended-precision
(``np.longdouble``) obstacles, points and segments give float64 shapes and distances, worked out by
hand (3-4-5 triangles, obstacles away from the origin).  Where ``np.longdouble`` is ``np.float64``
the extended-precision cases hold trivially."""

from __future__ import annotations

import numpy as np
import pytest
import shapely

import reference
from properties.geometry import point_distances, segment_distances, segment_origin_distances, shapes

DISC = reference.Circle((7, -3), 1)
BOX = reference.Box((10, 2), (12, 5))
TRIANGLE = reference.Polygon(((20, 0), (24, 0), (20, 3)))
TINY = np.longdouble(2) ** -60  # lost when rounded to a double near 10


def extended(rows):
    """``rows`` as np.longdouble, each x coordinate nudged by TINY (below a double's resolution there)."""
    out = np.array(rows, dtype=np.longdouble)
    out[..., 0] += TINY
    return out


def test_integer_centres_and_corners_are_held_as_float_arrays():
    disc, box = shapes([DISC, BOX])
    assert disc.center.dtype == np.float64 and disc.center.tolist() == [7.0, -3.0]
    lo, hi = box.bounds
    assert lo.dtype == hi.dtype == np.float64 and (lo.tolist(), hi.tolist()) == ([10.0, 2.0], [12.0, 5.0])


def test_extended_precision_centre_is_rounded_to_a_double():
    (disc,) = shapes([reference.Circle(extended([7.0, -3.0]), 1)])
    assert disc.center.dtype == np.float64 and disc.center.tolist() == [7.0, -3.0]
    d = point_distances(disc, [[10.0, 1.0]])
    assert d.dtype == np.float64 and d.tolist() == [4.0]


def test_extended_precision_polygon_vertices_are_read_as_doubles():
    """(20, 0), (24, 0), (20, 3): area 6; the point (22, -2) is 2 below the bottom side."""
    (tri,) = shapes([reference.Polygon(extended([(20.0, 0.0), (24.0, 0.0), (20.0, 3.0)]))])
    assert tri.geometry.area == 6.0
    assert point_distances(tri, [[22.0, -2.0]]).tolist() == [2.0]


def test_point_distances_of_extended_precision_points_are_doubles():
    """Disc: 5 - 1 from (10, 1); box: 3-4-5 from the corner (12, 5); triangle: 2 below its bottom side."""
    disc, box, tri = shapes([DISC, BOX, TRIANGLE])
    for shape, point, expected in ((disc, (10.0, 1.0), 4.0), (box, (15.0, 9.0), 5.0), (tri, (22.0, -2.0), 2.0)):
        d = point_distances(shape, extended([point]))
        assert d.dtype == np.float64 and d.tolist() == [expected]


@pytest.mark.parametrize("which", ["start", "end", "both"])
def test_segment_distances_of_extended_precision_segments_are_doubles(which):
    """Disc: a horizontal segment 3 below the centre (2 from the disc, closest at its middle);
    box: a segment crossing it (0); triangle: a vertical segment 1 left of the side x = 20."""
    disc, box, tri = shapes([DISC, BOX, TRIANGLE])
    cases = ((disc, (5.0, -6.0), (9.0, -6.0), 2.0), (box, (9.0, 3.0), (13.0, 3.0), 0.0),
             (tri, (19.0, -4.0), (19.0, 4.0), 1.0))
    for shape, start, end, expected in cases:
        a = extended([start]) if which in ("start", "both") else np.array([start])
        b = extended([end]) if which in ("end", "both") else np.array([end])
        d, f = segment_distances(shape, a, b)
        assert d.dtype == f.dtype == np.float64 and d.tolist() == [expected] and 0.0 <= f[0] <= 1.0
    assert segment_distances(disc, extended([(5.0, -6.0)]), extended([(9.0, -6.0)]))[1].tolist() == [0.5]


def test_box_and_polygon_geometries_are_prepared():
    _, box, tri = shapes([DISC, BOX, TRIANGLE])
    assert shapely.is_prepared(box.geometry) and shapely.is_prepared(tri.geometry)


def test_segment_origin_distances_of_extended_precision_segments_are_doubles():
    """From (-3, 4) to (3, 4): 4 from the origin at the middle; from (3, 4) away to (6, 8): 5 at the start."""
    a, b = extended([(-3.0, 4.0), (3.0, 4.0)]), extended([(3.0, 4.0), (6.0, 8.0)])
    for start, end in ((a, b), (a, b.astype(float)), (a.astype(float), b)):
        d, f = segment_origin_distances(start, end)
        assert d.dtype == f.dtype == np.float64 and d.tolist() == [4.0, 5.0] and f.tolist() == [0.5, 0.0]
