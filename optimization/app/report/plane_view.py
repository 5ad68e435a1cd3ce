"""What the plane's 3D view and map draw: :class:`PlaneView`, gathered from a solution.

:func:`plane_view` collects the solution's path, the other two planners' paths on the same free
space (planned here, as the command line always compared them), the other homotopy classes, the
re-planned detour, the roadmap, the corridor and the sampled trajectory, and checks their shapes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.motion import Motion
from optimization.core.samples import SampledTrajectory
from optimization.plane.corridor import DiskCorridor
from optimization.solve import Solution
from scara import Scara
from tpp.core.plan import Method, PlanResult, PlanStatus
from tpp.planning import plan_path
from tpp.problem.scenario import Scenario

from .content import ReportError

__all__ = ["PlaneView", "plane_view"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class PlaneView:
    """What the plane's 3D view and map draw, in SI units.

    Attributes
    ----------
    scenario : Scenario
    robot : Scara
    paths : mapping of str to (N, 2) ndarray
        Paths ``(x, y)`` [m] by name (``"tpp"``, ``"tpp-star"``, ``"prm"``, ``"detour"``,
        ``"class <signature>"``), the primary first.
    primary : str
        The solution's method, whose path the trajectory follows.
    roadmap : (rows, cols) ndarray of bool or None
        Roadmap cells on ``scenario.map``'s grid, row 0 at the bottom.
    corridor : ((K, 2) ndarray, (K,) ndarray) or None
        Disk centres and radii [m].
    trajectory : SampledTrajectory or None
        The certified motion sampled (None for a path-only result).
    motion : Motion or None
        The certified motion, animated in the 3D view.
    """

    scenario: Scenario
    robot: Scara
    paths: Mapping[str, Array]
    primary: str
    roadmap: NDArray[np.bool_] | None = None
    corridor: tuple[Array, Array] | None = None
    trajectory: SampledTrajectory | None = None
    motion: Motion | None = None


def _points(name: str, value: ArrayLike) -> Array:
    """``value`` as a finite, non-empty ``(N, 2)`` float array, or raise naming ``name``."""
    a = np.asarray(value, dtype=float)
    if a.ndim != 2 or a.shape[1] != 2:
        raise ReportError(f"{name} must have shape (N, 2), got {a.shape}")
    if a.shape[0] == 0:
        raise ReportError(f"{name} is empty")
    if not np.all(np.isfinite(a)):
        raise ReportError(
            f"{name} has non-finite values at index {np.argwhere(~np.isfinite(a))[0]}"
        )
    return a


def _other_paths(scenario: Scenario, planned: PlanResult, robot: Scara) -> dict[str, Array]:
    """The other two planners' paths on the same free space (those that found one)."""
    seed = planned.seed if planned.method is Method.PRM and planned.seed is not None else 0
    out = {}
    for method in Method:
        if method is not planned.method:
            other = plan_path(scenario, method, seed=seed, robot=robot, space=planned.space)
            if other.status is PlanStatus.OK:
                out[method.value] = other.points
    return out


def plane_view(solution: Solution, robot: Scara) -> PlaneView:
    """Gather what the 3D view and the map draw (module docstring); plans the other two methods.

    Raises
    ------
    ReportError
        If the solution has no plan, its path is not a finite ``(N, 2)`` polyline, its roadmap
        is not on the map's grid, its corridor has a radius <= 0 or its outcome has no certified
        motion of two joints.
    """
    scenario, planned, outcome = solution.scenario, solution.planned, solution.outcome
    if not isinstance(scenario, Scenario) or planned is None:
        raise ReportError("planned: a plane report needs the planner's result")
    primary = planned.method.value
    paths = {primary: _points("planned.points", planned.points)}
    paths.update(_other_paths(scenario, planned, robot))
    if outcome is not None and outcome.detour is not None:  # the trajectory follows it
        paths["detour"] = _points("outcome.detour.points", outcome.detour.points)
    classes = [c.path for c in solution.candidates if c.path is not None]
    for alt in classes or list(planned.alternatives):  # each other class once
        name = f"class {alt.signature}"
        if alt.signature != planned.signature and name not in paths:
            paths[name] = _points(f"paths[{name!r}]", alt.points)
    roadmap = planned.roadmap
    if roadmap is not None:
        roadmap = np.asarray(roadmap)
        if roadmap.dtype != np.bool_ or roadmap.shape != scenario.map.shape:
            raise ReportError(
                f"planned.roadmap must be a bool array of the map's shape {scenario.map.shape}, "
                f"got {roadmap.dtype} {roadmap.shape}"
            )
    if outcome is None:
        return PlaneView(scenario, robot, paths, primary, roadmap)
    if outcome.motion is None or outcome.trajectory is None:
        raise ReportError(f"outcome: no certified motion to report ({outcome.detail})")
    if outcome.trajectory.q.shape[1] != 2:
        raise ReportError(
            f"outcome: a plane motion has 2 joints, got {outcome.trajectory.q.shape[1]}"
        )
    corridor = None
    if isinstance(outcome.corridor, DiskCorridor):
        centers, radii = outcome.corridor.centers, outcome.corridor.radii
        if radii.size and np.min(radii) <= 0:
            raise ReportError(f"outcome.corridor radii must be > 0, got {np.min(radii)!r}")
        corridor = (centers, radii)
    return PlaneView(
        scenario, robot, paths, primary, roadmap, corridor, outcome.trajectory, outcome.motion
    )
