"""A synthetic solution of the plane: the documented example scenario and a quintic joint move.

:func:`synthetic_solution` fills every part of a plane report (a plan with its roadmap, an
outcome with a corridor, a certified-looking trajectory, a certificate, solver details and stage
times) without running a planner or an optimiser; the tests and the report benchmark use it. The
report itself still plans the other two methods on the scenario, as it does for any solution.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.certificate import Certificate, Finding
from optimization.core.limits import JointLimits
from optimization.core.outcome import Outcome, Route, SolverInfo, StageTimes, Status
from optimization.plane.corridor import DiskCorridor
from optimization.solve import Solution
from scara import Scara, ik_path
from tpp.core.plan import Method, PlanResult, PlanStatus
from tpp.problem.scenario import Circle, MapSpec, Polygon, Rectangle, Scenario

__all__ = [
    "QuinticMotion",
    "synthetic_outcome",
    "synthetic_path",
    "synthetic_plan",
    "synthetic_scenario",
    "synthetic_solution",
]

Array = NDArray[np.float64]


def synthetic_scenario() -> Scenario:
    """The example scenario of ``docs/formats.md`` (without its map image)."""
    return Scenario(
        map=MapSpec(size=(0.6, 0.6), resolution_m=0.01),
        safety_margin_m=0.04,
        start=(0.15, 0.15),
        goal=(0.42, 0.33),
        obstacles=(
            Circle((0.30, 0.30), 0.04),
            Rectangle((0.45, 0.15), (0.08, 0.05), 0.3),
            Polygon(((0.10, 0.40), (0.18, 0.42), (0.14, 0.50))),
        ),
        name="example",
    )


def synthetic_path() -> Array:
    """A path around the circle's margin, start to goal, ``(4, 2)`` [m]."""
    return np.array([[0.15, 0.15], [0.24, 0.17], [0.36, 0.21], [0.42, 0.33]])


@dataclass(frozen=True)
class QuinticMotion:
    """A rest-to-rest quintic in joint space from ``q0`` to ``q1`` in ``duration_s`` (a
    :class:`~optimization.core.motion.Motion` with analytic derivatives)."""

    q0: Array
    q1: Array
    duration_s: float

    def breakpoints_s(self) -> Array:
        return np.array([0.0, self.duration_s])

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        T = self.duration_s
        s = np.clip(np.asarray(t, dtype=float).reshape(-1), 0.0, T) / T
        blend = 10 * s**3 - 15 * s**4 + 6 * s**5
        d1 = (30 * s**2 - 60 * s**3 + 30 * s**4) / T
        d2 = (60 * s - 180 * s**2 + 120 * s**3) / T**2
        d3 = (60 - 360 * s + 360 * s**2) / T**3
        dq = self.q1 - self.q0
        q = self.q0 + blend[:, None] * dq
        return q, d1[:, None] * dq, d2[:, None] * dq, d3[:, None] * dq


def _roadmap_along(scenario: Scenario, path: Array) -> NDArray[np.bool_]:
    """Cells under the path polyline (row 0 at the bottom), plus a side branch."""
    res = scenario.map.resolution_m
    grid = np.zeros(scenario.map.shape, dtype=bool)
    pts = [np.linspace(a, b, 50) for a, b in itertools.pairwise(path)]
    pts.append(np.linspace([0.24, 0.17], [0.20, 0.32], 30))
    p = np.concatenate(pts)
    grid[(p[:, 1] / res).astype(int), (p[:, 0] / res).astype(int)] = True
    return grid


def synthetic_plan(scenario: Scenario) -> PlanResult:
    """A TPP plan along :func:`synthetic_path`, with a roadmap under it (no free space map)."""
    path = synthetic_path()
    return PlanResult(
        status=PlanStatus.OK,
        method=Method.TPP,
        alpha=1.0,
        points=path,
        length=float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))),
        compute_time_s=0.002,
        roadmap=_roadmap_along(scenario, path),
    )


