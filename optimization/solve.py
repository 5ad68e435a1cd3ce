"""One optimisation entry for every problem, and one call that plans and optimises.

:func:`optimize` turns a plan into a certified trajectory: a version-1 plan of the tool point
(:func:`optimization.plane.pipeline.optimize`: the corridor of disks, KTO, toppra, the
certificate) or a version-2 plan of the whole arm (:func:`optimization.arm.pipeline.optimize_arm`:
the blended polyline, KTO in proven-free boxes, the certificate). Both return an
:class:`~optimization.core.outcome.Outcome`.

:func:`solve` does the whole job for any scenario :func:`tpp.load_scenario` reads: it plans
(:func:`tpp.plan`), optimises (or, with ``objective="time"``, weighs the best homotopy classes and
elbow branches by their certified time), and for a pick-and-place cycle plans and times every leg
(:func:`optimization.cycle.plan.plan_cycle`). It returns a :class:`Solution`, which
:func:`optimization.result.result_document` writes as the documented result file.
"""

from __future__ import annotations

import enum
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from numpy.typing import ArrayLike

from optimization.arm.objective import fastest_arm_motion
from optimization.arm.pipeline import optimize_arm
from optimization.core.outcome import Outcome
from optimization.cycle.plan import CycleResult, Thermal, plan_cycle
from optimization.plane.objective import fastest_motion
from optimization.plane.pipeline import optimize as optimize_plane
from scara import Scara
from tpp.core.homotopy import Side, Signature
from tpp.core.plan import Candidate, Method, PlanResult, Waypoints
from tpp.cspace.planner import ArmPlan
from tpp.planning import plan
from tpp.problem.cycle import CycleScenario
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.scene import Scene

__all__ = ["Objective", "Solution", "optimize", "solve"]


class Objective(enum.StrEnum):
    """What :func:`solve` minimises."""

    LENGTH = "length"  # the shortest path, then its certified trajectory (the default)
    TIME = "time"  # the fastest certified trajectory over classes and elbow branches


@dataclass(frozen=True)
class Solution:
    """What :func:`solve` returns: the plan and its certified motion, or a cycle's legs.

    Attributes
    ----------
    scenario : Scene
    planned : PlanResult or None
        The planner's path (an :class:`~tpp.cspace.planner.ArmPlan` for the whole arm); None for
        a cycle.
    outcome : Outcome or None
        The certified trajectory; None when only the path was asked for, or for a cycle.
    cycle : CycleResult or None
        A cycle's planned and timed legs and its thermal check.
    candidates : tuple of Candidate
        What ``objective="time"`` weighed (empty otherwise).
    objective : Objective
    plan_s, total_s : float
        Wall times of the planning and of the whole call [s] (reported, never used for a
        decision).
    """

    scenario: Scene
    planned: PlanResult | None
    outcome: Outcome | None
    cycle: CycleResult | None = None
    candidates: tuple[Candidate, ...] = ()
    objective: Objective = Objective.LENGTH
    plan_s: float = 0.0
    total_s: float = 0.0

    @property
    def duration_s(self) -> float:
        """The motion's duration, or the cycle time [s] (``nan`` without a trajectory)."""
        if self.cycle is not None:
            return self.cycle.cycle_time_s
        return self.outcome.duration_s if self.outcome is not None else float("nan")


def optimize(
    scenario: Scene,
    planned: PlanResult | ArrayLike,
    *,
    robot: Scara | None = None,
    dt_s: float = 0.01,
    **options: Any,
) -> Outcome:
    """Turn a plan into a certified rest-to-rest trajectory (module docstring).

    Parameters
    ----------
    scenario : Scenario or Scenario3D
    planned : PlanResult or (N, 2) array_like
        The planner's result (for the plane also its path points [m]).
    robot : Scara, keyword-only
        Default ``Scara()``.
    dt_s : float, keyword-only
        The sampling step of the outcome's ``trajectory`` [s].
    **options
        Options of the problem's pipeline (:func:`optimization.plane.pipeline.optimize`,
        :func:`optimization.arm.pipeline.optimize_arm`).

    Raises
    ------
    CertificationError
        If no trajectory passes its certificate.
    ValueError
        If the plan does not fit the scenario (points of another problem, another start or goal).
    """
    if isinstance(scenario, CycleScenario):
        raise ValueError("a cycle is planned and timed leg by leg: use solve(scenario)")
    if isinstance(scenario, Scenario3D):
        if not isinstance(planned, ArmPlan):
            raise ValueError("a version-2 scenario needs its ArmPlan (tpp.plan(scenario))")
        return optimize_arm(scenario, planned, robot=robot, dt_s=dt_s, **options)
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: not a scenario of a known version, got {type(scenario)!r}")
    points = planned.points if isinstance(planned, PlanResult) else planned
    return optimize_plane(scenario, points, robot=robot, dt_s=dt_s, **options)


