"""The HTML report of a version-2 plan: the whole arm in 3-D among obstacles with heights.

:func:`write_arm_report` writes one self-contained page (no network when opened, also from
``file://``): Drake's Meshcat scene of the version-2 URDF's arm (base column, links 1 and 2,
quill) animated along the certified trajectory among the obstacle prisms at their real heights,
with the planned and executed tool-tip paths and the start and goal; the configuration-space map,
each body's clearance and the joints against time (:mod:`optimization.app.report.arm_figures`); and
tables of the plan, the certificate and the limits (:mod:`optimization.app.report.arm_figures`).

The page reuses the version-1 report's machinery (:mod:`optimization.app.report`): its CSS and the
script of the animation controls (package data ``optimization/report/static/``), its colours and
mesh helpers, its figure encoding and its frame rate; Meshcat's three.js is inlined by
``Meshcat.StaticHtml`` and shown in an ``<iframe srcdoc>``. Drake is imported only inside the
functions.
"""

from __future__ import annotations

import gc
import html
import itertools
import logging
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from optimization.app.report.arm_figures import (
    BODY_RGB,
    ClearanceSamples,
    certificate_tables,
    clearance_figure,
    clearance_samples,
    configuration_figure,
    elbows_text,
    joint_figure,
    limits_tables,
    plan_tables,
    run_tables,
)
from optimization.app.report.figures import png_base64
from optimization.app.report.page import static_text
from optimization.app.report.scene import ANIMATION_FPS, CDN_RE, quiet_drake
from optimization.app.report.shapes import (
    GOAL_RGB,
    MARGIN_RGBA,
    OBSTACLE_RGB,
    START_RGB,
    TRACE_RGB,
    extruded_mesh,
    path_color,
    path_label,
)
from optimization.core.motion import sample_times
from optimization.core.outcome import Outcome
from scara import Scara
from scara.bodies import MOVING_BODIES, Prism, PrismKind
from tpp.cspace.checker import prisms_of
from tpp.cspace.planner import ArmPlan, tip_points
from tpp.problem.files import write_atomic
from tpp.problem.scenario3d import Scenario3D

__all__ = ["arm_scene_html", "render_arm_html", "write_arm_report"]

logger = logging.getLogger(__name__)

Array = NDArray[np.float64]

_TABLE_RGB = (0.93, 0.93, 0.9)
_BASE_RGB = (0.6, 0.6, 0.62)


def write_arm_report(
    scenario: Scenario3D,
    plan: ArmPlan,
    optimized: Outcome | None,
    robot: Scara,
    path: str | os.PathLike[str],
    doc: dict[str, Any],
) -> Path:
    """Write the report of a version-2 plan as one self-contained HTML file, atomically.

    Parameters
    ----------
    scenario : Scenario3D
    plan : ArmPlan
        A successful plan (``status`` OK); its ``space`` gives the configuration-space figure.
    optimized : Outcome or None
        The certified trajectory; None for a path-only report (the arm shown at the start).
    robot : Scara
    path : path-like
        Target file; its directory must exist. Written with :func:`tpp.problem.files.write_atomic`, so
        it either keeps its old content or holds the whole report.
    doc : dict
        The version-2 result document (:func:`optimization.result.arm.arm_result_document`):
        its metrics, solver block and timing are tabled.

    Returns
    -------
    Path
        The absolute path written.

    Raises
    ------
    OSError
        If the directory does not exist or is not writable (nothing is left behind).
    """
    return write_atomic(path, render_arm_html(scenario, plan, optimized, robot, doc))


def render_arm_html(
    scenario: Scenario3D,
    plan: ArmPlan,
    optimized: Outcome | None,
    robot: Scara,
    doc: dict[str, Any],
) -> str:
    """Return the report page as a string (what :func:`write_arm_report` writes)."""
    if plan.q.shape[0] == 0:
        raise ValueError("plan: a report needs a planned path (the plan has no waypoints)")
    prisms = prisms_of(scenario)
    scene = arm_scene_html(scenario, plan, optimized, robot)
    figures = []
    if plan.space is not None:
        figures.append(
            (
                "configuration space with the planned joint path and the trajectory",
                png_base64(configuration_figure(plan, optimized)),
            )
        )
    samples = None
    if optimized is not None:
        samples = clearance_samples(optimized, robot, prisms, scenario.safety_margin_m)
        if prisms:
            clear_png = png_base64(clearance_figure(samples, optimized))
            figures.append(("clearance per body against time", clear_png))
        figures.append(("joints against time", png_base64(joint_figure(optimized))))
    return _page(scenario, plan, optimized, doc, scene, figures, samples)


