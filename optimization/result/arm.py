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
from collections.abc import Sequence
from typing import Any

from optimization.core.certificate import Certificate
from optimization.core.outcome import Outcome
from optimization.result.common import finite_or_none, knots_json, solver_json
from scara import J_PER_KWH, Scara, mechanical_energy_j
from tpp.core.plan import Candidate
from tpp.core.waypoints import path_length
from tpp.cspace.classes import ArmClassPath
from tpp.cspace.planner import ArmPlan
from tpp.metrics import motion_metrics

__all__ = [
    "arm_document",
    "certificate_json",
    "class_json",
    "optimization_json",
    "trajectory_block",
]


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


def class_json(path: ArmClassPath) -> dict[str, Any]:
    """The part of an ``alternatives`` entry that describes one arm class's motion."""
    return {
        "signature": str(path.signature),
        "elbows": list(path.elbows),
        "tip_z": path.tip_z_m,
        "length": path.length,
        "joint_length": path_length(path.traverse),
        "points": path.points.tolist(),
        "q": path.q.tolist(),
        "estimated_duration": finite_or_none(path.estimated_s),
    }


def _weighed_json(c: Candidate) -> dict[str, Any]:
    """An entry of the ``alternatives`` list that ``--objective time`` weighed."""
    assert isinstance(c.path, ArmClassPath)
    return {
        **class_json(c.path),
        "certified_duration": c.certified_s,
        "default": c.default,
        "chosen": c.chosen,
    }


def trajectory_block(optimized: Outcome, dt_s: float) -> dict[str, Any]:
    """The ``trajectory`` block of ``optimized`` sampled every ``dt_s`` with its ``metrics``, and
    those metrics (``{"trajectory": ..., "metrics": ...}``)."""
    traj = optimized.sampled(dt_s)
    t, qd, tau = traj.t, traj.qd, traj.tau
    metrics = motion_metrics(t, traj.ee, qd[:, :2], traj.qdd[:, :2], traj.qddd[:, :2], tau[:, :2])
    energy = mechanical_energy_j(t, tau, qd)
    metrics["energy_j"] = energy
    metrics["energy_kwh"] = energy / J_PER_KWH
    knots = knots_json(optimized.certified_motion)
    return {
        "trajectory": {**traj.to_json(), "metrics": metrics, "knots": knots},
        "metrics": metrics,
    }


def certificate_json(cert: Certificate) -> dict[str, Any]:
    """The ``optimization.certificate`` block: ok, the sampling step, the samples with the
    breakpoints, each body's certified and sampled smallest clearance (null without an obstacle),
    the limit ratios between samples, the failures and, for a leg, the vertical drift."""
    out: dict[str, Any] = {
        "ok": cert.ok,
        "dt": cert.dt_s,
        "samples": cert.num_points,
        "clearance_m": {k: finite_or_none(v) for k, v in cert.group("clearance_m").items()},
        "sampled_clearance_m": {
            k: finite_or_none(v) for k, v in cert.group("sampled_clearance_m").items()
        },
        "limit_ratios": {k: list(v) for k, v in cert.ratios.items()},
        "reasons": list(cert.failures),
    }
    out.update(cert.group("vertical"))
    return out


def optimization_json(optimized: Outcome) -> dict[str, Any]:
    """The ``optimization`` block: status, route, solver, certificate and notes."""
    assert optimized.route is not None and optimized.certificate is not None
    return {
        "status": optimized.status.value,
        "route": optimized.route.value,
        "solver": {} if optimized.solver is None else solver_json(optimized.solver, attempts=False),
        "certificate": certificate_json(optimized.certificate),
        "notes": list(optimized.notes),
    }


def timing_json(optimized: Outcome) -> dict[str, float]:
    """The optimisation stage's entries of the ``timing`` block [s]."""
    t = optimized.times
    return {"parameterize": t.parameterize, "certify": t.certify, "optimize": t.optimize}


def arm_document(
    plan: ArmPlan,
    *,
    robot: Scara,
    optimized: Outcome | None,
    dt_s: float,
    plan_s: float,
    total_s: float,
    candidates: Sequence[Candidate] = (),
) -> dict[str, Any]:
    """The version-2 result document of a plan and, when given, its certified trajectory;
    ``candidates``: what ``--objective time`` weighed (the ``alternatives`` list)."""
    doc: dict[str, Any] = {"version": 2, "status": "ok", "method": plan.method.value}
    params: dict[str, Any] = {
        "waypoints": plan.waypoints.value,
        "resolution_rad": plan.resolution_rad,
    }
    if plan.alpha is not None:
        params["alpha"] = plan.alpha
    if optimized is not None:
        params["payload_kg"] = optimized.limits.payload_kg
    params.update(plan.constraints)
    doc["parameters"] = params
    doc["path"] = {
        "points": plan.points.tolist(),
        "q": plan.q.tolist(),
        "length": plan.length,
        "tip_z": plan.tip_z_m,
        "elbows": list(plan.elbows),
        "candidates": [_candidate_json(c) for c in plan.candidates],
    }
    if plan.signature is not None:
        doc["path"]["signature"] = str(plan.signature)
    metrics: dict[str, Any] = {
        "distance_m": plan.length,
        "points": int(plan.points.shape[0]),
        "compute_time_s": plan.compute_time_s,
    }
    timing = {"plan": plan_s}
    if optimized is not None:
        block = trajectory_block(optimized, dt_s)
        doc["trajectory"] = block["trajectory"]
        doc["limits"] = optimized.limits.to_json()
        metrics = {**block["metrics"], "compute_time_s": plan.compute_time_s}
        doc["optimization"] = optimization_json(optimized)
        timing.update(timing_json(optimized))
    doc["metrics"] = metrics
    if candidates:
        doc["alternatives"] = [_weighed_json(c) for c in candidates]
    elif plan.alternatives:
        doc["alternatives"] = [
            class_json(a) for a in plan.alternatives if isinstance(a, ArmClassPath)
        ]
    timing["total"] = total_s
    doc["timing"] = timing
    return doc
