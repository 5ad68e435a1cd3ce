"""The HTML report of a pick-and-place cycle: the whole cycle in 3-D, where the time goes.

:func:`write_cycle_report` writes one self-contained page (no network when opened, also from
``file://``):

- **the 3D view**: the version-2 report's Meshcat scene
  (:func:`optimization.app.report.arm.arm_scene_html`) of the arm's real bodies among the obstacle
  prisms at their heights, called with the whole cycle as one motion (:func:`cycle_motion`: the
  legs one after another, the arm resting at each station for its dwell), so the animation,
  its time slider and the executed tool-tip line ``/report/tip_path`` cover the whole cycle and
  ``/report/plan`` joins every leg's waypoints; the stations are marked at
  ``/report/stations/<id>`` (the single motion's start and goal balls hidden);
- **the timelines**: per leg, the joints against time with the vertical depart and approach
  shaded and a strip of which limit is active when
  (:func:`optimization.app.report.cycle_figures.leg_timeline_figure`), the whole cycle's strip, and
  the joints over the whole cycle (:func:`optimization.app.report.arm_figures.joint_figure`);
- **the tables**: the cycle (cycle time, dwell, thermal verdict), the thermal check per joint
  (RMS effort against the rated continuous one), the stations, the legs (duration, payload,
  route, blend, traverse height, active-limit shares, first to relax) and each leg's detail
  with its certificate (:mod:`optimization.app.report.cycle_figures`).

The page reuses the version-1 report's CSS and animation controls
(:func:`optimization.app.report.page.static_text`) and figure encoding. Drake is imported only by
the scene function it calls.

The station markers are Meshcat ``set_object`` / ``set_transform`` commands, in the same
three.js JSON that Drake sends for a ``Sphere``, run by a short script appended to Meshcat's
static page (``viewer.handle_command``): the arm report's scene function takes no extra objects.
"""

from __future__ import annotations

import dataclasses
import html
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.app.report.arm import arm_scene_html
from optimization.app.report.arm_figures import BODY_RGB, clearance_samples, joint_figure
from optimization.app.report.cycle_figures import (
    cycle_strip_figure,
    cycle_tables,
    leg_tables,
    leg_timeline_figure,
    legs_table,
)
from optimization.app.report.figures import png_base64
from optimization.app.report.page import html_table, static_text
from optimization.app.report.shapes import (
    GOAL_RGB,
    MARGIN_RGBA,
    OBSTACLE_RGB,
    START_RGB,
    TRACE_RGB,
    path_color,
)
from optimization.core.motion import ChainMotion, Motion
from optimization.core.outcome import Outcome
from optimization.cycle.activity import Activity, active_limits
from optimization.cycle.plan import CycleResult, thermal_legs
from scara import Scara
from scara.bodies import MOVING_BODIES
from tpp.cspace.checker import prisms_of
from tpp.cspace.planner import ArmPlan
from tpp.problem.cycle import Station
from tpp.problem.files import write_atomic

__all__ = [
    "STATION_RADIUS_M",
    "STATION_RGB",
    "cycle_dwells_s",
    "cycle_motion",
    "cycle_scene_html",
    "render_cycle_html",
    "write_cycle_report",
]

Array = NDArray[np.float64]

#: Colours of the stations' markers, in the cycle's order (repeated past the fifth).
STATION_RGB = (
    START_RGB,
    GOAL_RGB,
    (0.2, 0.35, 0.9),
    (0.85, 0.6, 0.0),
    (0.6, 0.2, 0.7),
)
#: Radius of a station's marker ball [m].
STATION_RADIUS_M = 0.012
_BASE_RGB = (0.6, 0.6, 0.62)


