"""The result file of a pick-and-place cycle (``docs/formats.md``, "Result of a cycle").

``legs``: one entry per leg, ``{"from", "to", "payload_kg", "path", "trajectory",
"optimization", "activity"}``, the blocks as in a version-2 plan (each leg's ``t`` from 0;
``path`` holds the whole leg's waypoints, stations included, and the traverse heights tried;
``optimization`` adds the arch's ``blend``; ``activity`` is where the time goes,
:mod:`optimization.cycle.activity`); ``limits`` once; ``cycle_time_s``; ``thermal``: the RMS
efforts over the repeated cycle against the rated continuous ones and, when enforced, the
remedy.
"""

from __future__ import annotations

import math
from typing import Any

from optimization.core.outcome import Outcome
from optimization.cycle.activity import active_limits
from optimization.cycle.legs import LegMotion
from optimization.cycle.plan import CycleResult
from optimization.result.arm import class_json, optimization_json, trajectory_block
from scara import Scara
from tpp.core.plan import Candidate
from tpp.cspace.checker import prisms_of
from tpp.cspace.classes import ArmClassPath

__all__ = ["cycle_document", "leg_json"]


def _candidate_json(c: Candidate) -> dict[str, object]:
    """An entry of a leg's ``path.candidates``: one traverse height."""
    return {
        "tip_z": c.tip_z_m,
        "planned": c.planned,
        "estimated_time": c.estimated_s if math.isfinite(c.estimated_s) else None,
        "certified_time": c.certified_s,
        "blend": c.blend,
    }


def _leg_optimization_json(optimized: Outcome, blend: float | None) -> dict[str, Any]:
    """A leg's ``optimization`` block: as a version-2 plan's, with the arch's ``blend``."""
    block = optimization_json(optimized)
    return {"status": block["status"], "route": block["route"], "blend": blend, **block}


def leg_json(
    lm: LegMotion, dwell: float, *, robot: Scara, prisms: Any, margin_m: float, dt_s: float
) -> dict[str, Any]:
    """One entry of a cycle result's ``legs``: the leg's path, trajectory, optimisation, the
    limits it is active at, metrics, and its rest after (``dwell_s``)."""
    opt = lm.optimized
    block = trajectory_block(opt, dt_s)
    assert opt.motion is not None
    activity = active_limits(opt.motion, robot, opt.limits, prisms, margin_m)
    plan = lm.plan
    out: dict[str, Any] = {
        "from": lm.leg.start.id,
        "to": lm.leg.end.id,
        "payload_kg": lm.leg.payload_kg,
        "dwell_s": dwell,
        "path": {
            "points": plan.points.tolist(),
            "q": plan.q.tolist(),
            "length": plan.length,
            "tip_z": plan.tip_z_m,
            "elbows": list(plan.elbows),
            "candidates": [_candidate_json(c) for c in lm.candidates],
        },
        "trajectory": block["trajectory"],
        "optimization": _leg_optimization_json(opt, lm.blend),
        "activity": activity.to_json(),
        "metrics": block["metrics"],
    }
    if plan.signature is not None:
        out["path"]["signature"] = str(plan.signature)
        out["alternatives"] = [
            class_json(a) for a in plan.alternatives if isinstance(a, ArmClassPath)
        ]
    return out


def cycle_document(
    result: CycleResult, *, robot: Scara, dt_s: float, total_s: float
) -> dict[str, Any]:
    """The result document of a planned and timed cycle."""
    scenario = result.scenario
    prisms = prisms_of(scenario)
    legs = [
        leg_json(
            lm, dwell, robot=robot, prisms=prisms, margin_m=scenario.safety_margin_m, dt_s=dt_s
        )
        for lm, dwell in zip(result.legs, result.leg_dwells(), strict=True)
    ]
    thermal: dict[str, Any] = result.thermal.to_json()
    if result.fix is not None:
        thermal["enforced"] = {
            "kind": result.fix.kind,
            "scale": result.fix.scale,
            "extra_dwell_s": result.fix.extra_dwell_s,
        }
    first = result.legs[0].optimized
    return {
        "version": 2,
        "status": "ok",
        "method": result.legs[0].plan.method.value,
        "parameters": {"dt": dt_s, "closed": scenario.cycle.closed},
        "legs": legs,
        "limits": first.limits.to_json(),
        "cycle_time_s": result.cycle_time_s,
        "dwell_s": scenario.cycle.dwell_s() + result.extra_dwell_s,
        "thermal": thermal,
        "timing": {"plan_and_time": result.compute_time_s, "total": total_s},
    }
