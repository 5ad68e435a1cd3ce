"""The plane's 3D view: the map on a table, the version-1 arm animated along the trajectory.

:func:`plane_scene_html` draws a :class:`~.plane.PlaneView` with :func:`.scene.record_scene`:
the obstacles as solids :data:`OBSTACLE_HEIGHT_M` high with their margins, the reachable
workspace, the roadmap, the corridor, every planner's path as a flat ribbon, the executed tool
path, start and goal, and the arm (links 1 and 2 see-through) with its quill lowered so that the
tool runs just above the obstacles. Scene paths: ``/report/obstacles/circle<k>`` and
``polygon<k>``, ``/report/margins/...``, ``/report/workspace``, ``/report/roadmap``,
``/report/corridor``, ``/report/paths/<name>``, ``/report/executed``, ``/report/start``,
``/report/goal``, ``/report/table``; the arm under ``/drake/visualizer/scara``.
"""

from __future__ import annotations

import logging
import re
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from scara import ik_path
from tpp.plane.geometry import ObstacleField

from .plane_view import PlaneView
from .scene import (
    Frames,
    Stage,
    aim_camera,
    at,
    draw_ball,
    draw_table,
    motion_frames,
    record_scene,
    rgba,
)
from .shapes import (
    CORRIDOR_RGBA,
    GOAL_RGB,
    MARGIN_RGBA,
    OBSTACLE_RGB,
    ROADMAP_RGB,
    START_RGB,
    TRACE_RGB,
    WORKSPACE_RGB,
    extruded_mesh,
    flat_mesh,
    map_box,
    path_color,
    polygon_obstacles,
    ribbon,
    rings,
    roadmap_points,
    workspace_region,
)

__all__ = ["OBSTACLE_HEIGHT_M", "plane_scene_html"]

logger = logging.getLogger(__name__)

#: Height of the obstacle solids on the table [m]; paths are drawn just above them.
OBSTACLE_HEIGHT_M = 0.20


def plane_scene_html(view: PlaneView) -> str:
    """Return Meshcat's static HTML of the plane's scene (module docstring), the arm animated
    along the trajectory at :data:`.scene.ANIMATION_FPS`, or at the start of the primary path
    for a path-only result."""
    from scara.drake_model import add_scara

    return record_scene(
        lambda builder: add_scara(builder, view.robot),
        lambda stage: _draw(stage, view),
        see_through=("link1", "link2"),
    )


def _draw(stage: Stage, view: PlaneView) -> Frames:
    """Draw the static scene; the frames of the arm, its quill lowered over the obstacles."""
    from scara.drake_model import TOOL_FRAME

    plant = stage.plant
    tool = plant.GetFrameByName(TOOL_FRAME).CalcPoseInWorld(stage.plant_context)
    tool_z0 = float(tool.translation()[2])
    d3 = float(np.clip(tool_z0 - OBSTACLE_HEIGHT_M - 0.01, 0.0, view.robot.d3_max_m))
    path_z = max(tool_z0 - d3 - 0.006, OBSTACLE_HEIGHT_M + 0.002)
    _draw_static(stage.meshcat, view, path_z)
    if view.motion is None:
        return Frames(np.array([[*_start_pose(view), d3]]))
    times, q = motion_frames(view.motion)
    return Frames(np.column_stack([q, np.full(q.shape[0], d3)]), times)


def _start_pose(view: PlaneView) -> NDArray[np.float64]:
    """Joint angles at the start of the primary path (elbow branch of the whole path)."""
    try:
        return ik_path(view.robot, view.paths[view.primary])[0]
    except ValueError:
        logger.warning("the primary path is not reachable on one elbow branch; robot drawn at q=0")
        return np.zeros(2)


def _flat(meshcat: Any, path: str, geom: Any, z: float, rgb: Any, alpha: float = 1.0) -> None:
    v, f = flat_mesh(geom, z)
    meshcat.SetTriangleMesh(path, v, f, rgba(rgb, alpha))


