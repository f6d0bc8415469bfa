"""Segments of zero length (a robot standing still between two samples) and segments too short to
square (the squared length underflows to 0) are read as their start: parameter 0, the start's
distance, and no floating-point exception on the way."""

from __future__ import annotations

import numpy as np

import reference
from properties.geometry import segment_distances, segment_origin_distances, shapes

DISC = reference.Circle((7, -3), 1)
BOX = reference.Box((10, 2), (12, 5))
TRIANGLE = reference.Polygon(((20, 0), (24, 0), (20, 3)))


def test_a_zero_length_segment_is_its_start_for_every_kind():
    """(10, 1) is 5 - 1 from the disc, (13, 4) 1 right of the box, (19, 1) 1 left of the triangle."""
    disc, box, tri = shapes([DISC, BOX, TRIANGLE])
    with np.errstate(all="raise"):
        for shape, p, expected in ((disc, [10.0, 1.0], 4.0), (box, [13.0, 4.0], 1.0), (tri, [19.0, 1.0], 1.0)):
            d, f = segment_distances(shape, np.array([p]), np.array([p]))
            assert d.tolist() == [expected] and f.tolist() == [0.0]


def test_a_zero_length_segment_from_the_origin_is_its_start():
    """(3, 4) is 5 from the origin; (-6, 8) is 10."""
    p = np.array([[3.0, 4.0], [-6.0, 8.0]])
    with np.errstate(all="raise"):
        d, f = segment_origin_distances(p, p.copy())
    assert d.tolist() == [5.0, 10.0] and f.tolist() == [0.0, 0.0]


def test_a_segment_whose_squared_length_underflows_is_its_start():
    """(11, 0) is 5 - 1 = 4 from the disc (3-4-5 to (7, -3)), 1e-170 towards the centre:
    (1e-170)**2 is 0 in doubles, so the segment is read as the point (11, 0)."""
    (disc,) = shapes([DISC])
    d, f = segment_distances(disc, np.array([[11.0, 0.0]]), np.array([[11.0, -1e-170]]))
    assert d.tolist() == [4.0] and f.tolist() == [0.0]