# -- the 3D view ----------------------------------------------------------------------------


def arm_scene_html(
    scenario: Scenario3D, plan: ArmPlan, optimized: Outcome | None, robot: Scara
) -> str:
    """Return Meshcat's static HTML of the arm among the obstacle prisms, animated.

    The arm is the version-2 URDF's (:func:`scara.urdf.urdf_text_3d`) in Drake's
    ``MeshcatVisualizer``, recorded at :data:`optimization.app.report.scene.ANIMATION_FPS` along
    ``optimized.certified_motion`` (at ``plan.q[0]`` without a trajectory). Scene paths: the arm under
    ``/drake/visualizer/scara3d/<body>``; ``/report/obstacles/obstacle<i>`` (one per prism of
    :func:`tpp.cspace.checker.prisms_of`), ``/report/margins/obstacle<i>``, ``/report/plan``,
    ``/report/tip_path``, ``/report/start``, ``/report/goal``, ``/report/table``.

    A fresh ``Meshcat`` server (localhost, a free port) is made for each call and released
    before returning. The page references nothing on the network: three.js is inlined by
    ``StaticHtml`` and the WebXR controller CDN address is stripped.
    """
    from pydrake.geometry import Meshcat, MeshcatParams

    with quiet_drake():
        meshcat = Meshcat(MeshcatParams(host="localhost", port=None))
    try:
        page = _record_scene(meshcat, scenario, plan, optimized, robot)
    finally:
        # The visualizer and the server are in a reference cycle through pydrake's keep-alive
        # links: collect now so that the server thread stops and its port is free.
        del meshcat
        gc.collect()
    return CDN_RE.sub("", page)


def _add_arm(builder: Any, robot: Scara) -> tuple[Any, Any]:
    """The version-2 arm's plant (base welded to the world) and scene graph, finalized."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import AddMultibodyPlantSceneGraph

    from scara.urdf import default_urdf3d_path, urdf_text_3d

    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=0.0)
    parser = Parser(plant)
    if robot == Scara():
        parser.AddModels(default_urdf3d_path())
    else:
        parser.AddModelsFromString(urdf_text_3d(robot), "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    return plant, scene_graph


def _frames(optimized: Outcome, fps: float) -> tuple[Array, Array]:
    """Animation frame times ``(F,)`` [s] and configurations ``(F, 3)``, the last the goal's."""
    duration = optimized.duration_s
    n = math.ceil(duration * fps - 1e-9)
    times = np.arange(n + 1) / fps
    q = optimized.certified_motion.evaluate(np.minimum(times, duration))[0]
    return times, np.asarray(q, dtype=float)


def _record_scene(
    meshcat: Any,
    scenario: Scenario3D,
    plan: ArmPlan,
    optimized: Outcome | None,
    robot: Scara,
) -> str:
    """Draw the static scene, record the arm along the trajectory, return the static HTML."""
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams
    from pydrake.systems.framework import DiagramBuilder

    builder = DiagramBuilder()
    plant, scene_graph = _add_arm(builder, robot)
    params = MeshcatVisualizerParams()
    params.publish_period = 1.0 / ANIMATION_FPS
    visualizer = MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    vis_context = visualizer.GetMyContextFromRoot(context)

    _draw_static_scene(meshcat, scenario, plan, optimized, robot)
    if optimized is None:
        plant.SetPositions(plant_context, _vec(plan.q[0]))
        visualizer.ForcedPublish(vis_context)
    else:
        times, q = _frames(optimized, ANIMATION_FPS)
        visualizer.StartRecording(False)
        for tk, qk in zip(times, q, strict=True):
            context.SetTime(float(tk))
            plant.SetPositions(plant_context, _vec(qk))
            visualizer.ForcedPublish(vis_context)
        visualizer.StopRecording()
        visualizer.PublishRecording()
    return str(meshcat.StaticHtml())


