"""The result file: one builder for the documented JSON document, one writer.

:func:`result_document` assembles a plan (:class:`tpp.PlanResult`) and, unless the run stopped at
the path, the optimisation stage's outcome (:class:`optimization.plane.outcome.Optimized`) into the
result document of ``docs/formats.md`` (version 1). :func:`write_result` writes it atomically.
The command line, the examples and the benchmarks all go through these two functions, so the
file is the same whoever writes it.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from optimization.plane.outcome import Optimized
from scara import Scara
from tpp.core.plan import Candidate, Method, PlanResult
from tpp.metrics import path_metrics
from tpp.plane.planner import PRM_RADIUS_M, PRM_SAMPLES
from tpp.problem.files import write_atomic

__all__ = ["RESULT_VERSION", "dumps_result", "result_document", "write_result"]

#: The ``version`` of the result files this module writes.
RESULT_VERSION = 1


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


def result_document(
    planned: PlanResult,
    *,
    robot: Scara,
    optimized: Optimized | None = None,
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
    optimized : Optimized, keyword-only
        The certified trajectory; None for a path-only run (``--no-optimize``), which then has no
        ``trajectory``, ``limits`` and ``optimization`` blocks.
    plan_s, total_s : float, keyword-only
        Wall times of the planning (scenario reading included) and of the whole run [s], measured
        by the caller. With them the document gets its ``timing`` block: ``plan``, the
        optimisation stage's ``optimize`` and ``parameterize`` (when ``optimized`` is given) and
        ``total``. Without them it has none.
    candidates : sequence of Candidate, keyword-only
        What ``--objective time`` weighed (:func:`optimization.plane.objective.fastest_motion`); they
        become the ``alternatives`` list. Without them, the planner's alternatives (when it was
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
        "version": RESULT_VERSION,
        "status": "ok",
        "method": planned.method.value,
        "parameters": plan_parameters(planned),
        "path": {"points": planned.points.tolist(), "length": planned.length},
    }
    if planned.signature is not None:
        doc["path"]["signature"] = str(planned.signature)
    if optimized is not None:
        doc["trajectory"] = optimized.trajectory_json()
        doc["limits"] = optimized.limits_json()
        doc["optimization"] = optimized.summary_json()
    doc["metrics"] = path_metrics(planned.points, robot, compute_time_s=planned.compute_time_s)
    if candidates:
        doc["alternatives"] = [_candidate_json(c) for c in candidates]
    elif planned.alternatives:
        doc["alternatives"] = [
            {"signature": str(a.signature), "length": a.length, "points": a.points.tolist()}
            for a in planned.alternatives
        ]
    if plan_s is not None and total_s is not None:
        stage = optimized.timing_json() if optimized is not None else {}
        doc["timing"] = {"plan": float(plan_s), **stage, "total": float(total_s)}
    return doc


def dumps_result(doc: Mapping[str, Any]) -> str:
    """Return the text of a result file: JSON, one space indent, no NaN or Infinity.

    Raises
    ------
    ValueError
        If the document holds a non-finite number (never written).
    """
    return json.dumps(doc, indent=1, allow_nan=False) + "\n"


def write_result(path: str | os.PathLike[str], doc: Mapping[str, Any]) -> Path:
    """Write a result document to ``path`` atomically (:func:`tpp.problem.files.write_atomic`).

    Returns
    -------
    Path
        The absolute path written.
    """
    return write_atomic(path, dumps_result(doc))