def write_cycle_report(
    result: CycleResult,
    robot: Scara,
    path: str | os.PathLike[str],
    doc: dict[str, Any],
) -> Path:
    """Write the report of a planned cycle as one self-contained HTML file, atomically.

    Parameters
    ----------
    result : CycleResult
        The certified legs (:func:`optimization.cycle.plan.plan_cycle`).
    robot : Scara
        The arm the cycle was planned for.
    path : path-like
        Target file; its directory must exist. Written with :func:`tpp.problem.files.write_atomic`, so
        it either keeps its old content or holds the whole report.
    doc : dict
        The cycle's result document
        (:func:`optimization.result.cycle.cycle_result_document`): its ``activity`` blocks give
        the legs' shares, its ``timing`` the run's table.

    Returns
    -------
    Path
        The absolute path written.

    Raises
    ------
    ValueError
        If ``doc`` does not hold one entry per leg of ``result``.
    OSError
        If the directory does not exist or is not writable (nothing is left behind).
    """
    return write_atomic(path, render_cycle_html(result, robot, doc))


def render_cycle_html(result: CycleResult, robot: Scara, doc: dict[str, Any]) -> str:
    """Return the report page as a string (what :func:`write_cycle_report` writes)."""
    if len(doc.get("legs", ())) != len(result.legs):
        raise ValueError(
            f"doc: {len(doc.get('legs', ()))} legs in the result document, "
            f"{len(result.legs)} in the cycle"
        )
    scenario = result.scenario
    prisms = prisms_of(scenario)
    dwells = cycle_dwells_s(result, robot)
    activities: list[Activity] = [
        active_limits(
            lm.optimized.certified_motion,
            robot,
            lm.optimized.limits,
            prisms,
            scenario.safety_margin_m,
        )
        for lm in result.legs
    ]
    scene = cycle_scene_html(result, robot)
    figures = [
        (
            "where the cycle time goes: legs, dwells and active limits",
            png_base64(cycle_strip_figure(result, activities, dwells)),
        ),
        (
            "joints over the whole cycle",
            png_base64(joint_figure(_stand_in(result, dwells)[1])),
        ),
    ]
    legs = []
    for k, (lm, act) in enumerate(zip(result.legs, activities, strict=True)):
        png = png_base64(leg_timeline_figure(k, lm, act))
        alt = f"timeline of leg {k + 1}: {lm.leg.start.id} to {lm.leg.end.id}"
        samples = (
            clearance_samples(lm.optimized, robot, prisms, scenario.safety_margin_m)
            if prisms
            else None
        )
        legs.append((lm, alt, png, leg_tables(k, lm, doc["legs"][k], samples)))
    return _page(result, doc, dwells, scene, figures, legs)


# -- the whole cycle as one motion ----------------------------------------------------------


@dataclass(frozen=True)
class _Rest:
    """The arm at rest at ``q`` ``(3,)`` for ``duration_s`` (a :class:`Motion`)."""

    q: Array
    duration_s: float

    def breakpoints_s(self) -> Array:
        return np.array([0.0, self.duration_s])

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        n = np.asarray(t, dtype=float).reshape(-1).size
        q = np.tile(self.q, (n, 1))
        zero = np.zeros_like(q)
        return q, zero, zero.copy(), zero.copy()


def cycle_dwells_s(result: CycleResult, robot: Scara) -> list[float]:
    """The rest after each leg [s]: its end station's dwell, and the thermal remedy's extra
    dwell at the rest that holds the least weight (the first such, as
    :func:`optimization.cycle.thermal.enforce_thermal` adds it)."""
    dwells = [lm.leg.end.dwell_s for lm in result.legs]
    extra = result.extra_dwell_s
    if extra > 0.0:
        carried = [leg.dwell_carried_kg for leg in thermal_legs(result.legs, robot)]
        dwells[int(np.argmin(carried))] += extra
    return dwells


def cycle_motion(result: CycleResult, dwells_s: Sequence[float]) -> Motion:
    """The whole cycle on one clock: each leg's motion, then a rest of ``dwells_s[k]`` at its
    end (a zero dwell adds nothing); its duration is ``result.cycle_time_s``.

    Parameters
    ----------
    result : CycleResult
    dwells_s : sequence of float
        The rest after each leg [s] (:func:`cycle_dwells_s`).

    Returns
    -------
    Motion
        A :class:`optimization.core.motion.ChainMotion`.
    """
    parts: list[Motion] = []
    for lm, dwell in zip(result.legs, dwells_s, strict=True):
        motion = lm.optimized.certified_motion
        parts.append(motion)
        if dwell > 0.0:
            end = motion.evaluate([motion.duration_s])[0][0]
            parts.append(_Rest(np.asarray(end, dtype=float), float(dwell)))
    return ChainMotion(tuple(parts))


