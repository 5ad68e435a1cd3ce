"""The version-2 report's content besides the 3D view: its figures and its tables.

Figures: the configuration-space map (:func:`configuration_figure`), each body's clearance
against time (:func:`clearance_figure`, from :func:`clearance_samples`) and the joints against
time (:func:`joint_figure`), made with :class:`matplotlib.figure.Figure` directly (no pyplot, no
global state) and embedded as base64 PNGs (:func:`optimization.app.report.figures.png_base64`).
Tables: HTML fragments of the plan, the certificate, the limits and the run (metrics, solver,
timing), assembled into the page by :mod:`optimization.app.report.arm`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.app.report.page import html_table
from optimization.app.report.shapes import GOAL_RGB, START_RGB, TRACE_RGB, path_color, path_label
from optimization.core.certificate import Certificate
from optimization.core.motion import sample_times
from optimization.core.outcome import Outcome
from scara import Scara
from scara.bodies import MOVING_BODIES, Prism, body_distances
from tpp.cspace.planner import ArmPlan

__all__ = [
    "BODY_RGB",
    "ClearanceSamples",
    "certificate_tables",
    "clearance_figure",
    "clearance_samples",
    "configuration_figure",
    "elbows_text",
    "joint_figure",
    "limits_tables",
    "plan_tables",
    "run_tables",
]

Array = NDArray[np.float64]

#: Line colours of the moving bodies, those of their URDF materials (link 1 blue, link 2
#: orange, quill dark grey).
BODY_RGB: dict[str, tuple[float, float, float]] = {
    "link1": (0.2, 0.4, 0.8),
    "link2": (0.95, 0.55, 0.1),
    "quill": (0.2, 0.2, 0.2),
}
_JOINT_RGB = ((0.12, 0.47, 0.71), (1.0, 0.5, 0.05), (0.17, 0.63, 0.17))
_DEG = 180.0 / math.pi
_MM = 1000.0


@dataclass(frozen=True)
class ClearanceSamples:
    """Each moving body's clearance along a trajectory, sampled.

    Attributes
    ----------
    t : (N,) ndarray
        Sample times [s].
    clearance_m : dict
        Per body (``"link1"``, ``"link2"``, ``"quill"``), ``(N,)``: the exact distance to the
        nearest obstacle solid minus the safety margin [m] (``+inf`` without obstacles).
    """

    t: Array
    clearance_m: dict[str, Array]


def clearance_samples(
    optimized: Outcome,
    robot: Scara,
    prisms: tuple[Prism, ...],
    margin_m: float,
    *,
    dt_s: float | None = None,
) -> ClearanceSamples:
    """Sample each body's clearance along the certified trajectory.

    Parameters
    ----------
    optimized : Outcome
    robot : Scara
    prisms : tuple of Prism
        The obstacle solids (:func:`tpp.cspace.checker.prisms_of`).
    margin_m : float
        The scenario's safety margin [m].
    dt_s : float or None
        Sampling step [s]; default the certificate's own step.

    Returns
    -------
    ClearanceSamples
    """
    step = _certificate(optimized).dt_s if dt_s is None else dt_s
    t = sample_times(optimized.duration_s, step)
    q = optimized.certified_motion.evaluate(t)[0]
    dist = body_distances(robot, q, prisms)
    clear = {name: np.min(dist[name], axis=1, initial=math.inf) - margin_m for name in dist}
    return ClearanceSamples(t=t, clearance_m=clear)


def configuration_figure(plan: ArmPlan, optimized: Outcome | None) -> Any:
    """The chosen layer's configuration-space map over (theta1, theta2) in degrees, with the
    planned joint path and the trajectory's (theta1, theta2) curve."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure

    space = plan.space
    assert space is not None  # the caller checks
    grid = space.grid
    rows, cols = grid.shape
    t1_lo, t2_lo = grid.origin
    res = grid.resolution_m  # radians on a configuration-space grid
    extent = (
        t1_lo * _DEG,
        (t1_lo + cols * res) * _DEG,
        t2_lo * _DEG,
        (t2_lo + rows * res) * _DEG,
    )
    fig = Figure(figsize=(7.2, 5.6), layout="constrained")
    ax = fig.add_subplot()
    cmap = ListedColormap([(0.55, 0.57, 0.62), (1.0, 1.0, 1.0)])
    # Rows run along theta2 from its lower limit: row 0 at the bottom.
    ax.imshow(
        space.free.astype(np.uint8),
        origin="lower",
        extent=extent,
        cmap=cmap,
        vmin=0,
        vmax=1,
        interpolation="nearest",
        aspect="auto",
    )
    q = plan.q[:, :2] * _DEG
    ax.plot(
        q[:, 0],
        q[:, 1],
        color=path_color(plan.method.value, 0),
        lw=2.0,
        marker="o",
        ms=4,
        label=f"planned joint path ({plan.method.value})",
    )
    if optimized is not None:
        t = sample_times(optimized.duration_s, 0.01)
        qt = optimized.certified_motion.evaluate(t)[0][:, :2] * _DEG
        ax.plot(qt[:, 0], qt[:, 1], color=TRACE_RGB, lw=1.0, ls="--", label="trajectory")
    ax.plot(*q[0], "o", color=START_RGB, ms=9, mec="k", label="start")
    ax.plot(*q[-1], "o", color=GOAL_RGB, ms=9, mec="k", label="goal")
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    ax.set_xlabel("theta1 [deg]")
    ax.set_ylabel("theta2 [deg]")
    ax.set_title(
        f"Configuration space at the traverse height z = {plan.tip_z_m:.3f} m "
        f"(cell {res * _DEG:.3g} deg; grey: not free)",
        fontsize=10,
    )
    ax.legend(loc="best", fontsize=8)
    return fig