def _draw_static(meshcat: Any, view: PlaneView, path_z: float) -> None:
    """Table, obstacles, margins, workspace, roadmap, corridor, paths, start, goal, camera."""
    from pydrake.geometry import Cylinder
    from pydrake.perception import PointCloud

    scenario = view.scenario
    margin = scenario.safety_margin_m
    h = OBSTACLE_HEIGHT_M
    map_rect = map_box(scenario)
    x0, y0, x1, y1 = shapely.union(map_rect, shapely.Point(0, 0).buffer(0.1)).bounds
    draw_table(meshcat, (x0, y0, x1, y1), 0.05)

    field_ = ObstacleField.from_scenario(scenario)
    margin_rgba = rgba(MARGIN_RGBA[:3], MARGIN_RGBA[3])
    for k, (center, radius) in enumerate(zip(field_.centers, field_.radii, strict=True)):
        meshcat.SetObject(f"/report/obstacles/circle{k}", Cylinder(radius, h), rgba(OBSTACLE_RGB))
        meshcat.SetTransform(f"/report/obstacles/circle{k}", at(center[0], center[1], h / 2))
        meshcat.SetObject(
            f"/report/margins/circle{k}", Cylinder(radius + margin, 0.9 * h), margin_rgba
        )
        meshcat.SetTransform(f"/report/margins/circle{k}", at(center[0], center[1], 0.45 * h))
    for k, poly in enumerate(polygon_obstacles(field_)):
        v, f = extruded_mesh(poly, 0.0, h)
        meshcat.SetTriangleMesh(f"/report/obstacles/polygon{k}", v, f, rgba(OBSTACLE_RGB))
        v, f = extruded_mesh(poly.buffer(margin), 0.0, 0.9 * h)
        meshcat.SetTriangleMesh(f"/report/margins/polygon{k}", v, f, margin_rgba)

    # Workspace outline on the table and the map rectangle.
    for k, ring in enumerate(rings(workspace_region(view.robot, scenario))):
        pts = np.hstack([ring, np.full((ring.shape[0], 1), 0.002)])
        meshcat.SetLine(
            f"/report/workspace/ring{k}", np.asfortranarray(pts.T), 2.0, rgba(WORKSPACE_RGB)
        )
    ring = np.asarray(map_rect.exterior.coords)
    pts = np.hstack([ring, np.full((ring.shape[0], 1), 0.001)])
    meshcat.SetLine("/report/workspace/map", np.asfortranarray(pts.T), 1.0, rgba((0.4, 0.4, 0.4)))

    points = roadmap_points(scenario, view.roadmap)
    if points.shape[0]:
        cloud = PointCloud(points.shape[0])  # xyz only
        cloud.mutable_xyzs()[:] = np.vstack([points.T, np.full(points.shape[0], path_z - 0.002)])
        meshcat.SetObject("/report/roadmap", cloud, 0.008, rgba(ROADMAP_RGB))

    if view.corridor is not None:
        _draw_corridor(meshcat, view.corridor, path_z)

    # Paths as flat ribbons (WebGL draws lines one pixel wide), stacked 0.5 mm apart.
    n = len(view.paths)
    for k, (name, path) in enumerate(view.paths.items()):
        width = 0.005 if name == view.primary else 0.0035
        z = path_z + 0.0005 * (n - k)
        _flat(meshcat, f"/report/paths/{_safe(name)}", ribbon(path, width), z, path_color(name, k))
    if view.trajectory is not None:
        z = path_z + 0.0005 * (n + 1)
        _flat(meshcat, "/report/executed", ribbon(view.trajectory.ee, 0.002), z, TRACE_RGB)

    for name, p, rgb in (("start", scenario.start, START_RGB), ("goal", scenario.goal, GOAL_RGB)):
        draw_ball(meshcat, f"/report/{name}", (p[0], p[1], path_z), 0.01, rgb)

    # From above the front edge.
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    span = max(x1 - x0, y1 - y0)
    aim_camera(meshcat, [cx + 0.15 * span, cy - 0.8 * span, 1.5 * span + 0.2], [cx, cy, h / 2])


def _draw_corridor(
    meshcat: Any, corridor: tuple[NDArray[np.float64], NDArray[np.float64]], path_z: float
) -> None:
    """The corridor's disks as one flat area, their rims as line segments."""
    centers, radii = corridor
    disks = shapely.union_all(shapely.buffer(shapely.points(centers), radii))
    _flat(
        meshcat, "/report/corridor/area", disks, path_z - 0.001, CORRIDOR_RGBA[:3], CORRIDOR_RGBA[3]
    )
    angles = np.linspace(0.0, 2.0 * np.pi, 33)
    circ = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    rims = centers[:, None, :] + radii[:, None, None] * circ[None, :, :]  # (K, 33, 2)
    start = rims[:, :-1].reshape(-1, 2)
    end = rims[:, 1:].reshape(-1, 2)
    zc = np.full((start.shape[0], 1), path_z - 0.0008)
    meshcat.SetLineSegments(
        "/report/corridor/rims",
        np.asfortranarray(np.hstack([start, zc]).T),
        np.asfortranarray(np.hstack([end, zc]).T),
        1.0,
        rgba((0.75, 0.55, 0.0)),
    )


def _safe(name: str) -> str:
    """``name`` as one Meshcat path element: anything but letters, digits, ``_-`` to ``_``."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name)
