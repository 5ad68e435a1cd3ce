"""The result file of the plane (version 1, ``docs/formats.md``): the part of the one result
builder (:func:`optimization.result.result_document`) for a plan of the tool point.

:func:`plane_document` assembles a plan (:class:`tpp.PlanResult`) and, unless the run stopped at
the path, the optimisation stage's :class:`~optimization.core.outcome.Outcome` into the result
document: ``path``, ``parameters``, the path's paper-style ``metrics``, and ``trajectory``,
``limits`` and ``optimization`` (status, route, solver, corridor, certificate margins, detour)
from the outcome.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from optimization.core.certificate import Certificate
from optimization.core.outcome import Outcome
from optimization.core.samples import trajectory_metrics
from optimization.errors import CertificationError
from optimization.plane.corridor import DiskCorridor
from optimization.result.common import finite_or_none, knots_json, solver_json
from scara import Scara
from tpp.core.plan import Candidate, Method, PlanResult
from tpp.metrics import path_metrics
from tpp.plane.planner import PRM_RADIUS_M, PRM_SAMPLES

__all__ = [
    "certificate_json",
    "optimization_json",
    "plan_parameters",
    "plane_document",
    "trajectory_json",
]

#: The certificate's margins as version-1 files name them, in order: (file key, certificate key).
_MARGINS = (
    ("joint_position_rad", "joint_position_rad"),
    ("velocity", "velocity"),
    ("acceleration", "acceleration"),
    ("jerk", "jerk"),
    ("torque", "effort"),
    ("clearance_m", "clearance_m"),
    ("map_m", "map_m"),
    ("reach_m", "reach_m"),
    ("corridor_m", "corridor_m"),
)


def _candidate_json(c: Candidate) -> dict[str, Any]:
    """An entry of the ``alternatives`` list that ``--objective time`` weighed."""
    assert c.path is not None and c.elbows is not None
    return {
        "signature": str(c.path.signature),
        "elbow": c.elbows[0],
        "length": c.path.length,
        "points": c.path.points.tolist(),
        "estimated_duration": c.estimated_s if math.isfinite(c.estimated_s) else None,
        "certified_duration": c.certified_s,
        "default": c.default,
        "chosen": c.chosen,
    }


def trajectory_json(optimized: Outcome) -> dict[str, Any]:
    """The ``trajectory`` block, with its own ``metrics`` (the optimisation stage's wall time as
    their ``compute_time_s``).

    Raises
    ------
    CertificationError
        If there is no certified trajectory (status FAILED).
    """
    if optimized.trajectory is None:
        raise CertificationError(f"no certified trajectory: {optimized.detail}")
    out = optimized.trajectory.to_json()
    out["metrics"] = trajectory_metrics(optimized.trajectory, compute_time_s=optimized.times.total)
    out["knots"] = knots_json(optimized.certified_motion)
    return out


def certificate_json(cert: Certificate) -> dict[str, Any]:
    """The ``optimization.certificate`` block: ok, the sampling step and count, the margins (the
    sampled slacks, ``docs/formats.md``) and the failures."""
    margins = cert.margins
    return {
        "ok": cert.ok,
        "dt": cert.dt_s,
        "samples": cert.num_samples,
        "margins": {key: finite_or_none(margins[k]) for key, k in _MARGINS if k in margins},
        "failures": list(cert.failures),
    }


def optimization_json(optimized: Outcome) -> dict[str, Any]:
    """The ``optimization`` block: how the trajectory was made, deterministic (no wall times).

    Keys: ``status``, ``route``, ``duration``, ``reference_duration`` (toppra's optimum),
    ``duration_ratio``, ``solver`` (name, status, attempts, control points, order, or None),
    ``corridor`` (status, disks, smallest radius), ``certificate`` (ok, dt, slacks), ``detail``,
    ``detour`` (extra margin and points of a re-planned path, or None). Non-finite numbers become
    None.
    """
    corridor = optimized.corridor
    assert isinstance(corridor, DiskCorridor)
    return {
        "status": optimized.status.value,
        "route": "" if optimized.route is None else optimized.route.value,
        "duration": finite_or_none(optimized.duration_s),
        "reference_duration": finite_or_none(optimized.reference_duration_s),
        "duration_ratio": finite_or_none(optimized.duration_ratio),
        "solver": None
        if optimized.solver is None
        else solver_json(optimized.solver, attempts=True),
        "corridor": {
            "status": corridor.status.value,
            "disks": corridor.num_disks,
            "min_radius": finite_or_none(corridor.min_radius_m),
        },
        "certificate": None
        if optimized.certificate is None
        else certificate_json(optimized.certificate),
        "detail": optimized.detail,
        "detour": None
        if optimized.detour is None
        else {
            "extra_margin": optimized.detour.extra_margin_m,
            "points": optimized.detour.points.tolist(),
        },
    }


def plan_parameters(planned: PlanResult) -> dict[str, Any]:
    """The ``parameters`` block of a version-1 result file: the planner's options."""
    out: dict[str, Any] = {"waypoints": planned.waypoints.value}
    if planned.method is Method.TPP:
        out["alpha"] = planned.alpha
    if planned.method is Method.PRM:
        samples, radius = planned.prm if planned.prm is not None else (PRM_SAMPLES, PRM_RADIUS_M)
        out.update(seed=planned.seed, samples=samples, radius_m=radius)
    out.update(planned.constraints)
    return out


def plane_document(
    planned: PlanResult,
    *,
    robot: Scara,
    optimized: Outcome | None = None,
    plan_s: float | None = None,
    total_s: float | None = None,
    candidates: Sequence[Candidate] = (),
) -> dict[str, Any]:
    """Return the result document of one run (see ``docs/formats.md``, result file).

    Parameters
    ----------
    planned : PlanResult
        The planner's path; its points are ``path.points``.
    robot : Scara, keyword-only
        The arm, for the path's paper-style ``metrics`` (joint angles by IK, energy).
    optimized : Outcome, keyword-only
        The certified trajectory; None for a path-only run (``--no-optimize``), which then has no
        ``trajectory``, ``limits`` and ``optimization`` blocks.
    plan_s, total_s : float, keyword-only
        Wall times of the planning (scenario reading included) and of the whole run [s], measured
        by the caller. With them the document gets its ``timing`` block: ``plan``, the
        optimisation stage's ``optimize`` and ``parameterize`` (when ``optimized`` is given) and
        ``total``. Without them it has none.
    candidates : sequence of Candidate, keyword-only
        What ``--objective time`` weighed (:func:`optimization.plane.objective.fastest_motion`);
        they become the ``alternatives`` list. Without them, the planner's alternatives (when it was
        asked for some) are listed with their signatures.

    Returns
    -------
    dict
        JSON-ready (lists and floats), keys in the documented order.

    Raises
    ------
    CertificationError
        If ``optimized`` holds no certified trajectory.
    """
    doc: dict[str, Any] = {
        "version": 1,
        "status": "ok",
        "method": planned.method.value,
        "parameters": plan_parameters(planned),
        "path": {"points": planned.points.tolist(), "length": planned.length},
    }
    if planned.signature is not None:
        doc["path"]["signature"] = str(planned.signature)
    if optimized is not None:
        doc["trajectory"] = trajectory_json(optimized)
        doc["limits"] = optimized.limits.to_json()
        doc["optimization"] = optimization_json(optimized)
    doc["metrics"] = path_metrics(planned.points, robot, compute_time_s=planned.compute_time_s)
    if candidates:
        doc["alternatives"] = [_candidate_json(c) for c in candidates]
    elif planned.alternatives:
        doc["alternatives"] = [
            {"signature": str(a.signature), "length": a.length, "points": a.points.tolist()}
            for a in planned.alternatives
        ]
    if plan_s is not None and total_s is not None:
        stage = {}
        if optimized is not None:
            t = optimized.times
            stage = {
                "optimize": t.corridor + t.optimize + t.certify,
                "parameterize": t.parameterize,
            }
        doc["timing"] = {"plan": float(plan_s), **stage, "total": float(total_s)}
    return doc
