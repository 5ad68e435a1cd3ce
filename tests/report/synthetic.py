"""Synthetic report inputs: the spec's example scenario and a quintic joint-space move."""

from __future__ import annotations

import itertools

import numpy as np

from optimization.report import ReportData, ReportTrajectory
from scara import Scara, fk, ik_path, inverse_dynamics
from tests.scenarios import spec_example
from tpp.scenario import Scenario

ROBOT = Scara()


def example_scenario() -> Scenario:
    """The interface spec's example scenario."""
    return spec_example()


def example_path() -> np.ndarray:
    """A path around the circle's margin, start to goal, (4, 2) [m]."""
    return np.array([[0.15, 0.15], [0.24, 0.17], [0.36, 0.21], [0.42, 0.33]])


def quintic_trajectory(
    scenario: Scenario, *, duration_s: float = 3.0, dt_s: float = 0.001
) -> ReportTrajectory:
    """Rest-to-rest quintic in joint space from IK(start) to IK(goal), analytic derivatives."""
    q0, q1 = ik_path(ROBOT, np.array([scenario.start, scenario.goal]))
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
        tau=inverse_dynamics(ROBOT, q, qd, qdd),
        ee=fk(ROBOT, q),
    )


def _roadmap_along(scenario: Scenario, path: np.ndarray) -> np.ndarray:
    """Cells under the path polyline (row 0 at the bottom), plus a side branch."""
    res = scenario.map.resolution_m
    rows, cols = scenario.map.shape
    grid = np.zeros((rows, cols), dtype=bool)
    pts = [np.linspace(a, b, 50) for a, b in itertools.pairwise(path)]
    pts.append(np.linspace([0.24, 0.17], [0.20, 0.32], 30))
    p = np.concatenate(pts)
    grid[(p[:, 1] / res).astype(int), (p[:, 0] / res).astype(int)] = True
    return grid


def example_data(*, duration_s: float = 3.0, with_trajectory: bool = True) -> ReportData:
    """A full report input: three paths, a roadmap, a corridor, a trajectory, metrics."""
    scenario = example_scenario()
    path = example_path()
    centers = np.concatenate(
        [np.linspace(a, b, 4, endpoint=False) for a, b in itertools.pairwise(path)] + [path[-1:]]
    )
    radii = np.full(centers.shape[0], 0.025)
    traj = quintic_trajectory(scenario, duration_s=duration_s) if with_trajectory else None
    return ReportData(
        scenario=scenario,
        robot=ROBOT,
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
