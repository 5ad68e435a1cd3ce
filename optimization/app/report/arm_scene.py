"""The whole arm's 3D view: the version-2 arm among the obstacle prisms at their heights.

:func:`arm_scene_html` draws an :class:`ArmScene` with :func:`.scene.record_scene`: the
version-2 URDF's arm (base column, links 1 and 2, quill) animated along a motion, the obstacle
prisms from the table to their heights with their margins as see-through shells, the planned
joint polyline mapped to the tool tip, the executed tool-tip path, and the start and goal, or a
cycle's stations. A plan and a cycle both supply one directly: a single plan its waypoints and
certified motion, a cycle the legs' waypoints joined and the whole cycle as one motion.

Scene paths: the arm under ``/drake/visualizer/scara3d/<body>``;
``/report/obstacles/obstacle<i>`` (one per prism of :func:`tpp.cspace.checker.prisms_of`),
``/report/margins/obstacle<i>``, ``/report/plan``, ``/report/tip_path``, ``/report/table``,
``/report/map``, and ``/report/start`` and ``/report/goal`` or ``/report/stations/<id>``.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from optimization.core.motion import Motion, sample_times
from scara import Scara
from scara.bodies import PrismKind
from scara.kinematics import tip_points
from tpp.cspace.checker import prisms_of
from tpp.problem.cycle import Station
from tpp.problem.scenario3d import Scenario3D

from .scene import (
    Frames,
    Stage,
    aim_camera,
    draw_ball,
    draw_line,
    draw_table,
    motion_frames,
    record_scene,
    rgba,
)
from .shapes import (
    GOAL_RGB,
    MARGIN_RGBA,
    OBSTACLE_RGB,
    START_RGB,
    STATION_RGB,
    TRACE_RGB,
    extruded_mesh,
    map_box,
    plan_view,
)

__all__ = ["STATION_RADIUS_M", "ArmScene", "arm_scene_html"]

Array = NDArray[np.float64]

#: Radius of the start, goal and station balls [m].
STATION_RADIUS_M = 0.012


@dataclass(frozen=True)
class ArmScene:
    """What the whole arm's 3D view shows.

    Attributes
    ----------
    scenario : Scenario3D
        The map and the obstacle prisms (a cycle's scenario too).
    robot : Scara
    waypoints_q : (N, 3) ndarray
        The planned joint polyline ``[theta1, theta2, d3]`` (a cycle: its legs' joined), drawn
        at the tool tip; the arm stands at its first row without a motion.
    plan_rgb : (r, g, b)
        The planned line's colour.
    motion : Motion or None
        Animated (three joints); None: the arm at rest at ``waypoints_q[0]``.
    stations : tuple of Station
        A cycle's stations, marked in place of the scenario's start and goal; empty: start and
        goal are marked.
    """

    scenario: Scenario3D
    robot: Scara
    waypoints_q: Array
    plan_rgb: tuple[float, float, float]
    motion: Motion | None = None
    stations: tuple[Station, ...] = ()


def arm_scene_html(scene: ArmScene) -> str:
    """Return Meshcat's static HTML of ``scene`` (module docstring), recorded at
    :data:`.scene.ANIMATION_FPS`. Nothing on the page is fetched from the network."""
    return record_scene(lambda builder: _add_arm(builder, scene.robot), lambda s: _draw(s, scene))


def _add_arm(builder: Any, robot: Scara) -> tuple[Any, Any]:
    """The version-2 arm's plant (base welded to the world) and scene graph, finalized."""
    from scara.drake_model import add_scara

    return add_scara(builder, robot, whole_arm=True)


def _draw(stage: Stage, scene: ArmScene) -> Frames:
    _draw_static(stage.meshcat, scene)
    if scene.motion is None:
        return Frames(np.asarray(scene.waypoints_q[:1], dtype=float))
    times, q = motion_frames(scene.motion)
    return Frames(q, times)


def _draw_static(meshcat: Any, scene: ArmScene) -> None:
    """Table, obstacle prisms and their margins, paths, start and goal (or stations), camera."""
    from scara.drake_scene import prism_shapes

    scenario, robot = scene.scenario, scene.robot
    margin = scenario.safety_margin_m
    map_rect = map_box(scenario)
    base = shapely.Point(0.0, 0.0).buffer(robot.bodies.base.radius_m + 0.05)
    x0, y0, x1, y1 = shapely.union(map_rect, base).bounds
    draw_table(meshcat, (x0, y0, x1, y1), 0.05)
    ring = np.asarray(map_rect.exterior.coords)
    draw_line(
        meshcat, "/report/map", np.column_stack([ring, np.full(len(ring), 0.001)]), 1.0, (0.4,) * 3
    )

    # Each prism from z = 0 to its height: Drake's own shapes for circles and rectangles (as
    # scara.drake_scene registers them), the exact extrusion for a polygon (non-convex ones too).
    for i, prism in enumerate(prisms_of(scenario)):
        name = f"obstacle{i}"
        h = prism.height_m
        if prism.kind is PrismKind.POLYGON:
            v, f = extruded_mesh(plan_view(prism), 0.0, h)
            meshcat.SetTriangleMesh(f"/report/obstacles/{name}", v, f, rgba(OBSTACLE_RGB))
        else:
            ((pose, shape),) = prism_shapes(prism)
            meshcat.SetObject(f"/report/obstacles/{name}", shape, rgba(OBSTACLE_RGB))
            meshcat.SetTransform(f"/report/obstacles/{name}", pose)
        # The margin as a see-through shell: the plan view grown by the margin, up to h + margin
        # (it holds every point within the margin of the solid).
        v, f = extruded_mesh(plan_view(prism).buffer(margin, quad_segs=8), 0.0, h + margin)
        meshcat.SetTriangleMesh(f"/report/margins/{name}", v, f, rgba(MARGIN_RGBA[:3], 0.25))

    # The planned motion (the joint-space polyline, which is what the plan proves free, mapped
    # to the tool tip) and the executed tool-tip path as lines, start and goal as balls.
    planned = tip_points(robot, _densify(np.asarray(scene.waypoints_q, dtype=float), 0.01))
    draw_line(meshcat, "/report/plan", planned, 3.0, scene.plan_rgb)
    if scene.motion is not None:
        t = sample_times(scene.motion.duration_s, 0.01)
        tip = tip_points(robot, scene.motion.evaluate(t)[0])
        draw_line(meshcat, "/report/tip_path", tip, 2.0, TRACE_RGB)
    if scene.stations:
        for i, station in enumerate(scene.stations):
            rgb = STATION_RGB[i % len(STATION_RGB)]
            draw_ball(
                meshcat, f"/report/stations/{station.id}", station.point, STATION_RADIUS_M, rgb
            )
    else:
        for name, p, rgb in (
            ("start", scenario.start, START_RGB),
            ("goal", scenario.goal, GOAL_RGB),
        ):
            draw_ball(meshcat, f"/report/{name}", p, STATION_RADIUS_M, rgb)

    # From the front right, above the arm's top: the whole table and the base column.
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    span = max(x1 - x0, y1 - y0)
    top = robot.bodies.base.z_range_m[1]
    aim_camera(
        meshcat, [cx + 0.35 * span, cy - 1.05 * span, top + 0.85 * span], [cx, cy, 0.3 * top]
    )


def _densify(q: Array, step: float) -> Array:
    """The joint-space polyline through ``q`` ``(N, 3)`` with no joint step over ``step``."""
    parts = [q[:1]]
    for a, b in itertools.pairwise(q):
        n = max(1, math.ceil(float(np.max(np.abs(b - a))) / step))
        s = (np.arange(1, n + 1) / n)[:, None]
        parts.append(a + s * (b - a))
    return np.vstack(parts)