def _certificate(outcome: Outcome) -> Certificate:
    """A passing certificate whose rate slacks and ratios are the trajectory's own (sampled)."""
    traj = outcome.trajectory
    assert traj is not None
    lim = outcome.limits
    ratios = {
        name: tuple(float(r) for r in np.max(np.abs(x), axis=0) / getattr(lim, name))
        for name, x in (
            ("velocity", traj.qd),
            ("acceleration", traj.qdd),
            ("jerk", traj.qddd),
            ("effort", traj.tau),
        )
    }
    findings = [Finding(name, name, 1.0 - max(r)) for name, r in ratios.items()]
    findings += [
        Finding("clearance", "clearance_m", 0.004),
        Finding("corridor", "corridor_m", 0.002),
    ]
    return Certificate(
        ok=True,
        failures=(),
        failed_checks=(),
        dt_s=traj.dt_s,
        duration_s=traj.duration_s,
        num_samples=traj.num_samples,
        num_points=traj.num_samples,
        findings=tuple(findings),
        ratios=ratios,
        worst_time_s={name: 0.0 for name in ratios},
        intervals=traj.num_samples - 1,
    )


def synthetic_outcome(
    scenario: Scenario,
    *,
    robot: Scara | None = None,
    duration_s: float = 5.0,
    dt_s: float = 0.001,
) -> Outcome:
    """An optimised-looking outcome: the quintic from IK(start) to IK(goal) in ``duration_s``.

    Parameters
    ----------
    scenario : Scenario
        Gives the start and the goal.
    robot : Scara or None, keyword-only
        Default ``Scara()``.
    duration_s : float, keyword-only
        Length of the move [s].
    dt_s : float, keyword-only
        The trajectory's sampling step [s]; the last sample is at ``duration_s``.

    Returns
    -------
    Outcome
        Status OPTIMIZED on the KTO route, the robot's limits, a corridor of disks along
        :func:`synthetic_path`, SNOPT's details and a passing certificate; the torques are the
        inverse dynamics', the tool point the forward kinematics'.
    """
    robot = robot or Scara()
    q0, q1 = ik_path(robot, np.array([scenario.start, scenario.goal]))
    path = synthetic_path()
    centers = np.concatenate(
        [np.linspace(a, b, 4, endpoint=False) for a, b in itertools.pairwise(path)] + [path[-1:]]
    )
    limits = JointLimits.plane(robot)
    motion = QuinticMotion(q0, q1, float(duration_s))
    uncertified = Outcome(
        status=Status.OPTIMIZED,
        route=Route.KTO,
        motion=motion,
        limits=limits,
        certificate=None,
        robot=robot,
        dt_s=dt_s,
    )
    return Outcome(
        status=Status.OPTIMIZED,
        route=Route.KTO,
        motion=motion,
        limits=limits,
        certificate=_certificate(uncertified),
        robot=robot,
        solver=SolverInfo("SNOPT", "ok", 0.25, 1, 22, 5),
        times=StageTimes(corridor=0.01, parameterize=0.05, optimize=0.25, certify=0.04, total=0.35),
        reference_duration_s=0.8 * duration_s,
        corridor=DiskCorridor(centers, np.full(centers.shape[0], 0.025)),
        dt_s=dt_s,
    )


def synthetic_solution(duration_s: float = 5.0, *, with_trajectory: bool = True) -> Solution:
    """A full plane solution: a plan with a roadmap and, unless path-only, its outcome.

    Parameters
    ----------
    duration_s : float
        Length of the trajectory [s], sampled every 1 ms.
    with_trajectory : bool, keyword-only
        False: a path-only result (no outcome: no trajectory, corridor, certificate or solver).

    Returns
    -------
    Solution
        On :func:`synthetic_scenario` with the default ``Scara()``.
    """
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"duration_s must be a positive finite number, got {duration_s!r}")
    scenario = synthetic_scenario()
    outcome = synthetic_outcome(scenario, duration_s=duration_s) if with_trajectory else None
    return Solution(scenario, synthetic_plan(scenario), outcome, plan_s=0.002, total_s=0.36)
