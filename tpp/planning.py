"""One planning entry for every problem: :func:`plan_path` (a status) and :func:`plan` (raises).

The scenario's type picks the planning space: a version-1 :class:`~tpp.problem.scenario.Scenario`
is planned in the plane (:mod:`tpp.plane.planner`: the tool point among the true shapes), a
version-2 :class:`~tpp.problem.scenario3d.Scenario3D` in configuration space
(:mod:`tpp.cspace.planner`: the whole arm, one map per quill height). Both return a
:class:`~tpp.core.plan.PlanResult` (for the whole arm an :class:`~tpp.cspace.planner.ArmPlan`). A
pick-and-place cycle is planned and timed leg by leg, each leg's traverse height chosen by the
certified time, so it goes through the optimisation stage (``optimization.solve``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from scara import Scara
from tpp.core.homotopy import Side, Signature
from tpp.core.plan import Method, PlanResult, PlanStatus, PrmFailedError, Waypoints
from tpp.cspace.planner import DEFAULT_ALPHA_3D, plan_arm_path
from tpp.errors import NoPathError
from tpp.plane.planner import DEFAULT_ALPHA
from tpp.plane.planner import plan_path as plan_plane_path
from tpp.problem.cycle import CycleScenario
from tpp.problem.scenario import Scenario
from tpp.problem.scenario3d import Scenario3D
from tpp.problem.scene import Scene

__all__ = ["default_alpha", "plan", "plan_path"]


def default_alpha(scenario: Scene) -> float:
    """TPP's default relaxation for the scenario's planning space (cells of its grid)."""
    return DEFAULT_ALPHA_3D if isinstance(scenario, Scenario3D) else DEFAULT_ALPHA


def plan_path(
    scenario: Scene,
    method: Method | str = Method.TPP,
    *,
    alpha: float | None = None,
    seed: int = 0,
    waypoints: Waypoints | str = Waypoints.SHORTCUT,
    robot: Scara | None = None,
    alternatives: int = 1,
    required: Signature | str | None = None,
    sides: Mapping[str, Side] | None = None,
    **space_options: Any,
) -> PlanResult:
    """Plan ``scenario`` in its planning space (module docstring); ``status`` says whether it
    worked.

    Parameters
    ----------
    scenario : Scenario or Scenario3D
    method : {"tpp", "tpp-star", "prm"}
    alpha : float, keyword-only
        TPP's relaxation (>= 0) in cells of the space's grid; default :func:`default_alpha`.
    seed : int, keyword-only
        PRM's random seed.
    waypoints, alternatives, required, sides : keyword-only
        What ``points`` holds and the homotopy-class options (:func:`tpp.plane.planner.plan_path`,
        :func:`tpp.cspace.planner.plan_arm_path`: the arm's classes and the waypoints it takes).
    **space_options
        Options of the space's planner (:func:`tpp.plane.planner.plan_path`,
        :func:`tpp.cspace.planner.plan_arm_path`).

    Raises
    ------
    ValueError
        A bad option, an option the scenario's space does not take, or a cycle.
    """
    robot = robot or Scara()
    if isinstance(scenario, CycleScenario):
        raise ValueError(
            "a cycle is planned and timed leg by leg: use optimization.solve(scenario)"
        )
    if alpha is None:
        alpha = default_alpha(scenario)
    if isinstance(scenario, Scenario3D):
        return plan_arm_path(
            scenario,
            method,
            alpha=alpha,
            seed=seed,
            robot=robot,
            waypoints=waypoints,
            alternatives=alternatives,
            required=required,
            sides=sides,
            **space_options,
        )
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: not a scenario of a known version, got {type(scenario)!r}")
    return plan_plane_path(
        scenario,
        method,
        alpha=alpha,
        seed=seed,
        waypoints=waypoints,
        robot=robot,
        alternatives=alternatives,
        required=required,
        sides=sides,
        **space_options,
    )


def plan(scenario: Scene, method: Method | str = Method.TPP, **options: Any) -> PlanResult:
    """Plan ``scenario`` (:func:`plan_path`, same options); raise when there is no path.

    Raises
    ------
    NoPathError
        Start and goal are not connected (``PrmFailedError`` when only PRM failed).
    ValueError
        A bad option (see :func:`plan_path`).
    """
    result = plan_path(scenario, method, **options)
    if result.status is PlanStatus.PRM_FAILED:
        raise PrmFailedError(result.message)
    if result.status is PlanStatus.NO_PATH:
        raise NoPathError(result.message)
    return result
