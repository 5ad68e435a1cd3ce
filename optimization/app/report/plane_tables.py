"""The plane report's tables: the paths, the result file's metrics, the trajectory against its
limits, the homotopy classes, the certificate, the run and the timing.

The metrics, certificate margins, solver block and timing are the result file's own values
(:func:`optimization.result.result_document`), so the page and the file agree.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from optimization.core.limits import JointLimits
from optimization.core.samples import SampledTrajectory
from optimization.solve import Solution
from scara import mechanical_energy_j

from .plane_view import PlaneView
from .shapes import path_label
from .tables import html_table

__all__ = ["plane_tables"]


def plane_tables(view: PlaneView, solution: Solution, doc: Mapping[str, Any]) -> list[str]:
    """Every table of the plane report, in page order (empty ones as ``""``)."""
    out = [_paths_table(view)]
    metrics = list(doc.get("metrics", {}).items())
    if "trajectory" in doc:
        metrics += [(f"trajectory {k}", v) for k, v in doc["trajectory"]["metrics"].items()]
    out.append(html_table("Metrics (paper table 2, energy)", metrics, ("metric", "value")))
    if view.trajectory is not None and solution.outcome is not None:
        out += _trajectory_tables(view.trajectory, solution.outcome.limits)
    out.append(_classes_table(solution))
    opt = doc.get("optimization")
    if opt is not None and opt["certificate"] is not None:
        cert = opt["certificate"]
        rows = [("certified", bool(cert["ok"])), *cert["margins"].items()]
        out.append(html_table("Certificate", rows, ("check", "value")))
    out.append(html_table("Run and solver", _run_rows(doc), ("item", "value")))
    out.append(html_table("Timing [s]", list(doc.get("timing", {}).items()), ("stage", "time [s]")))
    return out


def _paths_table(view: PlaneView) -> str:
    rows = [
        (
            path_label(name),
            int(p.shape[0]),
            float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1))) * 100.0,
        )
        for name, p in view.paths.items()
    ]
    return html_table("Paths", rows, ("method", "points", "length [cm]"))


def _trajectory_tables(traj: SampledTrajectory, limits: JointLimits) -> list[str]:
    """The peaks of the rates against the limits, and the duration, samples and energy."""
    rows: list[tuple[Any, ...]] = []
    for key, values, bound, unit in (
        ("velocity", traj.qd, limits.velocity, "rad/s"),
        ("acceleration", traj.qdd, limits.acceleration, "rad/s²"),
        ("jerk", traj.qddd, limits.jerk, "rad/s³"),
        ("torque", traj.tau, limits.effort, "N m"),
    ):
        for j in range(2):
            peak = float(np.max(np.abs(values[:, j])))
            rows.append(
                (f"{key} joint {j + 1} [{unit}]", peak, float(bound[j]), 100.0 * peak / bound[j])
            )
    header = ("quantity", "peak |value|", "limit", "% of limit")
    summary = [
        ("duration [s]", traj.duration_s),
        ("samples", traj.num_samples),
        ("energy |tau qd| [J]", mechanical_energy_j(traj.t, traj.tau, traj.qd)),
    ]
    return [
        html_table("Trajectory peaks against limits", rows, header),
        html_table("Trajectory", summary, ("quantity", "value")),
    ]


def _classes_table(solution: Solution) -> str:
    """What ``objective="time"`` weighed, or the planner's homotopy classes."""
    rows: list[tuple[Any, ...]] = []
    if solution.candidates:
        for c in solution.candidates:
            if c.path is None:
                continue
            estimate = c.estimated_s if math.isfinite(c.estimated_s) else None
            elbow = c.elbows[0] if c.elbows is not None else None
            chosen = "yes" if c.chosen else ""
            rows.append(
                (
                    str(c.path.signature),
                    elbow,
                    100.0 * c.path.length,
                    estimate,
                    c.certified_s,
                    chosen,
                )
            )
    elif solution.planned is not None:
        for i, a in enumerate(solution.planned.alternatives):
            rows.append(
                (str(a.signature), "-", 100.0 * a.length, "-", "-", "yes" if i == 0 else "")
            )
    header = ("class", "elbow", "length [cm]", "estimate [s]", "certified [s]", "chosen")
    return html_table("Homotopy classes and elbow branches", rows, header)


def _run_rows(doc: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """How the result was made: status, route, the solver's block, a detour, the parameters."""
    opt = doc.get("optimization")
    rows: list[tuple[str, Any]] = []
    if opt is None:
        rows.append(("status", doc.get("status", "-")))
    else:
        rows += [("status", opt["status"]), ("route", opt["route"])]
        info = dict(opt["solver"] or {})
        if info:
            rows.append(("solver status", info.pop("status", "-")))
            rows += list(info.items())
        if opt["detour"] is not None:
            rows.append(("detour extra margin m", opt["detour"]["extra_margin"]))
    rows += list(doc.get("parameters", {}).items())
    return rows
