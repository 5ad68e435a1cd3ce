"""The result file of a replan: a result file of the same version whose trajectory is the whole
motion as executed from t = 0, with a ``replan`` block (``docs/formats.md``).

- ``unchanged``: the old result, with the new cell as its ``scenario`` and the remainder's
  certificate in the new cell as ``optimization.certificate`` (the old one when the warm
  replanner's quick check answered, :mod:`optimization.replan.warm`);
- ``continued`` and ``stopped`` with the goal reached: the result of the motion planned from rest
  (its ``path``: the new plan from the junction or from the stop), whose ``trajectory`` and
  ``optimization.certificate`` are replaced by the executed motion's;
- ``stopped`` short of the goal: the old result (its path, along which the arm stopped), with
  the executed motion's trajectory and certificate.
"""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from typing import Any

from optimization.core.outcome import Outcome as MotionOutcome
from optimization.core.outcome import Route, Status
from optimization.replan.motions import Densified
from optimization.replan.search import Outcome, Replanned
from optimization.result import arm as arm_result
from optimization.result import plane as plane_result
from optimization.result import result_document
from scara.drake_model import cached_drake_model

__all__ = ["replan_document"]


def replan_document(
    replanned: Replanned, old: Mapping[str, Any], *, dt_s: float = 0.01
) -> dict[str, Any]:
    """The result document of ``replanned`` (module docstring); ``old`` is the result file that
    was being executed.

    Raises
    ------
    ValueError
        For an ``unavoidable`` answer, which has no motion to write.
    """
    if replanned.outcome is Outcome.UNAVOIDABLE:
        raise ValueError(f"unavoidable: {replanned.collision}")
    if replanned.old is not None and replanned.old.is_cycle:
        return _cycle_document(replanned, old, dt_s)
    motion, cert = replanned.motion, replanned.certificate
    if motion is None:
        raise ValueError("no motion to write")
    version = int(old["version"])
    if replanned.outcome is Outcome.UNCHANGED:
        doc = copy.deepcopy(dict(old))
    elif replanned.solution is not None:
        doc = result_document(replanned.solution, dt_s=dt_s)
    else:
        doc = copy.deepcopy(dict(old))
    doc["scenario"] = replanned.scenario.to_json()
    assert replanned.old is not None
    piece = replanned.old.pieces[0]
    robot = replanned.old.robot
    executed = MotionOutcome(
        Status.OPTIMIZED,
        Route.KTO,
        Densified(motion, replanned.junction_s),
        piece.limits,
        cert,
        robot,
        dt_s=dt_s,
        sample_efforts=cached_drake_model(robot).inverse_dynamics if version == 1 else None,
    )
    if replanned.outcome is not Outcome.UNCHANGED:
        if version == 1:
            doc["trajectory"] = plane_result.trajectory_json(executed)
        else:
            block = arm_result.trajectory_block(executed, dt_s)
            doc["trajectory"], doc["metrics"] = block["trajectory"], block["metrics"]
    if cert is not None:  # None: unchanged by the quick check, the old certificate stands
        certificate = (
            plane_result.certificate_json(cert)
            if version == 1
            else arm_result.certificate_json(cert)
        )
        doc.setdefault("optimization", {})["certificate"] = certificate
    doc["replan"] = replanned.block()
    return doc


def _cycle_document(replanned: Replanned, old: Mapping[str, Any], dt_s: float) -> dict[str, Any]:
    """A cycle's: the old document with every leg that differs replaced (the current leg: the
    old motion to the junction, then the new one, on the leg's clock; its ``path`` the new
    plan's, or the old one for a stop short of the station) and the cycle time summed again."""
    from optimization.result.cycle import leg_json
    from tpp.cspace.checker import prisms_of

    assert replanned.old is not None
    source = replanned.old
    doc = copy.deepcopy(dict(old))
    doc["scenario"] = replanned.scenario.to_json()
    prisms = prisms_of(replanned.scenario)  # type: ignore[arg-type]
    margin = replanned.scenario.safety_margin_m
    for answer in replanned.legs:
        piece = source.pieces[answer.index]
        entry = doc["legs"][answer.index]
        motion = answer.motion
        if answer.index == replanned.leg:  # the current leg: knots after the junction
            start = replanned.junction_s - _leg_start(source, answer.index)
            motion = Densified(motion, max(start, 0.0))
        executed = MotionOutcome(
            Status.OPTIMIZED,
            Route.ARCH,
            motion,
            piece.limits,
            answer.certificate,
            source.robot,
            dt_s=dt_s,
        )
        if answer.plan is not None:
            lm = dataclasses.replace(answer.plan, optimized=executed)
            block = leg_json(
                lm, entry["dwell_s"], robot=source.robot, prisms=prisms, margin_m=margin, dt_s=dt_s
            )
            block["from"], block["to"] = entry["from"], entry["to"]
            doc["legs"][answer.index] = block
        else:
            block = arm_result.trajectory_block(executed, dt_s)
            entry["trajectory"], entry["metrics"] = block["trajectory"], block["metrics"]
            entry["optimization"]["certificate"] = arm_result.certificate_json(answer.certificate)
    old_moving = sum(p.duration_s for p in source.pieces)
    new_moving = sum(leg["trajectory"]["duration"] for leg in doc["legs"])
    doc["cycle_time_s"] = float(old["cycle_time_s"]) - old_moving + new_moving
    doc["replan"] = replanned.block()
    return doc


def _leg_start(source: Any, index: int) -> float:
    """Where leg ``index`` starts on the cycle's clock [s]."""
    return float(sum(p.duration_s + p.dwell_after_s for p in source.pieces[:index]))
