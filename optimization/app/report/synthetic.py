"""Synthetic report input: the documented example scenario and a quintic joint-space move.

:func:`synthetic_report_data` fills every part of a report (three paths, a roadmap, a corridor,
a trajectory, metrics, a certificate, solver details and timing) without running a planner; the
tests and the report benchmark use it.
"""

from __future__ import annotations

import itertools

import numpy as np
from numpy.typing import NDArray

from scara import Scara, fk, ik_path, inverse_dynamics
from tpp.problem.scenario import Circle, MapSpec, Polygon, Rectangle, Scenario

from .data import ReportData, ReportTrajectory

__all__ = [
    "synthetic_path",
    "synthetic_report_data",
    "synthetic_scenario",
    "synthetic_trajectory",
]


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


def synthetic_path() -> NDArray[np.float64]:
    """A path around the circle's margin, start to goal, ``(4, 2)`` [m]."""
    return np.array([[0.15, 0.15], [0.24, 0.17], [0.36, 0.21], [0.42, 0.33]])


def synthetic_trajectory(
    scenario: Scenario,
    *,
    robot: Scara | None = None,
    duration_s: float = 5.0,
    dt_s: float = 0.001,
) -> ReportTrajectory:
    """Rest-to-rest quintic in joint space from IK(start) to IK(goal), analytic derivatives.

    Parameters
    ----------
    scenario : Scenario
        Gives the start and the goal.
    robot : Scara or None
        Default ``Scara()``.
    duration_s : float
        Length of the move [s].
    dt_s : float
        Sample period [s]; the last sample is at ``duration_s``.

    Returns
    -------
    ReportTrajectory
        With the torques of the inverse dynamics and the tool point of the forward kinematics.
    """
    robot = robot or Scara()
    q0, q1 = ik_path(robot, np.array([scenario.start, scenario.goal]))
    n = int(np.ceil(duration_s / dt_s))
    t = np.append(np.arange(n) * dt_s, duration_s)
    s = t / duration_s
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    d1 = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration_s
    d2 = (60 * s - 180 * s**2 + 120 * s**3) / duration_s**2
    d3 = (60 - 360 * s + 360 * s**2) / duration_s**3
    dq = q1 - q0
    q = q0 + blend[:, None] * dq
    qd, qdd, qddd = (d[:, None] * dq for d in (d1, d2, d3))
    return ReportTrajectory(
        t=t,
        q=q,
        qd=qd,
        qdd=qdd,
        qddd=qddd,
        tau=inverse_dynamics(robot, q, qd, qdd),
        ee=fk(robot, q),
    )


def _roadmap_along(scenario: Scenario, path: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Cells under the path polyline (row 0 at the bottom), plus a side branch."""
    res = scenario.map.resolution_m
    rows, cols = scenario.map.shape
    grid = np.zeros((rows, cols), dtype=bool)
    pts = [np.linspace(a, b, 50) for a, b in itertools.pairwise(path)]
    pts.append(np.linspace([0.24, 0.17], [0.20, 0.32], 30))
    p = np.concatenate(pts)
    grid[(p[:, 1] / res).astype(int), (p[:, 0] / res).astype(int)] = True
    return grid


def synthetic_report_data(duration_s: float = 5.0, *, with_trajectory: bool = True) -> ReportData:
    """A full report input: three paths, a roadmap, a corridor, a trajectory, metrics.

    Parameters
    ----------
    duration_s : float
        Length of the trajectory [s], sampled every 1 ms.
    with_trajectory : bool
        False: a path-only result (no trajectory, certificate or solver details).

    Returns
    -------
    ReportData
        On :func:`synthetic_scenario` with the default ``Scara()``.
    """
    scenario = synthetic_scenario()
    robot = Scara()
    path = synthetic_path()
    centers = np.concatenate(
        [np.linspace(a, b, 4, endpoint=False) for a, b in itertools.pairwise(path)] + [path[-1:]]
    )
    radii = np.full(centers.shape[0], 0.025)
    traj = (
        synthetic_trajectory(scenario, robot=robot, duration_s=duration_s)
        if with_trajectory
        else None
    )
    return ReportData(
        scenario=scenario,
        robot=robot,
        paths={
            "tpp": path,
            "tpp-star": np.array(
                [[0.15, 0.15], [0.22, 0.21], [0.20, 0.32], [0.31, 0.40], [0.42, 0.33]]
            ),
            "prm": np.array([[0.15, 0.15], [0.27, 0.16], [0.35, 0.19], [0.39, 0.26], [0.42, 0.33]]),
        },
        primary="tpp",
        roadmap=_roadmap_along(scenario, path),
        corridor=(centers, radii),
        trajectory=traj,
        metrics={
            "distance_m": 0.36,
            "points": 4,
            "max_jerk_deg_s3": 7.9,
            "accel_std_deg_s2": 2.7,
            "compute_time_s": 0.002,
            "energy_j": 1.9,
        },
        certificate={"certified": True, "min_clearance_m": 0.004, "torque_margin_nm": 0.12}
        if with_trajectory
        else None,
        solver={"status": "ok", "solver": "SNOPT", "iterations": 42} if with_trajectory else {},
        timing={"plan": 0.002, "optimize": 0.3, "total": 0.36},
    )
