"""The plane's map figure (paper Fig. 7-8): obstacles, margins, workspace, roadmap, corridor,
planners' paths and the executed tool path, in cm.

Made with :class:`matplotlib.figure.Figure` directly (no pyplot, no global state).
"""

from __future__ import annotations

from typing import Any

import optimization.app.report.shapes as shapes
from tpp.plane.geometry import ObstacleField

from .plane_view import PlaneView

__all__ = ["map_figure"]


def map_figure(view: PlaneView) -> Any:
    """The map in cm: obstacles, margins, workspace, roadmap, corridor, paths (paper Fig. 7-8)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    cm = 100.0
    scenario = view.scenario
    margin = scenario.safety_margin_m
    fig = Figure(figsize=(7.6, 5.8), layout="constrained")
    ax = fig.add_subplot()
    ox, oy = scenario.map.origin
    sx, sy = scenario.map.size
    ax.set_xlim(ox * cm, (ox + sx) * cm)
    ax.set_ylim(oy * cm, (oy + sy) * cm)
    ax.set_aspect("equal")
    ax.set_xlabel("x [cm]")
    ax.set_ylabel("y [cm]")
    ax.set_title(f"Map, margin {margin * cm:.3g} cm")
    ax.grid(True, lw=0.3, alpha=0.5)

    field_ = ObstacleField.from_scenario(scenario)
    margin_style = {
        "fc": (*shapes.MARGIN_RGBA[:3], 0.25),
        "ec": shapes.MARGIN_RGBA[:3],
        "lw": 0.6,
        "ls": "--",
    }
    for center, radius in zip(field_.centers, field_.radii, strict=True):
        ax.add_patch(CirclePatch(tuple(center * cm), (radius + margin) * cm, **margin_style))
        ax.add_patch(
            CirclePatch(tuple(center * cm), radius * cm, fc=shapes.OBSTACLE_RGB, ec="none")
        )
    for poly in shapes.polygon_obstacles(field_):
        for ring in shapes.rings(poly.buffer(margin)):
            ax.add_patch(PolygonPatch(ring * cm, closed=True, **margin_style))
        for ring in shapes.rings(poly):
            ax.add_patch(PolygonPatch(ring * cm, closed=True, fc=shapes.OBSTACLE_RGB, ec="none"))

    for k, ring in enumerate(shapes.rings(shapes.workspace_region(view.robot, scenario))):
        ax.plot(
            *(ring * cm).T,
            color=shapes.WORKSPACE_RGB,
            lw=1.0,
            label="workspace" if k == 0 else None,
        )
    if view.corridor is not None:
        for k, (center, radius) in enumerate(zip(*view.corridor, strict=True)):
            ax.add_patch(
                CirclePatch(
                    tuple(center * cm),
                    radius * cm,
                    fc=(*shapes.CORRIDOR_RGBA[:3], 0.15),
                    ec=(0.75, 0.55, 0.0),
                    lw=0.4,
                    label="corridor" if k == 0 else None,
                )
            )
    points = shapes.roadmap_points(scenario, view.roadmap)
    if points.shape[0]:
        ax.plot(
            *(points * cm).T,
            ls="none",
            marker="s",
            ms=1.5,
            color=shapes.ROADMAP_RGB,
            label="roadmap",
        )
    for k, (name, path) in enumerate(view.paths.items()):
        ax.plot(
            *(path * cm).T,
            color=shapes.path_color(name, k),
            lw=2.0 if name == view.primary else 1.4,
            marker="o",
            ms=2.5,
            label=f"{shapes.path_label(name)} path",
        )
    if view.trajectory is not None:
        ax.plot(
            *(view.trajectory.ee * cm).T,
            color=shapes.TRACE_RGB,
            lw=0.8,
            ls=":",
            label="executed (tool)",
        )
    for name, p, rgb in (
        ("start", scenario.start, shapes.START_RGB),
        ("goal", scenario.goal, shapes.GOAL_RGB),
    ):
        ax.plot(p[0] * cm, p[1] * cm, "o", color=rgb, ms=9, mec="k", label=name)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    return fig