def _stand_in(result: CycleResult, dwells_s: Sequence[float]) -> tuple[ArmPlan, Outcome]:
    """The first leg's plan and trajectory with the whole cycle's waypoints and motion: what
    the version-2 report's scene and joint figure draw (their certificate is the first
    leg's, which neither uses)."""
    first = result.legs[0]
    q = np.vstack([lm.plan.q for lm in result.legs])
    points = np.vstack([lm.plan.points for lm in result.legs])
    length = float(sum(lm.plan.length for lm in result.legs))
    plan = dataclasses.replace(first.plan, q=q, points=points, length=length)
    motion = cycle_motion(result, dwells_s)
    return plan, dataclasses.replace(first.optimized, motion=motion)


def _station_commands(stations: Sequence[Station]) -> list[dict[str, Any]]:
    """Meshcat commands: a ball at each station, ``/report/stations/<id>``, and the single
    motion's start and goal balls hidden (the stations take their place). Hiding a node holds
    for what is set under it later, so the order in which Meshcat's page runs its own commands
    (asynchronously) does not matter."""
    commands: list[dict[str, Any]] = [
        {"type": "set_property", "path": f"/report/{end}", "property": "visible", "value": False}
        for end in ("start", "goal")
    ]
    for i, station in enumerate(stations):
        r, g, b = STATION_RGB[i % len(STATION_RGB)]
        color = (round(255 * r) << 16) | (round(255 * g) << 8) | round(255 * b)
        path = f"/report/stations/{station.id}"
        geometry, material, obj = (f"report-station-{i}-{part}" for part in "gmo")
        identity = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]
        commands.append(
            {
                "type": "set_object",
                "path": path,
                "object": {
                    "metadata": {"type": "Object", "version": 4.5},
                    "geometries": [
                        {
                            "type": "SphereGeometry",
                            "uuid": geometry,
                            "radius": STATION_RADIUS_M,
                            "widthSegments": 20,
                            "heightSegments": 20,
                        }
                    ],
                    "materials": [
                        {
                            "uuid": material,
                            "type": "MeshPhongMaterial",
                            "color": color,
                            "opacity": 1.0,
                            "transparent": False,
                            "side": 2,
                        }
                    ],
                    "object": {
                        "uuid": obj,
                        "type": "Mesh",
                        "geometry": geometry,
                        "material": material,
                        "matrix": identity,
                    },
                },
            }
        )
        x, y, z = (float(c) for c in station.point)
        matrix = [*identity[:12], x, y, z, 1.0]
        commands.append({"type": "set_transform", "path": path, "matrix": matrix})
    return commands


def cycle_scene_html(result: CycleResult, robot: Scara) -> str:
    """Return Meshcat's static HTML of the whole cycle among the obstacle prisms, animated.

    :func:`optimization.app.report.arm.arm_scene_html` with the whole cycle's waypoints and motion
    (:func:`cycle_motion`); scene paths as there (``/report/obstacles/obstacle<i>``,
    ``/report/margins/obstacle<i>``, ``/report/plan``, ``/report/tip_path``, ``/report/table``,
    the arm under ``/drake/visualizer/scara3d``), and ``/report/stations/<id>``, with
    ``/report/start`` and ``/report/goal`` hidden. Nothing on the page is fetched from the network.
    """
    scenario = result.scenario
    plan, optimized = _stand_in(result, cycle_dwells_s(result, robot))
    page = arm_scene_html(scenario, plan, optimized, robot)
    commands = json.dumps(_station_commands(scenario.cycle.stations), separators=(",", ":"))
    commands = commands.replace("</", "<\\/")  # inside a <script> only "</" could end it
    script = (
        '<script id="report-stations">\n'
        f"for (const cmd of {commands}) viewer.handle_command(cmd);\n"
        "</script>\n"
    )
    at = page.rfind("</body>")
    if at < 0:
        raise ValueError("Meshcat's static page has no </body>: cannot mark the stations")
    return page[:at] + script + page[at:]


