"""One self-contained HTML report of a planning result: a 3D Meshcat view and paper-style figures.

:func:`write_report` turns a :class:`ReportData` into a single HTML file that needs no network
when opened (from ``file://`` too): Drake's Meshcat scene with the robot animated along the
trajectory (three.js inlined by ``Meshcat.StaticHtml``, shown in an ``<iframe srcdoc>``), the
map with obstacles, margins, roadmap and paths, the joint profiles against their limits, and a
metrics table. Figures are matplotlib PNGs embedded as base64; no pyplot, no global state.

The input is the package's own :class:`ReportData`, so the report does not depend on the
planner's or the optimiser's types; callers copy their results into it.

Modules: :mod:`.data` (the input), :mod:`.shapes` (geometry and colours), :mod:`.scene` (the
Meshcat scene), :mod:`.figures` (matplotlib), :mod:`.page` (the HTML page; CSS and script in
``static/``), :mod:`.synthetic` (example input for tests and benchmarks).
"""

from __future__ import annotations

from .data import ReportData, ReportError, ReportTrajectory
from .page import render_html, write_report
from .scene import ANIMATION_FPS, ARM_OPACITY, OBSTACLE_HEIGHT_M, meshcat_scene_html
from .shapes import PATH_COLORS, workspace_region
from .synthetic import synthetic_report_data

__all__ = [
    "ANIMATION_FPS",
    "ARM_OPACITY",
    "OBSTACLE_HEIGHT_M",
    "PATH_COLORS",
    "ReportData",
    "ReportError",
    "ReportTrajectory",
    "meshcat_scene_html",
    "render_html",
    "synthetic_report_data",
    "workspace_region",
    "write_report",
]
