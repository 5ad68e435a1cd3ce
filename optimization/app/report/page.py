"""The HTML page: tables, legend and layout around the 3D view and the figures.

:func:`render_html` assembles the page; :func:`write_report` writes it atomically. The page's
CSS and the script of the animation controls are package data files (``static/``).
"""

from __future__ import annotations

import functools
import html
import os
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from scara import mechanical_energy_j
from tpp.problem.files import write_atomic

from .data import ReportData
from .figures import joint_figure, map_figure, png_base64
from .scene import meshcat_scene_html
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
)

__all__ = ["render_html", "write_report"]


def write_report(data: ReportData, path: str | os.PathLike[str]) -> Path:
    """Write ``data`` as one self-contained HTML file at ``path``, atomically.

    The page is written with :func:`tpp.problem.files.write_atomic`: to a temporary file beside
    ``path``, then moved over it with :func:`os.replace`, so ``path`` either keeps its old
    content or holds the whole report.

    Parameters
    ----------
    data : ReportData
    path : path-like
        Target file; its directory must exist.

    Returns
    -------
    Path
        The absolute path written.

    Raises
    ------
    OSError
        If the directory does not exist or is not writable (nothing is left behind).
    """
    return write_atomic(path, render_html(data))


def render_html(data: ReportData) -> str:
    """Return the report page as a string (what :func:`write_report` writes)."""
    scene = meshcat_scene_html(data)
    map_png = png_base64(map_figure(data))
    joints_png = png_base64(joint_figure(data)) if data.trajectory is not None else None
    return _page(data, scene, map_png, joints_png)


@functools.cache
def static_text(name: str) -> str:
    """The text of the package data file ``static/<name>``, read once per process."""
    return (resources.files("optimization.app.report") / "static" / name).read_text(
        encoding="utf-8"
    )


def table_cell(value: Any) -> str:
    """A table cell: booleans as yes/no, integers as they are, floats to 4 digits, None as -."""
    if value is None:
        return "-"
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        return f"{float(value):.4g}"
    return str(value)


def html_table(title: str, rows: Sequence[Sequence[Any]], header: Sequence[str] = ()) -> str:
    """An HTML table with a caption and an optional header row; ``""`` without rows."""
    if not rows:
        return ""
    esc = html.escape
    head = "".join(f"<th>{esc(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{esc(table_cell(c))}</td>" for c in row) + "</tr>" for row in rows
    )
    thead = f"<thead><tr>{head}</tr></thead>" if header else ""
    return f"<table><caption>{esc(title)}</caption>{thead}<tbody>{body}</tbody></table>"


def _tables(data: ReportData) -> str:
    """Paths, metrics, trajectory peaks, certificate, solver and timing tables."""
    parts = []
    path_rows = [
        (
            path_label(name),
            int(p.shape[0]),
            float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) * 100.0,
        )
        for name, p in data.paths.items()
    ]
    parts.append(html_table("Paths", path_rows, ("method", "points", "length [cm]")))
    parts.append(
        html_table(
            "Metrics (paper table 2, energy)", list(data.metrics.items()), ("metric", "value")
        )
    )
    traj = data.trajectory
    if traj is not None:
        limits = data.limits
        assert limits is not None
        rows: list[tuple[Any, ...]] = []
        for key, values, unit in (
            ("velocity", traj.qd, "rad/s"),
            ("acceleration", traj.qdd, "rad/s²"),
            ("jerk", traj.qddd, "rad/s³"),
            ("torque", traj.tau, "N m"),
        ):
            for j in range(2):
                peak = float(np.max(np.abs(values[:, j])))
                bound = float(limits[key][j])
                rows.append((f"{key} joint {j + 1} [{unit}]", peak, bound, 100.0 * peak / bound))
        parts.append(
            html_table(
                "Trajectory peaks against limits",
                rows,
                ("quantity", "peak |value|", "limit", "% of limit"),
            )
        )
        summary = [
            ("duration [s]", traj.duration_s),
            ("samples", int(traj.t.size)),
            ("energy |tau qd| [J]", mechanical_energy_j(traj.t, traj.tau, traj.qd)),
        ]
        parts.append(html_table("Trajectory", summary, ("quantity", "value")))
    if data.alternatives:
        rows = [
            (
                a["signature"],
                a.get("elbow", "-"),
                100.0 * float(a["length"]),
                a.get("estimated_duration", "-"),
                a.get("certified_duration", "-"),
                "yes" if a.get("chosen", i == 0) else "",
            )
            for i, a in enumerate(data.alternatives)
        ]
        header = ("class", "elbow", "length [cm]", "estimate [s]", "certified [s]", "chosen")
        parts.append(html_table("Homotopy classes and elbow branches", rows, header))
    if data.certificate is not None:
        parts.append(html_table("Certificate", list(data.certificate.items()), ("check", "value")))
    parts.append(html_table("Run and solver", list(data.solver.items()), ("item", "value")))
    parts.append(html_table("Timing [s]", list(data.timing.items()), ("stage", "time [s]")))
    return "\n".join(p for p in parts if p)