# -- the page -------------------------------------------------------------------------------


def _swatch(rgb: Sequence[float], text: str, alpha: float = 1.0) -> str:
    r, g, b = (round(255 * c) for c in rgb[:3])
    return f'<span><i style="background: rgba({r},{g},{b},{alpha})"></i>{html.escape(text)}</span>'


def _legend(result: CycleResult) -> str:
    """Colour swatches of what the 3D view draws."""
    method = result.legs[0].plan.method.value
    items = [
        _swatch(_BASE_RGB, "base column"),
        *(_swatch(BODY_RGB[name], name.replace("link", "link ")) for name in MOVING_BODIES),
        _swatch(OBSTACLE_RGB, "obstacle (to its height)"),
        _swatch(MARGIN_RGBA, "safety margin", 0.4),
        _swatch(path_color(method, 0), "planned waypoints of every leg"),
        _swatch(TRACE_RGB, "tool-tip path of the whole cycle"),
    ]
    for i, station in enumerate(result.scenario.cycle.stations):
        items.append(_swatch(STATION_RGB[i % len(STATION_RGB)], f"station {station.id}"))
    return '<p class="legend">' + "".join(items) + "</p>"


def _figure(alt: str, png: str) -> str:
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{png}"></figure>'


def _page(
    result: CycleResult,
    doc: dict[str, Any],
    dwells_s: Sequence[float],
    scene: str,
    figures: list[tuple[str, str]],
    legs: list[tuple[Any, str, str, list[str]]],
) -> str:
    """The page around the scene's HTML, the cycle's figures and each leg's section."""
    esc = html.escape
    scenario = result.scenario
    name = scenario.name or "scenario"
    title = f"{name}: pick-and-place cycle of {len(result.legs)} legs"
    hot = "within" if result.thermal.ok else "exceeds"
    sub = [
        f"cycle time {result.cycle_time_s:.3f} s",
        f"moving {sum(lm.duration_s for lm in result.legs):.3f} s",
        f"dwell {sum(dwells_s):.3f} s",
        f"RMS efforts {hot} the rated ones (largest {float(np.max(result.thermal.ratio)):.2f} x)",
    ]
    # In a double-quoted attribute only '&' and '"' must be escaped.
    srcdoc = scene.replace("&", "&amp;").replace('"', "&quot;")
    controls = (
        '<div id="controls"><button id="play" type="button">Play</button>'
        '<input id="time" type="range" min="0" max="1" step="0.001" value="0">'
        '<span id="time-label"></span></div>'
        f"<script>\n{static_text('controls.js')}</script>"
    )
    cycle = "\n".join(
        t for t in [*cycle_tables(result, dwells_s), legs_table(result, doc, dwells_s)] if t
    )
    figs = "\n".join(_figure(alt, png) for alt, png in figures)
    sections = []
    for k, (lm, alt, png, tables) in enumerate(legs):
        body = "\n".join(t for t in tables if t)
        sections.append(
            f'<section class="leg" id="leg-{k + 1}">\n'
            f"<h2>Leg {k + 1}: from {esc(lm.leg.start.id)} to {esc(lm.leg.end.id)}</h2>\n"
            f'<div class="figs">\n{_figure(alt, png)}\n</div>\n'
            f'<div class="tables">\n{body}\n</div>\n</section>'
        )
    timing = [("plan and time (compute)", result.compute_time_s)]
    timing += [(k, v) for k, v in doc.get("timing", {}).items()]
    run = html_table("Timing [s]", timing, ("stage", "time [s]"))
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
<h2>3D view of the whole cycle</h2>
<iframe id="scene" title="3D view" srcdoc="{srcdoc}"></iframe>
{controls}
{_legend(result)}
<h2>Cycle</h2>
<div class="tables">
{cycle}
</div>
<h2>Where the cycle time goes</h2>
<div class="figs">
{figs}
</div>
{chr(10).join(sections)}
<h2>Run</h2>
<div class="tables">
{run}
</div>
</body>
</html>
"""
