"""An independent check of Problem 1's preconditions (shapely + networkx),
shared by the tests of the built-in scenarios and of the strategies."""

from __future__ import annotations

import networkx as nx
import shapely.geometry as sg

from reference import Box, Circle, Scenario

__all__ = ["assert_valid_start"]


def _shape(o):
    if isinstance(o, Circle):
        return sg.Point(o.center).buffer(o.radius, 256)
    if isinstance(o, Box):
        return sg.box(*o.min, *o.max)
    return sg.Polygon(o.vertices)


def assert_valid_start(s: Scenario) -> None:
    """Agents 2 d_m apart, d_m from obstacles, goals clear, groups connected."""
    p = s.params
    pts = [sg.Point(a.start[:2]) for a in s.agents]
    shapes = [_shape(o) for o in s.obstacles]
    for shape in shapes:
        assert shape.is_valid and shape.area > 0
    for i, a in enumerate(pts):
        for j in range(i + 1, len(pts)):
            assert a.distance(pts[j]) >= p.agent_clearance - 1e-12
        for shape in shapes:
            # the buffered circle is inscribed in the true one: allow its sagitta
            assert shape.distance(a) >= p.safety_distance - 1e-4
            assert shape.distance(sg.Point(s.agents[i].goal)) >= p.safety_distance - 1e-4
    for g in s.group_ids:
        members = [k for k, a in enumerate(s.agents) if a.group == g]
        graph = nx.Graph()
        graph.add_nodes_from(members)
        graph.add_edges_from((i, j) for i in members for j in members
                             if i < j and pts[i].distance(pts[j]) <= p.sensing_radius)
        assert nx.is_connected(graph)
