"""The 3D view: Drake's Meshcat scene of the map and the robot animated along the trajectory.

:func:`meshcat_scene_html` returns Meshcat's static HTML (three.js inlined by
``Meshcat.StaticHtml``), which the page shows in an ``<iframe srcdoc>``. Drake is imported only
inside the functions, so importing the package stays cheap.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import math
import re
from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from scara import ik_path
from tpp.plane.geometry import ObstacleField

from .data import ReportData, ReportTrajectory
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

__all__ = ["ANIMATION_FPS", "ARM_OPACITY", "OBSTACLE_HEIGHT_M", "meshcat_scene_html"]

logger = logging.getLogger(__name__)

#: Height of the obstacle solids on the table [m]; paths are drawn just above them.
OBSTACLE_HEIGHT_M = 0.20
#: Opacity of links 1 and 2 in the 3D view (see-through, so the paths under them show).
ARM_OPACITY = 0.6
#: Frame rate of the recorded animation [1/s].
ANIMATION_FPS = 30.0
_TABLE_RGB = (0.93, 0.93, 0.9)
# Meshcat's WebXR controller models load from a CDN; only used in a VR session, stripped here.
CDN_RE = re.compile(r"""https?://cdn\.[^"'`\s]*""")


@contextlib.contextmanager
def quiet_drake() -> Iterator[None]:
    """Silence Drake's INFO line "Meshcat listening for connections at ..."."""
    drake_logger = logging.getLogger("drake")
    level = drake_logger.level
    drake_logger.setLevel(max(level, logging.WARNING))
    try:
        yield
    finally:
        drake_logger.setLevel(level)


def meshcat_scene_html(data: ReportData) -> str:
    """Return Meshcat's static HTML of the scene, the robot animated along the trajectory.

    A fresh ``Meshcat`` server (localhost, a free port) is made for each call and released
    before returning, so repeated reports in one process do not accumulate servers. The page
    references nothing on the network: three.js is inlined by ``StaticHtml`` and the WebXR
    controller CDN address is stripped.
    """
    from pydrake.geometry import Meshcat, MeshcatParams

    with quiet_drake():
        meshcat = Meshcat(MeshcatParams(host="localhost", port=None))
    try:
        page = _record_scene(meshcat, data)
    finally:
        # The diagram's visualizer shares the server; pydrake's keep-alive links put the two
        # in a reference cycle, which only the cycle collector frees. Collect now, so that the
        # server thread stops and its port is free when this returns.
        del meshcat
        gc.collect()
    return CDN_RE.sub("", page)


def _record_scene(meshcat: Any, data: ReportData) -> str:
    """Draw the scene, record the robot along the trajectory, return the static HTML."""
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
    from pydrake.systems.framework import DiagramBuilder

    from scara.drake_model import TOOL_FRAME, add_scara

    builder = DiagramBuilder()
    plant, scene_graph = add_scara(builder, data.robot)
    params = MeshcatVisualizerParams()
    params.publish_period = 1.0 / ANIMATION_FPS
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)

    # Lower the quill so that the tool tip runs just above the obstacles' tops.
    tool_z0 = plant.GetFrameByName(TOOL_FRAME).CalcPoseInWorld(plant_context).translation()[2]
    d3 = float(np.clip(tool_z0 - OBSTACLE_HEIGHT_M - 0.01, 0.0, data.robot.d3_max_m))
    path_z = max(tool_z0 - d3 - 0.006, OBSTACLE_HEIGHT_M + 0.002)

    _draw_static_scene(meshcat, data, path_z)
    traj = data.trajectory
    if traj is None:
        plant.SetPositions(plant_context, [*_start_pose(data), d3])
        visualizer.ForcedPublish(vis_context)
    else:
        times, q = _sample_frames(traj, ANIMATION_FPS)
        visualizer.StartRecording(False)
        for tk, qk in zip(times, q, strict=True):
            context.SetTime(float(tk))
            plant.SetPositions(plant_context, [qk[0], qk[1], d3])
            visualizer.ForcedPublish(vis_context)
        visualizer.StopRecording()
        visualizer.PublishRecording()
    # See-through arms so that the paths and the tool under them stay visible from above. The
    # property goes on each geometry's own path: on a parent it would be replayed by StaticHtml
    # before the children exist and have no effect.
    inspector = scene_graph.model_inspector()
    for link in ("link1", "link2"):
        body = plant.GetBodyByName(link)
        frame_id = plant.GetBodyFrameIdOrThrow(body.index())
        for geometry_id in inspector.GetGeometries(frame_id, Role.kIllustration):
            name = inspector.GetName(geometry_id).replace("::", "/")
            model = plant.GetModelInstanceName(body.model_instance())
            path = f"/drake/{params.prefix}/{model}/{link}/{name}"
            meshcat.SetProperty(path, "modulated_opacity", ARM_OPACITY)
    return str(meshcat.StaticHtml())


