"""The whole arm's tables: the plan and the layers considered, the certificate with each body's
clearance and the limit ratios, the limits, and the run (metrics, solver, timing).

A cycle's part shows each leg's certificate with :func:`certificate_tables` too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from optimization.core.outcome import Outcome
from scara.bodies import MOVING_BODIES
from tpp.cspace.planner import ArmPlan

from .arm_figures import ClearanceSamples, certificate_of
from .shapes import path_label
from .tables import ITEM_VALUE, html_table

__all__ = [
    "certificate_tables",
    "class_tables",
    "elbows_text",
    "limits_tables",
    "plan_tables",
    "run_tables",
]

_MM = 1000.0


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
    out = [html_table("Plan", rows, ITEM_VALUE)]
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


def class_tables(doc: Mapping[str, Any]) -> list[str]:
    """The ``alternatives`` of the result: the arm classes listed or weighed, one row each."""
    alts = doc.get("alternatives") or []
    if not alts:
        return []
    rows = [
        (
            a["signature"],
            elbows_text(a["elbows"]),
            a["tip_z"],
            a["length"],
            a["estimated_duration"],
            a.get("certified_duration"),
            "yes" if a.get("chosen", k == 0) else "",
        )
        for k, a in enumerate(alts)
    ]
    header = (
        "class",
        "elbows",
        "tip z [m]",
        "tool-tip length [m]",
        "estimate [s]",
        "certified [s]",
        "chosen",
    )
    return [
        html_table(
            "Arm classes (signature around the solids taller than the traverse)", rows, header
        )
    ]


def certificate_tables(optimized: Outcome, samples: ClearanceSamples | None) -> list[str]:
    """The certificate: its verdict, the clearance per body and the limit ratios."""
    cert = certificate_of(optimized)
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
    out = [html_table("Certificate", rows, ITEM_VALUE)]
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
    payload = html_table("Load", [("payload at the tool tip [kg]", lim.payload_kg)], ITEM_VALUE)
    return [table, payload]


def run_tables(plan: ArmPlan, optimized: Outcome | None, doc: Mapping[str, Any]) -> list[str]:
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
        html_table("Solver", solver, ITEM_VALUE),
        html_table("Timing [s]", timing, ("stage", "time [s]")),
    ]
