"""The result file: one builder for every problem, one writer.

:func:`result_document` assembles what a run produced into the documented JSON document
(``docs/formats.md``), with a part per problem: a plan of the tool point (version 1,
:mod:`optimization.result.plane`), of the whole arm (version 2, :mod:`optimization.result.arm`),
or a pick-and-place cycle (:mod:`optimization.result.cycle`). :func:`write_result` writes any of
them atomically. The command line, the examples and the benchmarks all go through these, so the
file is the same whoever writes it.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from optimization.core.outcome import Outcome
from optimization.cycle.plan import CycleResult
from optimization.result.arm import arm_document
from optimization.result.common import dumps_result, write_result
from optimization.result.cycle import cycle_document
from optimization.result.plane import plane_document
from scara import Scara
from tpp.core.plan import Candidate, PlanResult
from tpp.cspace.planner import ArmPlan

__all__ = ["dumps_result", "result_document", "write_result"]


def result_document(
    planned: PlanResult | CycleResult,
    *,
    robot: Scara,
    optimized: Outcome | None = None,
    dt_s: float | None = None,
    plan_s: float | None = None,
    total_s: float | None = None,
    candidates: Sequence[Candidate] = (),
) -> dict[str, Any]:
    """Return the result document of one run (``docs/formats.md``).

    Parameters
    ----------
    planned : PlanResult, ArmPlan or CycleResult
        The planner's path (``path.points``); for a cycle, its planned and timed legs.
    robot : Scara, keyword-only
        The arm (the path's paper-style metrics in the plane).
    optimized : Outcome, keyword-only
        The certified trajectory; None for a path-only run (``--no-optimize``), which then has no
        ``trajectory``, ``limits`` and ``optimization`` blocks.
    dt_s : float, keyword-only
        The sampling step of the written trajectory [s]; default the outcome's (the plane), or
        0.01 s.
    plan_s, total_s : float, keyword-only
        Wall times of the planning (scenario reading included) and of the whole run [s], measured
        by the caller, for the ``timing`` block (the plane: none without them).
    candidates : sequence of Candidate, keyword-only
        The plane: what ``--objective time`` weighed, listed as ``alternatives``.

    Raises
    ------
    CertificationError
        If ``optimized`` holds no certified trajectory.
    """
    step = dt_s if dt_s is not None else (optimized.dt_s if optimized is not None else 0.01)
    if isinstance(planned, CycleResult):
        return cycle_document(planned, robot=robot, dt_s=step, total_s=total_s or 0.0)
    if isinstance(planned, ArmPlan):
        return arm_document(
            planned,
            robot=robot,
            optimized=optimized,
            dt_s=step,
            plan_s=plan_s or 0.0,
            total_s=total_s or 0.0,
        )
    return plane_document(
        planned,
        robot=robot,
        optimized=optimized,
        plan_s=plan_s,
        total_s=total_s,
        candidates=candidates,
    )
