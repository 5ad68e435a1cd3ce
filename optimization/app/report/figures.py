"""The report's figures, paper-style matplotlib plots: the map and the joint profiles.

Figures are made with :class:`matplotlib.figure.Figure` directly (no pyplot, no global state)
and embedded in the page as base64 PNGs (:func:`png_base64`).
"""

from __future__ import annotations

import base64
import io
import math
from typing import Any

import numpy as np

from tpp.plane.geometry import ObstacleField

from .data import ReportData
from .shapes import (
    CORRIDOR_RGBA,
    GOAL_RGB,
    MARGIN_RGBA,
    OBSTACLE_RGB,
    ROADMAP_RGB,
    START_RGB,
    TRACE_RGB,
    WORKSPACE_RGB,
    path_color,
    path_label,
    polygon_obstacles,
    rings,
    roadmap_points,
    workspace_region,
)

__all__ = ["joint_figure", "map_figure", "png_base64"]

_JOINT_RGB = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05))


def png_base64(fig: Any) -> str:
    """Return ``fig`` as a PNG at 96 dpi, base64-encoded (ASCII) for a ``data:`` URL."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=96)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def map_figure(data: ReportData) -> Any:
    """The map in cm: obstacles, margins, workspace, roadmap, corridor, paths (paper Fig. 7-8)."""
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle as CirclePatch
    from matplotlib.patches import Polygon as PolygonPatch

    cm = 100.0
    scenario = data.scenario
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
    margin_style = {"fc": (*MARGIN_RGBA[:3], 0.25), "ec": MARGIN_RGBA[:3], "lw": 0.6, "ls": "--"}
    for center, radius in zip(field_.centers, field_.radii, strict=True):
        ax.add_patch(CirclePatch(tuple(center * cm), (radius + margin) * cm, **margin_style))
        ax.add_patch(CirclePatch(tuple(center * cm), radius * cm, fc=OBSTACLE_RGB, ec="none"))
    for poly in polygon_obstacles(field_):
        for ring in rings(poly.buffer(margin)):
            ax.add_patch(PolygonPatch(ring * cm, closed=True, **margin_style))
        for ring in rings(poly):
            ax.add_patch(PolygonPatch(ring * cm, closed=True, fc=OBSTACLE_RGB, ec="none"))

    for k, ring in enumerate(rings(workspace_region(data.robot, scenario))):
        ax.plot(*(ring * cm).T, color=WORKSPACE_RGB, lw=1.0, label="workspace" if k == 0 else None)
    if data.corridor is not None:
        for k, (center, radius) in enumerate(zip(*data.corridor, strict=True)):
            ax.add_patch(
                CirclePatch(
                    tuple(center * cm),
                    radius * cm,
                    fc=(*CORRIDOR_RGBA[:3], 0.15),
                    ec=(0.75, 0.55, 0.0),
                    lw=0.4,
                    label="corridor" if k == 0 else None,
                )
            )
    points = roadmap_points(data)
    if points.shape[0]:
        ax.plot(*(points * cm).T, ls="none", marker="s", ms=1.5, color=ROADMAP_RGB, label="roadmap")
    for k, (name, path) in enumerate(data.paths.items()):
        ax.plot(
            *(path * cm).T,
            color=path_color(name, k),
            lw=2.0 if name == data.primary else 1.4,
            marker="o",
            ms=2.5,
            label=f"{path_label(name)} path",
        )
    if data.trajectory is not None:
        ax.plot(
            *(data.trajectory.ee * cm).T, color=TRACE_RGB, lw=0.8, ls=":", label="executed (tool)"
        )
    ax.plot(
        scenario.start[0] * cm,
        scenario.start[1] * cm,
        "o",
        color=START_RGB,
        ms=9,
        mec="k",
        label="start",
    )
    ax.plot(
        scenario.goal[0] * cm,
        scenario.goal[1] * cm,
        "o",
        color=GOAL_RGB,
        ms=9,
        mec="k",
        label="goal",
    )
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)
    return fig


def joint_figure(data: ReportData) -> Any:
    """Joint angle, velocity, acceleration, jerk and torque against time (paper Fig. 13-14)."""
    from matplotlib.figure import Figure

    traj = data.trajectory
    assert traj is not None  # the caller checks
    limits = data.limits
    assert limits is not None  # filled in by ReportData
    deg = 180.0 / math.pi
    rows = (
        ("angle [deg]", traj.q * deg, None),
        ("velocity [deg/s]", traj.qd * deg, np.asarray(limits["velocity"]) * deg),
        ("acceleration [deg/s²]", traj.qdd * deg, np.asarray(limits["acceleration"]) * deg),
        ("jerk [deg/s³]", traj.qddd * deg, np.asarray(limits["jerk"]) * deg),
        ("torque [N m]", traj.tau, np.asarray(limits["torque"])),
    )
    fig = Figure(figsize=(7.2, 10.0), layout="constrained")
    axes = fig.subplots(len(rows), 1, sharex=True)
    t = traj.t - traj.t[0]
    for ax, (label, values, bound) in zip(axes, rows, strict=True):
        for j in range(2):
            ax.plot(t, values[:, j], color=_JOINT_RGB[j], lw=1.2, label=f"joint {j + 1}")
            if bound is not None:
                for sign in (1.0, -1.0):
                    ax.axhline(
                        sign * bound[j],
                        color=_JOINT_RGB[j],
                        lw=0.9,
                        ls="--",
                        label=f"limit {j + 1}" if sign > 0 else None,
                    )
        ax.set_ylabel(label)
        ax.grid(True, lw=0.3, alpha=0.5)
    axes[0].legend(loc="best", fontsize=7, ncols=2)
    axes[1].legend(loc="best", fontsize=7, ncols=2)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"Joint profiles along the {path_label(data.primary)} trajectory (dashed: limits)")
    return fig
