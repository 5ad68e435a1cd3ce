"""The scene recorder of every report: a headless Meshcat, the robot animated, a static page.

:func:`record_scene` starts a fresh ``Meshcat`` server (localhost, a free port), builds the
robot's plant with the part's ``add_robot``, lets the part draw its static scene and say which
frames to show (:class:`Frames`), records them, and returns ``Meshcat.StaticHtml`` with every CDN
address stripped, releasing the server before it returns. The drawing helpers below (:func:`at`,
:func:`rgba`, :func:`draw_table`, :func:`draw_line`, :func:`draw_ball`, :func:`aim_camera`) are
the shapes both parts put in their scenes. Drake is imported only inside the functions, so
importing the package stays cheap.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import math
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.core.motion import Motion

from .shapes import TABLE_RGB

__all__ = [
    "ANIMATION_FPS",
    "ARM_OPACITY",
    "CDN_RE",
    "Frames",
    "Stage",
    "aim_camera",
    "at",
    "draw_ball",
    "draw_line",
    "draw_table",
    "motion_frames",
    "quiet_drake",
    "record_scene",
    "rgba",
]

Array = NDArray[np.float64]

#: Opacity of see-through links in the 3D view (so that the paths under them show).
ARM_OPACITY = 0.6
#: Frame rate of the recorded animation [1/s].
ANIMATION_FPS = 30.0
#: Meshcat's WebXR controller models load from a CDN; only used in a VR session, stripped here.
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


@dataclass(frozen=True)
class Stage:
    """What a part draws on: the Meshcat server, the robot's plant and its context (for poses)."""

    meshcat: Any
    plant: Any
    plant_context: Any


@dataclass(frozen=True)
class Frames:
    """The robot's positions to show.

    Attributes
    ----------
    positions : (F, P) ndarray
        The plant's positions at each frame (``F = 1`` for a still scene).
    times : (F,) ndarray or None
        Frame times [s] from 0; None: one still pose, not recorded.
    """

    positions: Array
    times: Array | None = None


def motion_frames(motion: Motion, fps: float = ANIMATION_FPS) -> tuple[Array, Array]:
    """Frame times ``(F,)`` [s] every ``1 / fps`` and the motion's joints ``(F, n)`` there; the
    last frame is at or after the end and shows the final pose."""
    duration = motion.duration_s
    n = math.ceil(duration * fps - 1e-9)
    times = np.arange(n + 1) / fps
    q = motion.evaluate(np.minimum(times, duration))[0]
    return times, np.asarray(q, dtype=float)


def record_scene(
    add_robot: Callable[[Any], tuple[Any, Any]],
    draw: Callable[[Stage], Frames],
    *,
    see_through: Sequence[str] = (),
) -> str:
    """Return Meshcat's static HTML of a scene with the robot, recorded at the frames.

    Parameters
    ----------
    add_robot : callable
        ``builder -> (plant, scene_graph)``: adds the robot to a ``DiagramBuilder`` (finalized).
    draw : callable
        ``stage -> frames``: draws the static scene under ``/report`` and returns the frames.
    see_through : sequence of str
        Bodies drawn at :data:`ARM_OPACITY`.

    Returns
    -------
    str
        A page that references nothing on the network: three.js is inlined by ``StaticHtml``
        and the WebXR controller CDN address is stripped.
    """
    from pydrake.geometry import Meshcat, MeshcatParams

    with quiet_drake():
        meshcat = Meshcat(MeshcatParams(host="localhost", port=None))
    try:
        page = _record(meshcat, add_robot, draw, see_through)
    finally:
        # The diagram's visualizer shares the server; pydrake's keep-alive links put the two
        # in a reference cycle, which only the cycle collector frees. Collect now, so that the
        # server thread stops and its port is free when this returns.
        del meshcat
        gc.collect()
    return CDN_RE.sub("", page)


