"""The whole arm's part of the report (version 2: the arm's bodies among obstacles with heights).

:func:`arm_content` turns a :class:`~optimization.solve.Solution` of a
:class:`~tpp.problem.scenario3d.Scenario3D` into the page's content: the 3D view of the arm
animated along the certified trajectory among the obstacle prisms
(:func:`.arm_scene.arm_scene_html`); the configuration-space map, each body's clearance and the
three joints against time (:mod:`.arm_figures`, :mod:`.joints`); and the tables of the plan,
the certificate, the limits and the run (:mod:`.arm_tables`), the metrics and timing being the
result file's own (:func:`optimization.result.result_document`).
"""

from __future__ import annotations

from optimization.result import result_document
from optimization.solve import Solution
from scara import Scara
from scara.bodies import MOVING_BODIES
from tpp.cspace.checker import prisms_of
from tpp.cspace.planner import ArmPlan
from tpp.problem.scenario3d import Scenario3D

from .arm_figures import clearance_figure, clearance_samples, configuration_figure
from .arm_scene import ArmScene, arm_scene_html
from .arm_tables import (
    certificate_tables,
    class_tables,
    elbows_text,
    limits_tables,
    plan_tables,
    run_tables,
)
from .content import ReportContent, ReportError, Scene, Section, Swatch, figure
from .joints import motion_joint_figure
from .shapes import (
    BASE_RGB,
    BODY_RGB,
    GOAL_RGB,
    MARGIN_RGBA,
    OBSTACLE_RGB,
    START_RGB,
    TRACE_RGB,
    path_color,
    path_label,
)

__all__ = ["arm_content", "arm_legend"]


def arm_legend(plan_rgb: tuple[float, ...], plan_text: str, trace_text: str | None) -> list[Swatch]:
    """The swatches of the arm's bodies, the obstacles, the planned line and the executed
    tool-tip path (``trace_text`` None: none drawn)."""
    items = [
        Swatch(BASE_RGB, "base column"),
        *(Swatch(BODY_RGB[name], name.replace("link", "link ")) for name in MOVING_BODIES),
        Swatch(OBSTACLE_RGB, "obstacle (to its height)"),
        Swatch(MARGIN_RGBA, "safety margin", 0.4),
        Swatch(plan_rgb, plan_text),
    ]
    if trace_text is not None:
        items.append(Swatch(TRACE_RGB, trace_text))
    return items


def arm_content(solution: Solution, robot: Scara) -> ReportContent:
    """The whole arm's report content (module docstring).

    Raises
    ------
    ReportError
        If the solution has no plan of the whole arm or the plan has no waypoints.
    """
    scenario, plan, optimized = solution.scenario, solution.planned, solution.outcome
    if not isinstance(scenario, Scenario3D) or not isinstance(plan, ArmPlan):
        raise ReportError("planned: a whole-arm report needs the ArmPlan (tpp.plan(scenario))")
    if plan.q.shape[0] == 0:
        raise ReportError("planned: a report needs a planned path (the plan has no waypoints)")
    doc = result_document(solution, robot=robot)
    prisms = prisms_of(scenario)
    method = plan.method.value
    rgb = path_color(method, 0)
    motion = optimized.certified_motion if optimized is not None else None
    figures = []
    if plan.space is not None:
        figures.append(
            figure(
                "configuration space with the planned joint path and the trajectory",
                configuration_figure(plan, optimized),
            )
        )
    samples = None
    if optimized is not None:
        samples = clearance_samples(optimized, robot, prisms, scenario.safety_margin_m)
        if prisms:
            figures.append(
                figure("clearance per body against time", clearance_figure(samples, optimized))
            )
        figures.append(
            figure("joints against time", motion_joint_figure(optimized.certified_motion))
        )
    legend = arm_legend(
        rgb,
        f"{path_label(method)} waypoints",
        "executed tool-tip path" if optimized is not None else None,
    )
    legend += [Swatch(START_RGB, "start"), Swatch(GOAL_RGB, "goal")]
    scene = Scene(
        html=arm_scene_html(ArmScene(scenario, robot, plan.q, rgb, motion)),
        animated=motion is not None,
        legend=tuple(legend),
        still_note="Path-only result: the arm is shown at the start.",
    )
    sub = [
        f"method {path_label(method)}",
        f"traverse at z = {plan.tip_z_m:.3f} m",
        f"elbows {elbows_text(plan.elbows)}",
    ]
    tables = plan_tables(plan) + class_tables(doc)
    if optimized is not None:
        sub.append(f"{optimized.status.value}, duration {optimized.duration_s:.3f} s")
        tables += certificate_tables(optimized, samples) + limits_tables(optimized)
    else:
        sub.append("path only (no trajectory)")
    tables += run_tables(plan, optimized, doc)
    return ReportContent(
        title=f"{scenario.name or 'scenario'}: the whole arm ({path_label(method)})",
        subtitle=tuple(sub),
        scene=scene,
        sections=(
            Section("Figures", tuple(figures)),
            Section("Plan, certificate and limits", tables=tuple(tables)),
        ),
    )
