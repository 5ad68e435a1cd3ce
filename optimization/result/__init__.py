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
from optimization.solve import Objective, Solution
from scara import Scara
from tpp.core.plan import Candidate, PlanResult
from tpp.cspace.planner import ArmPlan
from tpp.problem.scene import Scene

__all__ = ["dumps_result", "result_document", "write_result"]


def result_document(
    planned: Solution | PlanResult | CycleResult,
    *,
    robot: Scara | None = None,
    optimized: Outcome | None = None,
    dt_s: float | None = None,
    plan_s: float | None = None,
    total_s: float | None = None,
    candidates: Sequence[Candidate] = (),
    scenario: Scene | None = None,
) -> dict[str, Any]:
    """Return the result document of one run (``docs/formats.md``).

    Parameters
    ----------
    planned : Solution, PlanResult, ArmPlan or CycleResult
        What :func:`optimization.solve` returned (its plan, outcome, candidates and wall times
        are used); or the planner's path (``path.points``); or a cycle's planned and timed legs.
    robot : Scara, keyword-only
        The arm (the path's paper-style metrics in the plane); default ``Scara()``.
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
        What ``--objective time`` weighed, listed as ``alternatives``.
    scenario : Scene, keyword-only
        The problem, written as the ``scenario`` block (what ``scara-tpp export`` certifies
        against); a solution's and a cycle's own by default.

    Raises
    ------
    CertificationError
        If ``optimized`` holds no certified trajectory.
    """
    robot = robot or Scara()
    if isinstance(planned, Solution):
        solution = planned
        inner: PlanResult | CycleResult | None = solution.cycle or solution.planned
        if inner is None:
            raise ValueError("solution: neither a plan nor a cycle")
        doc = result_document(
            inner,
            robot=robot,
            optimized=solution.outcome,
            dt_s=dt_s,
            plan_s=solution.plan_s if plan_s is None else plan_s,
            total_s=solution.total_s if total_s is None else total_s,
            candidates=solution.candidates,
            scenario=scenario or solution.scenario,
        )
        if solution.objective is Objective.TIME:
            doc["parameters"]["objective"] = "time"
        return doc
    step = dt_s if dt_s is not None else (optimized.dt_s if optimized is not None else 0.01)
    if isinstance(planned, CycleResult):
        doc = cycle_document(planned, robot=robot, dt_s=step, total_s=total_s or 0.0)
        return _with_scenario(doc, scenario or planned.scenario)
    if isinstance(planned, ArmPlan):
        doc = arm_document(
            planned,
            robot=robot,
            optimized=optimized,
            dt_s=step,
            plan_s=plan_s or 0.0,
            total_s=total_s or 0.0,
            candidates=candidates,
        )
        return _with_scenario(doc, scenario)
    doc = plane_document(
        planned,
        robot=robot,
        optimized=optimized,
        plan_s=plan_s,
        total_s=total_s,
        candidates=candidates,
    )
    return _with_scenario(doc, scenario)


def _with_scenario(doc: dict[str, Any], scenario: Scene | None) -> dict[str, Any]:
    if scenario is not None:
        doc["scenario"] = scenario.to_json()
    return doc
