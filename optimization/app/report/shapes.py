"""Geometry and colours shared by every report's 3D view and figures.

Shapes are shapely geometries in metres on the map's plane; meshes are Drake's layout (vertices
``(3, V)``, faces ``(3, F)``, Fortran order). Colours are ``(r, g, b)`` or ``(r, g, b, a)`` in
``[0, 1]``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from scara import Scara, fk
from scara.bodies import Prism, PrismKind
from tpp.core.grid import Grid
from tpp.plane.geometry import ObstacleField
from tpp.problem.scene import Scene

__all__ = [
    "BASE_RGB",
    "BODY_RGB",
    "CORRIDOR_RGBA",
    "GOAL_RGB",
    "JOINT_RGB",
    "MARGIN_RGBA",
    "OBSTACLE_RGB",
    "PATH_COLORS",
    "ROADMAP_RGB",
    "START_RGB",
    "STATION_RGB",
    "TABLE_RGB",
    "TRACE_RGB",
    "WORKSPACE_RGB",
    "extruded_mesh",
    "flat_mesh",
    "map_box",
    "path_color",
    "path_label",
    "plan_view",
    "polygon_obstacles",
    "ribbon",
    "rings",
    "roadmap_points",
    "workspace_region",
]

#: Colours (r, g, b) of the planners' paths, as in the paper's figures.
PATH_COLORS: Mapping[str, tuple[float, float, float]] = {
    "tpp": (0.85, 0.0, 0.85),
    "tpp-star": (0.0, 0.62, 0.0),
    "prm": (0.0, 0.35, 1.0),
}
_OTHER_COLORS = (
    (0.95, 0.5, 0.0),
    (0.55, 0.3, 0.1),
    (0.0, 0.65, 0.7),
    (0.5, 0.5, 0.0),
    (0.6, 0.2, 0.8),
    (0.9, 0.3, 0.6),
    (0.3, 0.7, 0.3),
    (0.4, 0.4, 0.9),
)
OBSTACLE_RGB = (0.22, 0.24, 0.28)
MARGIN_RGBA = (0.9, 0.25, 0.2, 0.28)
CORRIDOR_RGBA = (1.0, 0.8, 0.1, 0.35)
ROADMAP_RGB = (0.3, 0.3, 0.3)
WORKSPACE_RGB = (0.15, 0.3, 0.55)
TRACE_RGB = (0.05, 0.05, 0.05)
START_RGB = (0.1, 0.85, 0.1)
GOAL_RGB = (0.9, 0.1, 0.1)
TABLE_RGB = (0.93, 0.93, 0.9)
BASE_RGB = (0.6, 0.6, 0.62)
#: Colours of the moving bodies, those of their URDF materials (link 1 blue, link 2 orange,
#: quill dark grey).
BODY_RGB: Mapping[str, tuple[float, float, float]] = {
    "link1": (0.2, 0.4, 0.8),
    "link2": (0.95, 0.55, 0.1),
    "quill": (0.2, 0.2, 0.2),
}
#: Line colours of joints 1, 2 and 3 in the figures.
JOINT_RGB = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17))
#: Colours of a cycle's station markers, in the cycle's order (repeated past the fifth).
STATION_RGB = (START_RGB, GOAL_RGB, (0.2, 0.35, 0.9), (0.85, 0.6, 0.0), (0.6, 0.2, 0.7))


def map_box(scenario: Scene) -> Any:
    """The map rectangle, a shapely polygon [m]."""
    ox, oy = scenario.map.origin
    return shapely.box(ox, oy, ox + scenario.map.size[0], oy + scenario.map.size[1])


def workspace_region(robot: Scara, scenario: Scene) -> Any:
    """Return the reachable workspace clipped to the map rectangle, a shapely geometry.

    The workspace is the forward-kinematics image of the joint box on either elbow branch: for
    each branch the image of the box's boundary encloses the image of the box (the map is
    one-to-one on a branch), so the region is the union of two polygons.
    """
    lo, hi = robot.q_lower(), robot.q_upper()
    parts = []
    for a2, b2 in ((max(lo[1], 0.0), hi[1]), (lo[1], min(hi[1], 0.0))):
        if b2 - a2 <= 1e-9:
            continue
        n1 = max(int(math.degrees(hi[0] - lo[0])), 2)
        n2 = max(int(math.degrees(b2 - a2)), 2)
        t1 = np.linspace(lo[0], hi[0], n1)
        t2 = np.linspace(a2, b2, n2)
        loop = np.concatenate(
            [
                np.stack([t1, np.full(n1, a2)], axis=1),
                np.stack([np.full(n2, hi[0]), t2], axis=1),
                np.stack([t1[::-1], np.full(n1, b2)], axis=1),
                np.stack([np.full(n2, lo[0]), t2[::-1]], axis=1),
            ]
        )
        parts.append(shapely.make_valid(shapely.Polygon(fk(robot, loop))))
    region = shapely.union_all(parts) if parts else shapely.Polygon()
    return shapely.intersection(region, map_box(scenario))


def rings(geom: Any) -> list[NDArray[np.float64]]:
    """Closed rings (exteriors and holes) of every polygon in ``geom``, each ``(M, 2)``."""
    rings = []
    for poly in shapely.get_parts(geom):
        if not isinstance(poly, shapely.Polygon) or poly.is_empty:
            continue
        rings.append(np.asarray(poly.exterior.coords))
        rings.extend(np.asarray(r.coords) for r in poly.interiors)
    return rings


def polygon_obstacles(field_: ObstacleField) -> list[Any]:
    """Rectangles, polygons and map-image pixel blocks as shapely polygons."""
    polys = [shapely.Polygon(v) for v in field_.shape_vertices]
    if field_.image_polygons is not None:
        polys.extend(shapely.get_parts(field_.image_polygons))
    return polys


def _triangles(geom: Any) -> NDArray[np.float64]:
    """Triangulate a (multi)polygon, holes kept: ``(M, 3, 2)`` corner coordinates."""
    tris = shapely.get_parts(shapely.constrained_delaunay_triangles(geom))
    if tris.size == 0:
        return np.zeros((0, 3, 2))
    coords = shapely.get_coordinates(tris).reshape(-1, 4, 2)
    return coords[:, :3, :]


def flat_mesh(geom: Any, z: float) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """A flat triangle mesh of ``geom`` at height ``z``: vertices ``(3, V)``, faces ``(3, F)``."""
    tri = _triangles(geom)
    v = np.concatenate([tri.reshape(-1, 2), np.full((tri.shape[0] * 3, 1), z)], axis=1)
    faces = np.arange(v.shape[0], dtype=np.int32).reshape(-1, 3)
    return np.asfortranarray(v.T), np.asfortranarray(faces.T)


def extruded_mesh(geom: Any, z0: float, z1: float) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """A closed prism over ``geom`` from ``z0`` to ``z1``: vertices ``(3, V)``, faces ``(3, F)``.

    Every triangle has its own vertices so that three.js shades the faces flat.
    """
    tri = _triangles(geom)
    caps = [np.concatenate([tri, np.full((*tri.shape[:2], 1), z)], axis=2) for z in (z0, z1)]
    walls = []
    for ring in rings(geom):
        a, b = ring[:-1], ring[1:]
        za, zb = np.full((a.shape[0], 1), z0), np.full((a.shape[0], 1), z1)
        a0, b0 = np.hstack([a, za]), np.hstack([b, za])
        a1, b1 = np.hstack([a, zb]), np.hstack([b, zb])
        walls.append(np.stack([a0, b0, b1], axis=1))
        walls.append(np.stack([a0, b1, a1], axis=1))
    corners = np.concatenate([*caps, *walls], axis=0) if walls else np.concatenate(caps)
    v = corners.reshape(-1, 3)
    faces = np.arange(v.shape[0], dtype=np.int32).reshape(-1, 3)
    return np.asfortranarray(v.T), np.asfortranarray(faces.T)


def ribbon(points: NDArray[np.float64], width_m: float) -> Any:
    """A polyline ``(N, 2)`` thickened to ``width_m``; a dot for a single point.

    The line is first simplified to 0.05 mm: a 1 ms trajectory has thousands of collinear-ish
    samples that would make a mesh a hundred times larger for no visible difference.
    """
    geom = shapely.LineString(points) if points.shape[0] > 1 else shapely.Point(points[0])
    return shapely.simplify(geom, 5e-5).buffer(width_m / 2, quad_segs=4)


def plan_view(prism: Prism) -> Any:
    """A prism's plan-view shape, a shapely polygon [m]."""
    if prism.kind is PrismKind.CIRCLE:
        return shapely.Point(prism.center_m).buffer(prism.radius_m, quad_segs=16)
    return shapely.Polygon(prism.vertices())


def roadmap_points(scenario: Scene, roadmap: NDArray[np.bool_] | None) -> NDArray[np.float64]:
    """Centres ``(M, 2)`` [m] of the roadmap cells on ``scenario.map``'s grid.

    Row 0 of ``roadmap`` is at the *bottom* (smallest y): cell ``(r, c)`` has its centre at
    ``x = origin_x + (c + 0.5) res``, ``y = origin_y + (r + 0.5) res``.
    """
    if roadmap is None:
        return np.zeros((0, 2))
    return Grid.from_map(scenario.map).cell_to_world(np.argwhere(roadmap))


def path_color(name: str, index: int) -> tuple[float, float, float]:
    """Colour of the path ``name``, the ``index``-th drawn: the paper's, else a fallback cycle."""
    return PATH_COLORS.get(name.lower(), _OTHER_COLORS[index % len(_OTHER_COLORS)])


def path_label(name: str) -> str:
    """Display name of a method: ``"tpp-star"`` -> ``"TPP*"``; unknown names as given."""
    return {"tpp": "TPP", "tpp-star": "TPP*", "prm": "PRM"}.get(name.lower(), name)