def _plan_view(prism: Prism) -> Any:
    """The prism's plan-view shape, a shapely polygon [m]."""
    if prism.kind is PrismKind.CIRCLE:
        return shapely.Point(prism.center_m).buffer(prism.radius_m, quad_segs=16)
    return shapely.Polygon(prism.vertices())


def _draw_static_scene(
    meshcat: Any,
    scenario: Scenario3D,
    plan: ArmPlan,
    optimized: Outcome | None,
    robot: Scara,
) -> None:
    """Table, obstacle prisms and their margins, paths, start, goal and the camera."""
    from pydrake.geometry import Box, Rgba, Sphere

    from scara.drake_scene import prism_shapes

    def rgba(rgb: Sequence[float], a: float = 1.0) -> Any:
        return Rgba(rgb[0], rgb[1], rgb[2], a)

    margin = scenario.safety_margin_m
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)

    ox, oy = scenario.map.origin
    map_rect = shapely.box(ox, oy, ox + scenario.map.size[0], oy + scenario.map.size[1])
    base = shapely.Point(0.0, 0.0).buffer(robot.bodies.base.radius_m + 0.05)
    x0, y0, x1, y1 = shapely.union(map_rect, base).bounds
    pad = 0.05
    meshcat.SetObject(
        "/report/table", Box(x1 - x0 + 2 * pad, y1 - y0 + 2 * pad, 0.01), rgba(_TABLE_RGB)
    )
    meshcat.SetTransform("/report/table", _at((x0 + x1) / 2, (y0 + y1) / 2, -0.005))
    ring = np.asarray(map_rect.exterior.coords)
    pts = np.hstack([ring, np.full((ring.shape[0], 1), 0.001)])
    meshcat.SetLine("/report/map", np.asfortranarray(pts.T), 1.0, rgba((0.4, 0.4, 0.4)))

    # Each prism from z = 0 to its height: Drake's own shapes for circles and rectangles (as
    # scara.drake_scene registers them), the exact extrusion for a polygon (non-convex ones too).
    for i, prism in enumerate(prisms_of(scenario)):
        name = f"obstacle{i}"
        h = prism.height_m
        if prism.kind is PrismKind.POLYGON:
            v, f = extruded_mesh(_plan_view(prism), 0.0, h)
            meshcat.SetTriangleMesh(f"/report/obstacles/{name}", v, f, rgba(OBSTACLE_RGB))
        else:
            ((pose, shape),) = prism_shapes(prism)
            meshcat.SetObject(f"/report/obstacles/{name}", shape, rgba(OBSTACLE_RGB))
            meshcat.SetTransform(f"/report/obstacles/{name}", pose)
        # The margin as a see-through shell: the plan view grown by the margin, up to h + margin
        # (it holds every point within the margin of the solid).
        v, f = extruded_mesh(_plan_view(prism).buffer(margin, quad_segs=8), 0.0, h + margin)
        meshcat.SetTriangleMesh(f"/report/margins/{name}", v, f, rgba(MARGIN_RGBA[:3], 0.25))

    # The planned motion (the joint-space polyline, which is what the plan proves free, mapped
    # to the tool tip) and the executed tool-tip path as lines, start and goal as balls.
    planned = tip_points(robot, _densify(plan.q, 0.01))
    meshcat.SetLine(
        "/report/plan", np.asfortranarray(planned.T), 3.0, rgba(path_color(plan.method.value, 0))
    )
    if optimized is not None:
        t = sample_times(optimized.duration_s, 0.01)
        tip = tip_points(robot, optimized.certified_motion.evaluate(t)[0])
        meshcat.SetLine("/report/tip_path", np.asfortranarray(tip.T), 2.0, rgba(TRACE_RGB))
    for name, p, rgb in (("start", scenario.start, START_RGB), ("goal", scenario.goal, GOAL_RGB)):
        meshcat.SetObject(f"/report/{name}", Sphere(0.012), rgba(rgb))
        meshcat.SetTransform(f"/report/{name}", _at(*p))

    # From the front right, above the arm's top: the whole table and the base column.
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    span = max(x1 - x0, y1 - y0)
    top = robot.bodies.base.z_range_m[1]
    meshcat.SetCamera(type(meshcat).PerspectiveCamera(fov=40.0, aspect=2.0))
    meshcat.SetCameraPose(
        [cx + 0.35 * span, cy - 1.05 * span, top + 0.85 * span], [cx, cy, 0.3 * top]
    )