def _start_pose(data: ReportData) -> NDArray[np.float64]:
    """Joint angles at the start of the primary path (elbow branch of the whole path)."""
    try:
        return ik_path(data.robot, data.paths[data.primary])[0]
    except ValueError:
        logger.warning("the primary path is not reachable on one elbow branch; robot drawn at q=0")
        return np.zeros(2)


def _sample_frames(
    traj: ReportTrajectory, fps: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Animation frame times ``(F,)`` and joint angles ``(F, 2)``, the last at the final pose."""
    t0 = traj.t[0]
    n = math.ceil(traj.duration_s * fps - 1e-9)
    times = np.arange(n + 1) / fps
    ts = np.minimum(t0 + times, traj.t[-1])
    q = np.stack([np.interp(ts, traj.t, traj.q[:, j]) for j in range(2)], axis=1)
    return times, q


def _draw_static_scene(meshcat: Any, data: ReportData, path_z: float) -> None:
    """Table, obstacles, margins, workspace, roadmap, corridor, paths, start, goal, camera."""
    from pydrake.geometry import Box, Cylinder, Rgba, Sphere
    from pydrake.perception import PointCloud

    scenario = data.scenario
    margin = scenario.safety_margin_m
    h = OBSTACLE_HEIGHT_M
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)

    def rgba(rgb: Sequence[float], a: float = 1.0) -> Any:
        return Rgba(rgb[0], rgb[1], rgb[2], a)

    # Table under the map and the robot's base.
    map_rect = map_box(scenario)
    x0, y0, x1, y1 = shapely.union(map_rect, shapely.Point(0, 0).buffer(0.1)).bounds
    pad = 0.05
    meshcat.SetObject(
        "/report/table", Box(x1 - x0 + 2 * pad, y1 - y0 + 2 * pad, 0.01), rgba(_TABLE_RGB)
    )
    meshcat.SetTransform("/report/table", _at((x0 + x1) / 2, (y0 + y1) / 2, -0.005))

    field_ = ObstacleField.from_scenario(scenario)
    for k, (center, radius) in enumerate(zip(field_.centers, field_.radii, strict=True)):
        meshcat.SetObject(f"/report/obstacles/circle{k}", Cylinder(radius, h), rgba(OBSTACLE_RGB))
        meshcat.SetTransform(f"/report/obstacles/circle{k}", _at(center[0], center[1], h / 2))
        meshcat.SetObject(
            f"/report/margins/circle{k}",
            Cylinder(radius + margin, 0.9 * h),
            rgba(*_split(MARGIN_RGBA)),
        )
        meshcat.SetTransform(f"/report/margins/circle{k}", _at(center[0], center[1], 0.45 * h))
    for k, poly in enumerate(polygon_obstacles(field_)):
        v, f = extruded_mesh(poly, 0.0, h)
        meshcat.SetTriangleMesh(f"/report/obstacles/polygon{k}", v, f, rgba(OBSTACLE_RGB))
        v, f = extruded_mesh(poly.buffer(margin), 0.0, 0.9 * h)
        meshcat.SetTriangleMesh(f"/report/margins/polygon{k}", v, f, rgba(*_split(MARGIN_RGBA)))

    # Workspace outline on the table and the map rectangle.
    for k, ring in enumerate(rings(workspace_region(data.robot, scenario))):
        pts = np.hstack([ring, np.full((ring.shape[0], 1), 0.002)])
        meshcat.SetLine(
            f"/report/workspace/ring{k}", np.asfortranarray(pts.T), 2.0, rgba(WORKSPACE_RGB)
        )
    ring = np.asarray(map_rect.exterior.coords)
    pts = np.hstack([ring, np.full((ring.shape[0], 1), 0.001)])
    meshcat.SetLine("/report/workspace/map", np.asfortranarray(pts.T), 1.0, rgba((0.4, 0.4, 0.4)))

    points = roadmap_points(data)
    if points.shape[0]:
        cloud = PointCloud(points.shape[0])  # xyz only
        cloud.mutable_xyzs()[:] = np.vstack([points.T, np.full(points.shape[0], path_z - 0.002)])
        meshcat.SetObject("/report/roadmap", cloud, 0.008, rgba(ROADMAP_RGB))

    if data.corridor is not None:
        centers, radii = data.corridor
        disks = shapely.union_all(shapely.buffer(shapely.points(centers), radii))
        v, f = flat_mesh(disks, path_z - 0.001)
        meshcat.SetTriangleMesh("/report/corridor/area", v, f, rgba(*_split(CORRIDOR_RGBA)))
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

    # Paths as flat ribbons (WebGL draws lines one pixel wide), stacked 0.5 mm apart.
    for k, (name, path) in enumerate(data.paths.items()):
        width = 0.005 if name == data.primary else 0.0035
        v, f = flat_mesh(ribbon(path, width), path_z + 0.0005 * (len(data.paths) - k))
        meshcat.SetTriangleMesh(f"/report/paths/{_safe(name)}", v, f, rgba(path_color(name, k)))
    if data.trajectory is not None:
        v, f = flat_mesh(ribbon(data.trajectory.ee, 0.002), path_z + 0.0005 * (len(data.paths) + 1))
        meshcat.SetTriangleMesh("/report/executed", v, f, rgba(TRACE_RGB))

    for name, p, rgb in (("start", scenario.start, START_RGB), ("goal", scenario.goal, GOAL_RGB)):
        meshcat.SetObject(f"/report/{name}", Sphere(0.01), rgba(rgb))
        meshcat.SetTransform(f"/report/{name}", _at(p[0], p[1], path_z))

    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    span = max(x1 - x0, y1 - y0)
    # A narrow field of view from above the front edge: the whole table, little distortion.
    meshcat.SetCamera(type(meshcat).PerspectiveCamera(fov=40.0, aspect=2.0))
    meshcat.SetCameraPose(
        [cx + 0.15 * span, cy - 0.8 * span, 1.5 * span + 0.2], [cx, cy, OBSTACLE_HEIGHT_M / 2]
    )


def _at(x: float, y: float, z: float) -> Any:
    """A pure translation to ``(x, y, z)`` [m]."""
    from pydrake.math import RigidTransform

    p: Any = np.array([x, y, z], dtype=float)
    return RigidTransform(p)


def _split(rgba: tuple[float, float, float, float]) -> tuple[tuple[float, float, float], float]:
    """``(r, g, b, a)`` as ``((r, g, b), a)``, the arguments of ``rgba(rgb, a)``."""
    return rgba[:3], rgba[3]


def _safe(name: str) -> str:
    """``name`` as one Meshcat path element: anything but letters, digits, ``_-`` to ``_``."""
    return re.sub(r"[^A-Za-z0-9_-]", "_", name)
