"""The result file of a replan: a result file of the same version whose trajectory is the whole
motion as executed from t = 0, with a ``replan`` block (``docs/formats.md``).

- ``unchanged``: the old result, with the new cell as its ``scenario`` and the remainder's
  certificate in the new cell as ``optimization.certificate``;
- ``continued`` and ``stopped`` with the goal reached: the result of the motion planned from rest
  (its ``path``: the new plan from the junction or from the stop), whose ``trajectory`` and
  ``optimization.certificate`` are replaced by the executed motion's;
- ``stopped`` short of the goal: the old result (its path, along which the arm stopped), with
  the executed motion's trajectory and certificate.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from optimization.core.outcome import Outcome as MotionOutcome
from optimization.core.outcome import Route, Status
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
    motion, cert = replanned.motion, replanned.certificate
    if replanned.outcome is Outcome.UNAVOIDABLE or motion is None or cert is None:
        raise ValueError(f"unavoidable: {replanned.collision}")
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
        motion,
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
    certificate = (
        plane_result.certificate_json(cert) if version == 1 else arm_result.certificate_json(cert)
    )
    doc.setdefault("optimization", {})["certificate"] = certificate
    doc["replan"] = replanned.block()
    return doc