def _legend(data: ReportData) -> str:
    """Colour swatches of what the 3D view draws."""

    def swatch(rgb: Sequence[float], text: str, alpha: float = 1.0) -> str:
        r, g, b = (round(255 * c) for c in rgb[:3])
        return (
            f'<span><i style="background: rgba({r},{g},{b},{alpha})"></i>{html.escape(text)}</span>'
        )

    items = [swatch(path_color(n, k), f"{path_label(n)} path") for k, n in enumerate(data.paths)]
    if data.trajectory is not None:
        items.append(swatch(TRACE_RGB, "executed tool path"))
    items += [
        swatch(OBSTACLE_RGB, "obstacle"),
        swatch(MARGIN_RGBA, "safety margin", 0.4),
        swatch(WORKSPACE_RGB, "reachable workspace"),
        swatch(START_RGB, "start"),
        swatch(GOAL_RGB, "goal"),
    ]
    if data.corridor is not None:
        items.append(swatch(CORRIDOR_RGBA, "corridor", 0.5))
    if data.roadmap is not None:
        items.append(swatch(ROADMAP_RGB, "roadmap"))
    return '<p class="legend">' + "".join(items) + "</p>"


def _page(data: ReportData, scene: str, map_png: str, joints_png: str | None) -> str:
    """The page around the scene's HTML and the base64 PNGs (``joints_png`` None: no trajectory)."""
    esc = html.escape
    css = static_text("report.css")
    name = data.scenario.name or "scenario"
    title = data.title or f"{name}: {path_label(data.primary)}"
    status = data.solver.get("status")
    sub = [f"method {path_label(data.primary)}"]
    if status is not None:
        sub.append(f"status {status}")
    if data.trajectory is not None:
        sub.append(f"duration {data.trajectory.duration_s:.3f} s")
    else:
        sub.append("path only (no trajectory)")
    # In a double-quoted attribute only '&' and '"' must be escaped.
    srcdoc = scene.replace("&", "&amp;").replace('"', "&quot;")
    if data.trajectory is not None:
        # The script drives Meshcat's animator (``viewer.animator`` in the frame) from the slider.
        script = static_text("controls.js")
        controls = (
            '<div id="controls"><button id="play" type="button">Play</button>'
            '<input id="time" type="range" min="0" max="1" step="0.001" value="0">'
            '<span id="time-label"></span></div>'
            f"<script>\n{script}</script>"
        )
    else:
        controls = '<p class="sub">Path-only result: the robot is shown at the start.</p>'
    joints = (
        f'<figure><img alt="joint profiles" src="data:image/png;base64,{joints_png}"></figure>'
        if joints_png is not None
        else "<p>No trajectory: joint profiles are not available for a path-only result.</p>"
    )
    return f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{esc(title)}</title>
<style>
{css}</style>
</head>
<body>
<h1>{esc(title)}</h1>
<p class="sub">{esc(" · ".join(sub))}</p>
<h2>3D view</h2>
<iframe id="scene" title="3D view" srcdoc="{srcdoc}"></iframe>
{controls}
{_legend(data)}
<h2>Figures</h2>
<div class="figs">
<figure><img alt="map with obstacles, margins, roadmap and paths"
 src="data:image/png;base64,{map_png}"></figure>
{joints}
</div>
<h2>Metrics</h2>
<div class="tables">
{_tables(data)}
</div>
</body>
</html>
"""
