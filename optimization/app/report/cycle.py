"""The pick-and-place cycle's part of the report: the whole cycle in 3-D, where the time goes.

:func:`cycle_content` turns a :class:`~optimization.solve.Solution` of a
:class:`~tpp.problem.cycle.CycleScenario` (its ``cycle``, a
:class:`~optimization.cycle.plan.CycleResult`) into the page's content:

- **the 3D view**: the whole arm's scene (:func:`.arm_scene.arm_scene_html`) with the whole cycle
  as one motion (:func:`cycle_motion`: the legs one after another, the arm resting at each
  station for its dwell), so the animation, its time slider and the executed tool-tip line
  ``/report/tip_path`` cover the whole cycle; ``/report/plan`` joins every leg's waypoints and
  the stations are marked at ``/report/stations/<id>``;
- **the timelines**: the whole cycle's strip, the joints over the whole cycle
  (:func:`.joints.motion_joint_figure`), and per leg the joints against time with the vertical
  depart and approach shaded and a strip of which limit is active when
  (:func:`.cycle_figures.leg_timeline_figure`);
- **the tables**: the cycle (cycle time, dwell, thermal verdict), the thermal check per joint,
  the stations, the legs (duration, payload, route, blend, traverse height, active-limit shares,
  first to relax) and each leg's detail with its certificate (:mod:`.cycle_tables`), and the
  run's timing.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.motion import ChainMotion, Motion
from optimization.cycle.activity import Activity, active_limits
from optimization.cycle.plan import CycleResult, thermal_legs
from optimization.solve import Solution
from scara import Scara
from tpp.cspace.checker import prisms_of

from .arm import arm_legend
from .arm_figures import clearance_samples
from .arm_scene import ArmScene, arm_scene_html
from .content import ReportContent, ReportError, Scene, Section, Swatch, figure
from .cycle_figures import cycle_strip_figure, leg_timeline_figure
from .cycle_tables import cycle_tables, leg_tables, legs_table
from .joints import motion_joint_figure
from .shapes import STATION_RGB, path_color
from .tables import html_table

__all__ = ["cycle_content", "cycle_dwells_s", "cycle_motion"]

Array = NDArray[np.float64]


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


def _scene(result: CycleResult, robot: Scara, motion: Motion) -> Scene:
    """The whole cycle's 3D view and its legend."""
    scenario = result.scenario
    rgb = path_color(result.legs[0].plan.method.value, 0)
    waypoints = np.vstack([lm.plan.q for lm in result.legs])
    stations = scenario.cycle.stations
    legend = arm_legend(rgb, "planned waypoints of every leg", "tool-tip path of the whole cycle")
    legend += [
        Swatch(STATION_RGB[i % len(STATION_RGB)], f"station {s.id}") for i, s in enumerate(stations)
    ]
    html = arm_scene_html(ArmScene(scenario, robot, waypoints, rgb, motion, tuple(stations)))
    return Scene(html, animated=True, legend=tuple(legend), heading="3D view of the whole cycle")


def cycle_content(solution: Solution, robot: Scara) -> ReportContent:
    """The cycle report's content (module docstring).

    Raises
    ------
    ReportError
        If the solution holds no planned cycle (or one without legs).
    """
    result = solution.cycle
    if result is None or not result.legs:
        raise ReportError("cycle: a cycle report needs the planned legs (optimization.solve)")
    scenario = result.scenario
    prisms = prisms_of(scenario)
    dwells = cycle_dwells_s(result, robot)
    motion = cycle_motion(result, dwells)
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
    sections = [
        Section(
            "Cycle", tables=(*cycle_tables(result, dwells), legs_table(result, activities, dwells))
        ),
        Section(
            "Where the cycle time goes",
            (
                figure(
                    "where the cycle time goes: legs, dwells and active limits",
                    cycle_strip_figure(result, activities, dwells),
                ),
                figure("joints over the whole cycle", motion_joint_figure(motion)),
            ),
        ),
    ]
    for k, (lm, activity) in enumerate(zip(result.legs, activities, strict=True)):
        start, end = lm.leg.start.id, lm.leg.end.id
        samples = None
        if prisms:
            samples = clearance_samples(lm.optimized, robot, prisms, scenario.safety_margin_m)
        timeline = figure(
            f"timeline of leg {k + 1}: {start} to {end}", leg_timeline_figure(k, lm, activity)
        )
        sections.append(
            Section(
                f"Leg {k + 1}: from {start} to {end}",
                (timeline,),
                tuple(leg_tables(k, lm, activity, samples)),
                anchor=f"leg-{k + 1}",
                group="leg",
            )
        )
    timing = [("plan_and_time", result.compute_time_s), ("total", solution.total_s)]
    sections.append(
        Section("Run", tables=(html_table("Timing [s]", timing, ("stage", "time [s]")),))
    )
    hot = "within" if result.thermal.ok else "exceeds"
    largest = float(np.max(result.thermal.ratio))
    return ReportContent(
        title=f"{scenario.name or 'scenario'}: pick-and-place cycle of {len(result.legs)} legs",
        subtitle=(
            f"cycle time {result.cycle_time_s:.3f} s",
            f"moving {sum(lm.duration_s for lm in result.legs):.3f} s",
            f"dwell {sum(dwells):.3f} s",
            f"RMS efforts {hot} the rated ones (largest {largest:.2f} x)",
        ),
        scene=_scene(result, robot, motion),
        sections=tuple(sections),
    )