def clearance_figure(samples: ClearanceSamples, optimized: Outcome) -> Any:
    """Each body's clearance against time [mm], the certificate's bound per body dashed."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.4, 4.4), layout="constrained")
    ax = fig.add_subplot()
    bound = _certificate(optimized).group("clearance_m")
    for name in MOVING_BODIES:
        c = samples.clearance_m[name]
        if not np.all(np.isfinite(c)):
            continue
        rgb = BODY_RGB[name]
        ax.plot(samples.t, c * _MM, color=rgb, lw=1.4, label=name)
        if math.isfinite(bound[name]):
            ax.axhline(
                bound[name] * _MM,
                color=rgb,
                lw=0.9,
                ls="--",
                label=f"{name} certified bound {bound[name] * _MM:.1f} mm",
            )
    ax.axhline(0.0, color="k", lw=0.8, label="safety margin")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("clearance beyond the margin [mm]")
    ax.set_title("Distance to the nearest obstacle minus the safety margin", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7, frameon=False)
    return fig


def joint_figure(optimized: Outcome) -> Any:
    """theta1 and theta2 [deg] and d3 [m] against time along the certified trajectory."""
    from matplotlib.figure import Figure

    t = sample_times(optimized.duration_s, 0.005)
    q = optimized.certified_motion.evaluate(t)[0]
    fig = Figure(figsize=(7.2, 5.6), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    for j in range(2):
        top.plot(t, q[:, j] * _DEG, color=_JOINT_RGB[j], lw=1.4, label=f"theta{j + 1}")
    top.set_ylabel("angle [deg]")
    top.legend(loc="best", fontsize=8)
    bottom.plot(t, q[:, 2], color=_JOINT_RGB[2], lw=1.4, label="d3 (down from the top)")
    bottom.set_ylabel("d3 [m] (down)")
    bottom.invert_yaxis()  # +d3 lowers the quill: down on the page too
    bottom.legend(loc="best", fontsize=8)
    bottom.set_xlabel("time [s]")
    for ax in (top, bottom):
        ax.grid(True, lw=0.3, alpha=0.5)
    fig.suptitle(f"Joints along the trajectory ({optimized.duration_s:.3f} s)", fontsize=10)
    return fig


# -- tables -------------------------------------------------------------------------------


def elbows_text(elbows: Sequence[int]) -> str:
    """The elbow signs at start and goal, ``"+1 / -1"``."""
    return f"{elbows[0]:+d} / {elbows[1]:+d}"


def plan_tables(plan: ArmPlan) -> list[str]:
    """The plan and the layers and elbow branches the planner considered."""
    rows: list[tuple[str, Any]] = [
        ("method", path_label(plan.method.value)),
        ("alpha [0.01 rad]", plan.alpha),
        ("traverse height of the tool tip [m]", plan.tip_z_m),
        ("elbows (start / goal)", elbows_text(plan.elbows)),
        ("waypoints", int(plan.q.shape[0])),
        ("tool-tip path length [m]", plan.length),
        ("configuration-space cell [deg]", math.degrees(plan.resolution_rad)),
    ]
    out = [html_table("Plan", rows, ("item", "value"))]
    cands = []
    for c in plan.candidates:
        tried, found = c.tried, c.planned
        chosen = abs(c.tip_z_m - plan.tip_z_m) < 1e-12 and c.elbows == plan.elbows
        cands.append(
            (
                c.tip_z_m,
                elbows_text(c.elbows or ()),
                ("path" if found else "no path") if tried else "not tried (bound)",
                c.length if found else None,
                c.estimated_s if found else None,
                "yes" if chosen else "",
            )
        )
    header = ("tip z [m]", "elbows", "outcome", "joint length [rad]", "estimate [s]", "chosen")
    out.append(html_table("Traverse heights and elbows considered", cands, header))
    return out


def _certificate(optimized: Outcome) -> Certificate:
    if optimized.certificate is None:
        raise ValueError("the outcome has no certificate")
    return optimized.certificate


def certificate_tables(optimized: Outcome, samples: ClearanceSamples | None) -> list[str]:
    """The certificate: its verdict, the clearance per body and the limit ratios."""
    cert = _certificate(optimized)
    bounds, at_samples = cert.group("clearance_m"), cert.group("sampled_clearance_m")
    rows: list[tuple[str, Any]] = [
        ("certified", cert.ok),
        ("route", optimized.route_name),
        ("status", optimized.status.value),
        ("duration [s]", optimized.duration_s),
        ("sampling step [s]", cert.dt_s),
        ("samples", cert.num_points),
    ]
    rows += [("reason", r) for r in cert.failures]
    rows += [("note", n) for n in optimized.notes]
    out = [html_table("Certificate", rows, ("item", "value"))]
    clear = []
    for name in MOVING_BODIES:
        sampled = None
        if samples is not None and np.all(np.isfinite(samples.clearance_m[name])):
            sampled = float(np.min(samples.clearance_m[name])) * _MM
        bound = bounds[name]
        clear.append(
            (
                name,
                bound * _MM if math.isfinite(bound) else None,
                at_samples[name] * _MM if math.isfinite(at_samples[name]) else None,
                sampled,
            )
        )
    header = ("body", "certified bound [mm]", "smallest at the samples [mm]", "in the figure [mm]")
    out.append(html_table("Clearance per body (beyond the safety margin)", clear, header))
    ratios = [(name, *(100.0 * r for r in values)) for name, values in cert.ratios.items()]
    header = ("quantity", "joint 1 [%]", "joint 2 [%]", "joint 3 [%]")
    out.append(html_table("Largest bound over the motion, % of the limit", ratios, header))
    return out


def limits_tables(optimized: Outcome) -> list[str]:
    """The three joints' limits and the payload."""
    lim = optimized.limits
    rows = [
        ("velocity [rad/s, rad/s, m/s]", *lim.velocity),
        ("acceleration [rad/s², rad/s², m/s²]", *lim.acceleration),
        ("jerk [rad/s³, rad/s³, m/s³]", *lim.jerk),
        ("effort [N m, N m, N]", *lim.effort),
    ]
    table = html_table("Limits", rows, ("quantity", "joint 1", "joint 2", "joint 3"))
    payload = html_table(
        "Load", [("payload at the tool tip [kg]", lim.payload_kg)], ("item", "value")
    )
    return [table, payload]


def run_tables(plan: ArmPlan, optimized: Outcome | None, doc: dict[str, Any]) -> list[str]:
    """Metrics, solver, and every wall-clock time (the one table that changes run to run)."""
    metrics = [(k, v) for k, v in doc.get("metrics", {}).items() if k != "compute_time_s"]
    timing: list[tuple[str, Any]] = [("planner (compute)", plan.compute_time_s)]
    solver: list[tuple[str, Any]] = []
    if optimized is not None and optimized.solver is not None:
        info = optimized.solver
        solver += [("name", info.name), ("status", info.status)]
        solver += [("control_points", info.num_control_points), ("order", info.order)]
        solver += list(info.extra.items())
        timing.append(("solve_time_s", info.solve_time_s))
    timing += list(doc.get("timing", {}).items())
    return [
        html_table("Metrics", metrics, ("metric", "value")),
        html_table("Solver", solver, ("item", "value")),
        html_table("Timing [s]", timing, ("stage", "time [s]")),
    ]