def _record(
    meshcat: Any,
    add_robot: Callable[[Any], tuple[Any, Any]],
    draw: Callable[[Stage], Frames],
    see_through: Sequence[str],
) -> str:
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = add_robot(builder)
    params = MeshcatVisualizerParams()
    params.publish_period = 1.0 / ANIMATION_FPS
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)

    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)
    frames = draw(Stage(meshcat, plant, plant_context))
    if frames.times is None:
        plant.SetPositions(plant_context, _vec(frames.positions[0]))
        visualizer.ForcedPublish(vis_context)
    else:
        visualizer.StartRecording(False)
        for tk, qk in zip(frames.times, frames.positions, strict=True):
            context.SetTime(float(tk))
            plant.SetPositions(plant_context, _vec(qk))
            visualizer.ForcedPublish(vis_context)
        visualizer.StopRecording()
        visualizer.PublishRecording()
    # The property goes on each geometry's own path: on a parent it would be replayed by
    # StaticHtml before the children exist and have no effect.
    inspector = scene_graph.model_inspector()
    for link in see_through:
        body = plant.GetBodyByName(link)
        frame_id = plant.GetBodyFrameIdOrThrow(body.index())
        model = plant.GetModelInstanceName(body.model_instance())
        for geometry_id in inspector.GetGeometries(frame_id, Role.kIllustration):
            name = inspector.GetName(geometry_id).replace("::", "/")
            path = f"/drake/{params.prefix}/{model}/{link}/{name}"
            meshcat.SetProperty(path, "modulated_opacity", ARM_OPACITY)
    return str(meshcat.StaticHtml())


def _vec(x: Any) -> Any:
    """A float array for pydrake calls (their stubs type arrays loosely)."""
    return np.asarray(x, dtype=float)


def at(x: float, y: float, z: float) -> Any:
    """A pure translation to ``(x, y, z)`` [m] (a ``RigidTransform``)."""
    from pydrake.math import RigidTransform

    return RigidTransform(_vec([x, y, z]))


def rgba(rgb: Sequence[float], a: float = 1.0) -> Any:
    """Drake's ``Rgba`` of ``(r, g, b)`` in ``[0, 1]`` and opacity ``a``."""
    from pydrake.geometry import Rgba

    return Rgba(rgb[0], rgb[1], rgb[2], a)


def draw_table(meshcat: Any, bounds: tuple[float, float, float, float], pad_m: float) -> None:
    """A table top 1 cm thick under ``bounds`` ``(x0, y0, x1, y1)`` [m] grown by ``pad_m``,
    its top at ``z = 0``: ``/report/table``."""
    from pydrake.geometry import Box

    x0, y0, x1, y1 = bounds
    box = Box(x1 - x0 + 2 * pad_m, y1 - y0 + 2 * pad_m, 0.01)
    meshcat.SetObject("/report/table", box, rgba(TABLE_RGB))
    meshcat.SetTransform("/report/table", at((x0 + x1) / 2, (y0 + y1) / 2, -0.005))


def draw_line(meshcat: Any, path: str, points: Array, width: float, rgb: Sequence[float]) -> None:
    """A polyline through ``points`` ``(N, 3)`` [m], ``width`` pixels wide, at ``path``."""
    meshcat.SetLine(path, np.asfortranarray(np.asarray(points, dtype=float).T), width, rgba(rgb))


def draw_ball(
    meshcat: Any, path: str, point: Sequence[float], radius_m: float, rgb: Sequence[float]
) -> None:
    """A ball of ``radius_m`` centred at ``point`` ``(x, y, z)`` [m], at ``path``."""
    from pydrake.geometry import Sphere

    meshcat.SetObject(path, Sphere(radius_m), rgba(rgb))
    meshcat.SetTransform(path, at(float(point[0]), float(point[1]), float(point[2])))


def aim_camera(meshcat: Any, eye: Sequence[float], target: Sequence[float]) -> None:
    """A narrow (40 degree) perspective camera at ``eye`` looking at ``target`` [m]: the whole
    table with little distortion."""
    meshcat.SetCamera(type(meshcat).PerspectiveCamera(fov=40.0, aspect=2.0))
    meshcat.SetCameraPose(list(eye), list(target))