def _densify(q: Array, step: float) -> Array:
    """The joint-space polyline through ``q`` ``(N, 3)`` with no joint step over ``step``."""
    parts = [q[:1]]
    for a, b in itertools.pairwise(q):
        n = max(1, math.ceil(float(np.max(np.abs(b - a))) / step))
        s = (np.arange(1, n + 1) / n)[:, None]
        parts.append(a + s * (b - a))
    return np.vstack(parts)


def _at(x: float, y: float, z: float) -> Any:
    """A pure translation to ``(x, y, z)`` [m]."""
    from pydrake.math import RigidTransform

    return RigidTransform(_vec([x, y, z]))


def _vec(x: Any) -> Any:
    """A float array for pydrake calls (their stubs type arrays loosely)."""
    return np.asarray(x, dtype=float)


# -- the page -------------------------------------------------------------------------------


def _legend(plan: ArmPlan, optimized: Outcome | None) -> str:
    """Colour swatches of what the 3D view draws."""

    def swatch(rgb: Sequence[float], text: str, alpha: float = 1.0) -> str:
        r, g, b = (round(255 * c) for c in rgb[:3])
        return (
            f'<span><i style="background: rgba({r},{g},{b},{alpha})"></i>{html.escape(text)}</span>'
        )

    items = [
        swatch(_BASE_RGB, "base column"),
        *(swatch(BODY_RGB[name], name.replace("link", "link ")) for name in MOVING_BODIES),
        swatch(OBSTACLE_RGB, "obstacle (to its height)"),
        swatch(MARGIN_RGBA, "safety margin", 0.4),
        swatch(path_color(plan.method.value, 0), f"{path_label(plan.method.value)} waypoints"),
    ]
    if optimized is not None:
        items.append(swatch(TRACE_RGB, "executed tool-tip path"))
    items += [swatch(START_RGB, "start"), swatch(GOAL_RGB, "goal")]
    return '<p class="legend">' + "".join(items) + "</p>"


def _page(
    scenario: Scenario3D,
    plan: ArmPlan,
    optimized: Outcome | None,
    doc: dict[str, Any],
    scene: str,
    figures: list[tuple[str, str]],
    samples: ClearanceSamples | None,
) -> str:
    """The page around the scene's HTML and the figures' ``(alt, base64 PNG)``."""
    esc = html.escape
    name = scenario.name or "scenario"
    title = f"{name}: the whole arm ({path_label(plan.method.value)})"
    sub = [
        f"method {path_label(plan.method.value)}",
        f"traverse at z = {plan.tip_z_m:.3f} m",
        f"elbows {elbows_text(plan.elbows)}",
    ]
    if optimized is not None:
        sub.append(f"{optimized.status.value}, duration {optimized.duration_s:.3f} s")
    else:
        sub.append("path only (no trajectory)")
    # In a double-quoted attribute only '&' and '"' must be escaped.
    srcdoc = scene.replace("&", "&amp;").replace('"', "&quot;")
    if optimized is not None:
        controls = (
            '<div id="controls"><button id="play" type="button">Play</button>'
            '<input id="time" type="range" min="0" max="1" step="0.001" value="0">'
            '<span id="time-label"></span></div>'
            f"<script>\n{static_text('controls.js')}</script>"
        )
    else:
        controls = '<p class="sub">Path-only result: the arm is shown at the start.</p>'
    figs = "\n".join(
        f'<figure><img alt="{esc(alt)}" src="data:image/png;base64,{png}"></figure>'
        for alt, png in figures
    )
    tables = plan_tables(plan)
    if optimized is not None:
        tables += certificate_tables(optimized, samples)
        tables += limits_tables(optimized)
    tables += run_tables(plan, optimized, doc)
    body = "\n".join(t for t in tables if t)
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{esc(title)}</title>
<style>
{static_text("report.css")}</style>
</head>
<body>
<h1>{esc(title)}</h1>
<p class="sub">{esc(" · ".join(sub))}</p>
<h2>3D view</h2>
<iframe id="scene" title="3D view" srcdoc="{srcdoc}"></iframe>
{controls}
{_legend(plan, optimized)}
<h2>Figures</h2>
<div class="figs">
{figs}
</div>
<h2>Plan, certificate and limits</h2>
<div class="tables">
{body}
</div>
</body>
</html>
"""
