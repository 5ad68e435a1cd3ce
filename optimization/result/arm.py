"""The result file of a version-2 plan (``docs/formats.md``, "Result file, version 2").

Blocks as in version 1, with three joints: ``path.points`` are tool-tip points ``[x, y, z]``,
``path.q`` the same waypoints in joint space ``[theta1, theta2, d3]`` (the joint-space polyline
between them is free), ``path.length`` the tool tip's 3-D polyline length; ``trajectory`` rows
have three columns (``tau`` = ``[tau1, tau2, f3]``, ``ee`` = the tool tip ``[x, y, z]``);
``limits`` three entries each; ``optimization.certificate.clearance_m`` the certified smallest
clearance per body over the whole motion. ``metrics``: ``distance_m`` and ``points`` of the
timed tool path (or of the planner's path without a trajectory), ``max_jerk_deg_s3`` and
``accel_std_deg_s2`` of joints 1-2 (degrees apply to the revolute joints only), ``energy_j``
summing ``|tau_i qd_i|`` over all three joints.
"""

from __future__ import annotations

import math
from typing import Any

from optimization.arm.pipeline import ArmOptimized
from optimization.core.motion import sample_times
from scara import J_PER_KWH, Scara, mechanical_energy_j
from tpp.core.plan import Candidate
from tpp.cspace.planner import ArmPlan, tip_points
from tpp.metrics import motion_metrics

__all__ = ["arm_result_document", "trajectory_block"]


def _candidate_json(c: Candidate) -> dict[str, Any]:
    """An entry of ``path.candidates``: one traverse height and elbow pair."""
    assert c.elbows is not None
    return {
        "tip_z": c.tip_z_m,
        "elbows": list(c.elbows),
        "tried": c.tried,
        "joint_length": c.length if math.isfinite(c.length) else None,
        "estimated_time": c.estimated_s if math.isfinite(c.estimated_s) else None,
    }


def trajectory_block(optimized: ArmOptimized, robot: Scara, dt_s: float) -> dict[str, Any]:
    """The ``trajectory`` block of ``optimized`` sampled every ``dt_s``, and its ``metrics``."""
    from optimization.core.limits import efforts

    motion = optimized.motion
    t = sample_times(motion.duration_s, dt_s)
    q, qd, qdd, qddd = motion.evaluate(t)
    tau = efforts(robot, optimized.limits, q, qd, qdd)
    ee = tip_points(robot, q)
    metrics = motion_metrics(t, ee, qd[:, :2], qdd[:, :2], qddd[:, :2], tau[:, :2])
    energy = mechanical_energy_j(t, tau, qd)
    metrics["energy_j"] = energy
    metrics["energy_kwh"] = energy / J_PER_KWH
    return {
        "trajectory": {
            "dt": float(dt_s),
            "duration": float(motion.duration_s),
            "t": t.tolist(),
            "q": q.tolist(),
            "qd": qd.tolist(),
            "qdd": qdd.tolist(),
            "qddd": qddd.tolist(),
            "tau": tau.tolist(),
            "ee": ee.tolist(),
            "metrics": metrics,
        },
        "metrics": metrics,
    }


def arm_result_document(
    plan: ArmPlan,
    *,
    robot: Scara,
    optimized: ArmOptimized | None,
    dt_s: float,
    resolution_rad: float,
    plan_s: float,
    total_s: float,
) -> dict[str, Any]:
    """The version-2 result document of a plan and, when given, its certified trajectory."""
    doc: dict[str, Any] = {"version": 2, "status": "ok", "method": plan.method.value}
    params: dict[str, Any] = {"waypoints": "shortcut", "resolution_rad": resolution_rad}
    if plan.alpha is not None:
        params["alpha"] = plan.alpha
    if optimized is not None:
        params["payload_kg"] = optimized.limits.payload_kg
    doc["parameters"] = params
    doc["path"] = {
        "points": plan.points.tolist(),
        "q": plan.q.tolist(),
        "length": plan.length,
        "tip_z": plan.tip_z_m,
        "elbows": list(plan.elbows),
        "candidates": [_candidate_json(c) for c in plan.candidates],
    }
    metrics: dict[str, Any] = {
        "distance_m": plan.length,
        "points": int(plan.points.shape[0]),
        "compute_time_s": plan.compute_time_s,
    }
    timing = {"plan": plan_s}
    if optimized is not None:
        block = trajectory_block(optimized, robot, dt_s)
        doc["trajectory"] = block["trajectory"]
        doc["limits"] = optimized.limits.to_json()
        metrics = {**block["metrics"], "compute_time_s": plan.compute_time_s}
        doc["optimization"] = {
            "status": optimized.status.value,
            "route": optimized.route.value,
            "solver": dict(optimized.solver),
            "certificate": optimized.certificate.to_json(),
            "notes": list(optimized.notes),
        }
        timing.update({k: float(v) for k, v in optimized.timing_s.items()})
    doc["metrics"] = metrics
    timing["total"] = total_s
    doc["timing"] = timing
    return doc
