"""The plane's part of the report (version 1: the tool point in 2-D).

:func:`plane_content` turns a :class:`~optimization.solve.Solution` of a
:class:`~tpp.problem.scenario.Scenario` into the page's content: the 3D view
(:func:`.plane_scene.plane_scene_html`), the map with every path and the joint profiles against
their limits, and the tables (:func:`.plane_tables.plane_tables`). What the view and the map draw
is gathered first (:func:`.plane_view.plane_view`).
"""

from __future__ import annotations

import optimization.app.report.shapes as shapes
from optimization.result import result_document
from optimization.solve import Solution
from scara import Scara

from .content import ReportContent, Scene, Section, Swatch, figure
from .joints import joint_figure, plane_rows
from .plane_map import map_figure
from .plane_scene import plane_scene_html
from .plane_tables import plane_tables
from .plane_view import PlaneView, plane_view

__all__ = ["plane_content"]


def _legend(view: PlaneView) -> tuple[Swatch, ...]:
    """Colour swatches of what the 3D view draws."""
    items = [
        Swatch(shapes.path_color(n, k), f"{shapes.path_label(n)} path")
        for k, n in enumerate(view.paths)
    ]
    if view.trajectory is not None:
        items.append(Swatch(shapes.TRACE_RGB, "executed tool path"))
    items += [
        Swatch(shapes.OBSTACLE_RGB, "obstacle"),
        Swatch(shapes.MARGIN_RGBA, "safety margin", 0.4),
        Swatch(shapes.WORKSPACE_RGB, "reachable workspace"),
        Swatch(shapes.START_RGB, "start"),
        Swatch(shapes.GOAL_RGB, "goal"),
    ]
    if view.corridor is not None:
        items.append(Swatch(shapes.CORRIDOR_RGBA, "corridor", 0.5))
    if view.roadmap is not None:
        items.append(Swatch(shapes.ROADMAP_RGB, "roadmap"))
    return tuple(items)


def plane_content(solution: Solution, robot: Scara) -> ReportContent:
    """The plane report's content (module docstring).

    Raises
    ------
    ReportError
        As :func:`plane_view`.
    """
    view = plane_view(solution, robot)
    doc = result_document(solution, robot=robot)
    label = shapes.path_label(view.primary)
    figures = [figure("map with obstacles, margins, roadmap and paths", map_figure(view))]
    note = ""
    sub = [f"method {label}"]
    outcome = solution.outcome
    if view.trajectory is not None and outcome is not None:
        traj = view.trajectory
        title = f"Joint profiles along the {label} trajectory (dashed: limits)"
        rows = plane_rows(traj, outcome.limits)
        fig = joint_figure(traj.t - traj.t[0], rows, title=title, height_in=10.0, fontsize=7)
        figures.append(figure("joint profiles", fig))
        sub += [f"status {outcome.status.value}", f"duration {outcome.duration_s:.3f} s"]
    else:
        note = "No trajectory: joint profiles are not available for a path-only result."
        sub += [f"status {doc['status']}", "path only (no trajectory)"]
    scene = Scene(
        html=plane_scene_html(view),
        animated=view.motion is not None,
        legend=_legend(view),
        still_note="Path-only result: the robot is shown at the start.",
    )
    return ReportContent(
        title=f"{solution.scenario.name or 'scenario'}: {label}",
        subtitle=tuple(sub),
        scene=scene,
        sections=(
            Section("Figures", tuple(figures), note=note),
            Section("Metrics", tables=tuple(plane_tables(view, solution, doc))),
        ),
    )