def solve(
    scenario: Scene,
    method: Method | str = Method.TPP,
    *,
    robot: Scara | None = None,
    alpha: float | None = None,
    seed: int = 0,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    alternatives: int | None = None,
    required: Signature | str | None = None,
    sides: Mapping[str, Side] | None = None,
    objective: Objective | str = Objective.LENGTH,
    optimize_motion: bool = True,
    thermal: Thermal | str = Thermal.REPORT,
    dt_s: float = 0.01,
) -> Solution:
    """Plan and optimise ``scenario`` (module docstring).

    Parameters
    ----------
    scenario : Scenario, Scenario3D or CycleScenario
        As :func:`tpp.load_scenario` returns it.
    method : {"tpp", "tpp-star", "prm"}
    robot : Scara, keyword-only
    alpha, seed, waypoints, alternatives, required, sides : keyword-only
        The planner's options (:func:`tpp.plan`); ``alternatives`` defaults to 1, or 5 with
        ``objective="time"``.
    objective : {"length", "time"}, keyword-only
        ``time``: the fastest certified motion over the best classes and both elbow branches (the
        plane; the whole arm: over its classes, elbow branches and traverse heights,
        :mod:`optimization.arm.objective`), never slower than ``length``.
    optimize_motion : bool, keyword-only
        False: the path only (not for cycles, which are planned and timed leg by leg).
    thermal : {"report", "enforce"}, keyword-only
        Cycles: report the RMS efforts, or slow the cycle until they hold.
    dt_s : float, keyword-only
        The sampling step of the written trajectory [s].

    Raises
    ------
    NoPathError
        No collision-free path (a cycle: naming the leg).
    CertificationError
        No certified trajectory.
    ValueError
        An option that does not apply to the scenario, or a bad one (its name first).
    """
    t0 = time.perf_counter()
    robot = robot or Scara()
    objective = Objective(objective)
    timed = objective is Objective.TIME
    if timed and not optimize_motion:
        raise ValueError("objective: time needs the trajectory (optimize_motion=True)")
    if isinstance(scenario, CycleScenario):
        if not optimize_motion:
            raise ValueError("optimize_motion: a cycle is planned and timed leg by leg")
        for name, given in (
            ("class", required is not None),
            ("pass", bool(sides)),
            ("waypoints", Waypoints(waypoints) is not Waypoints.SHORTCUT),
        ):
            if given:
                raise ValueError(
                    f"{name}: not available for cycles (a class or waypoints are a motion's; a "
                    "cycle's legs go different ways)"
                )
        count = alternatives if alternatives is not None else (5 if timed else 1)
        cycle = plan_cycle(
            scenario,
            robot=robot,
            method=method,
            alpha=alpha,
            seed=seed,
            thermal=thermal,
            alternatives=count,
        )
        elapsed = time.perf_counter() - t0
        return Solution(scenario, None, None, cycle, plan_s=elapsed, total_s=elapsed)
    count = alternatives if alternatives is not None else (5 if timed else 1)
    options: dict[str, Any] = dict(alpha=alpha, seed=seed, waypoints=waypoints, robot=robot)
    if count != 1 or required is not None or sides:
        options.update(alternatives=count, required=required, sides=sides)
    planned = plan(scenario, method, **options)
    plan_s = time.perf_counter() - t0
    outcome: Outcome | None = None
    candidates: tuple[Candidate, ...] = ()
    if timed and isinstance(scenario, Scenario3D):
        assert isinstance(planned, ArmPlan)
        arm = fastest_arm_motion(scenario, planned, robot=robot, dt_s=dt_s)
        outcome, planned, candidates = arm.optimized, arm.planned, arm.candidates
    elif timed:
        assert isinstance(scenario, Scenario)
        fastest = fastest_motion(scenario, planned, robot=robot, dt_s=dt_s)
        outcome, planned, candidates = fastest.optimized, fastest.planned, fastest.candidates
    elif optimize_motion:
        outcome = optimize(scenario, planned, robot=robot, dt_s=dt_s)
    return Solution(
        scenario,
        planned,
        outcome,
        candidates=candidates,
        objective=objective,
        plan_s=plan_s,
        total_s=time.perf_counter() - t0,
    )
