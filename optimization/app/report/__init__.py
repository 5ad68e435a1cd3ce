"""One self-contained HTML report of a solution: a 3D Meshcat view, figures and tables.

:func:`write_report` turns an :class:`optimization.solve.Solution` into a single HTML file that
needs no network when opened (from ``file://`` too): Drake's Meshcat scene with the robot
animated along the certified motion (three.js inlined by ``Meshcat.StaticHtml``, shown in an
``<iframe srcdoc>``), the problem's figures (matplotlib PNGs embedded as base64; no pyplot, no
global state) and its tables.

One skeleton, a part per problem. The skeleton: :mod:`.content` (what a part hands the page),
:mod:`.page` (the page builder; CSS and script in ``static/``), :mod:`.scene` (the scene
recorder), :mod:`.joints` (the joints against time), :mod:`.tables` (tables and legend
swatches), :mod:`.shapes` (geometry and colours). The parts, chosen by the scenario's type
(:mod:`.writer`): :mod:`.plane` (the tool point in 2-D; :mod:`.plane_view`, :mod:`.plane_scene`,
:mod:`.plane_map`, :mod:`.plane_tables`), :mod:`.arm` (the whole arm; :mod:`.arm_scene`,
:mod:`.arm_figures`, :mod:`.arm_tables`) and :mod:`.cycle` (a pick-and-place cycle, drawn with
the arm's scene; :mod:`.cycle_figures`, :mod:`.cycle_tables`). :mod:`.synthetic` makes an
example solution for tests and benchmarks.
"""

from __future__ import annotations

from .content import ReportContent, ReportError
from .plane_scene import OBSTACLE_HEIGHT_M
from .scene import ANIMATION_FPS, ARM_OPACITY
from .shapes import PATH_COLORS, workspace_region
from .synthetic import synthetic_scenario, synthetic_solution
from .writer import render_html, report_content, write_report

__all__ = [
    "ANIMATION_FPS",
    "ARM_OPACITY",
    "OBSTACLE_HEIGHT_M",
    "PATH_COLORS",
    "ReportContent",
    "ReportError",
    "render_html",
    "report_content",
    "synthetic_scenario",
    "synthetic_solution",
    "workspace_region",
    "write_report",
]
