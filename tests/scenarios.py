"""Scenarios and independent geometry shared by the test packages."""

import shapely

from optimization.app.report.synthetic import synthetic_scenario
from tpp.problem.scenario import Circle, Polygon, Rectangle, Scenario


def spec_example() -> Scenario:
    """The example scenario of ``docs/formats.md`` (without its map image)."""
    return synthetic_scenario()


def true_shapes(scenario: Scenario):
    """The obstacles as shapely shapes, written independently of tpp.plane.geometry."""
    shapes = []
    for o in scenario.obstacles:
        if isinstance(o, Circle):
            # Vertices on the circle: the polygon is inside the disk, so distances to it are
            # >= the true ones by at most r (1 - cos(pi / 256)) < 4 um.
            shapes.append(shapely.Point(o.center).buffer(o.radius_m, quad_segs=64))
        elif isinstance(o, Rectangle):
            shapes.append(shapely.Polygon(o.vertices()))
        elif isinstance(o, Polygon):
            shapes.append(shapely.Polygon(o.vertices_m))
    return shapely.union_all(shapes)
