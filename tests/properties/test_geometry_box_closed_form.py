"""Points to boxes by the closed form: the distance to the clipped point, to the last digit."""

from __future__ import annotations

import reference
from properties.geometry import point_distances, shapes

BOX = reference.Box((10, 2), (12, 5))


def test_a_point_level_with_a_box_side_is_exactly_its_offset_from_the_side():
    """Left of x = 10 with 2 <= y <= 5 the clipped point is (10, y): the distance is the one rounding of 10 - x."""
    (box,) = shapes([BOX])
    xs = [7.2, 6.8, 5.7, 5.3]
    d = point_distances(box, [[x, 3.5] for x in xs])
    assert d.tolist() == [10.0 - x for x in xs]

