"""The paper's table 2 metrics and table 5 energy, of a planned path and of a timed motion.

:func:`motion_metrics` is the one core: it reduces joint samples to the result file's
``metrics`` keys. :func:`path_metrics` applies it to a path's points under the timing convention
below; the optimisation stage applies it to a certified trajectory's samples
(``optimization.core.samples.trajectory_metrics``).

Definitions (the paper leaves them open):

- ``distance_m``: length of the tool polyline [m];
- ``points``: number of samples (path points, or trajectory samples);
- ``max_jerk_deg_s3``: ``max_t max_i |qddd_i(t)|`` over both joints [deg/s^3];
- ``accel_std_deg_s2``: population standard deviation of both joints' acceleration samples
  pooled, ``std(qdd.ravel())`` [deg/s^2];
- ``energy_j``: ``scara.mechanical_energy_j`` (``sum_i integral |tau_i qd_i| dt``, trapezoidal on
  the samples, torques from the physically consistent model) [J]; ``energy_kwh`` the same in kWh.

The paper does not say how it timed its paths. Convention used here, ``SECONDS_PER_POINT``
(:mod:`tpp.paper`): the path points are joint set-points one second apart (joint angles by
branch-consistent IK), and velocity, acceleration and jerk are their finite differences in time
(``numpy.gradient``, second-order central in the interior). One second per point reproduces the
paper's magnitudes (max jerk of a few to ~10 deg/s^3, acceleration std of a few deg/s^2). The
energy uses the physically consistent torques (``scara.inverse_dynamics``); ``paper_energy_kwh``
repeats it with the paper's Eq. 6-7 (gravity terms included) for comparison with its table 5.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from scara import (
    J_PER_KWH,
    Scara,
    UnreachableError,
    ik_path,
    inverse_dynamics,
    mechanical_energy_j,
    paper_torques,
)
from tpp.paper import SECONDS_PER_POINT
from tpp.tolerances import HARD_TOL_M

__all__ = ["SECONDS_PER_POINT", "joint_profile", "motion_metrics", "path_metrics"]


def joint_profile(
    points: NDArray[np.float64], robot: Scara, *, seconds_per_point: float = SECONDS_PER_POINT
) -> tuple[NDArray[np.float64], ...]:
    """Return ``t, q, qd, qdd, qddd`` (SI) of the path points under the timing convention."""
    q = ik_path(robot, points, reach_tol_m=HARD_TOL_M)
    t = np.arange(q.shape[0], dtype=float) * seconds_per_point
    if q.shape[0] < 2:
        zero = np.zeros_like(q)
        return t, q, zero, zero, zero
    order: Literal[1, 2] = 2 if q.shape[0] >= 3 else 1

    def ddt(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.asarray(np.gradient(x, t, axis=0, edge_order=order), dtype=float)

    qd = ddt(q)
    qdd = ddt(qd)
    return t, q, qd, qdd, ddt(qdd)


#: The path metrics that need the joint motion (null when no elbow branch reaches the path).
_JOINT_KEYS = ("max_jerk_deg_s3", "accel_std_deg_s2", "energy_j", "energy_kwh", "paper_energy_kwh")


def path_metrics(
    points: NDArray[np.float64], robot: Scara, *, compute_time_s: float
) -> dict[str, float | int | None]:
    """Return the result file's ``metrics`` block for a path ``(N, 2)`` [m].

    Keys: ``distance_m``, ``points``, ``max_jerk_deg_s3`` (largest |jerk| of either joint),
    ``accel_std_deg_s2`` (standard deviation of both joints' accelerations pooled),
    ``compute_time_s``, ``energy_j``, ``energy_kwh``, ``paper_energy_kwh``, ``seconds_per_point``;
    the joint ones are None when no elbow branch reaches the whole path.
    """
    try:
        t, q, qd, qdd, qddd = joint_profile(points, robot)
    except UnreachableError:
        # No elbow branch reaches the whole path (a path round joint 1's limit, or one ending
        # within the reach tolerance outside the annulus): the joint figures are undefined.
        undefined: dict[str, float | int | None] = dict.fromkeys(_JOINT_KEYS)
        return {
            "distance_m": float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1))),
            "points": int(points.shape[0]),
            **undefined,
            "compute_time_s": float(compute_time_s),
            "seconds_per_point": SECONDS_PER_POINT,
        }
    tau = inverse_dynamics(robot, q, qd, qdd)
    out = motion_metrics(t, points, qd, qdd, qddd, tau)
    paper_energy = mechanical_energy_j(t, paper_torques(q, qd, qdd), qd)
    return {
        "distance_m": out["distance_m"],
        "points": out["points"],
        "max_jerk_deg_s3": out["max_jerk_deg_s3"],
        "accel_std_deg_s2": out["accel_std_deg_s2"],
        "compute_time_s": float(compute_time_s),
        "energy_j": out["energy_j"],
        "energy_kwh": out["energy_kwh"],
        "paper_energy_kwh": paper_energy / J_PER_KWH,
        "seconds_per_point": SECONDS_PER_POINT,
    }


def motion_metrics(
    t: NDArray[np.float64],
    tool: NDArray[np.float64],
    qd: NDArray[np.float64],
    qdd: NDArray[np.float64],
    qddd: NDArray[np.float64],
    tau: NDArray[np.float64],
) -> dict[str, Any]:
    """Reduce joint samples to the ``metrics`` keys (definitions in the module docstring).

    Parameters
    ----------
    t : (N,) ndarray
        Sample times [s].
    tool : (N, 2) ndarray
        Tool point at each sample [m].
    qd, qdd, qddd : (N, J) ndarray
        Joint velocity, acceleration and jerk [rad/s, rad/s^2, rad/s^3].
    tau : (N, J) ndarray
        Joint torques [N m].

    Returns
    -------
    dict
        ``distance_m``, ``points``, ``max_jerk_deg_s3``, ``accel_std_deg_s2``, ``energy_j``,
        ``energy_kwh``.
    """
    energy = mechanical_energy_j(t, tau, qd)
    return {
        "distance_m": float(np.sum(np.linalg.norm(np.diff(tool, axis=0), axis=1))),
        "points": int(np.shape(tool)[0]),
        "max_jerk_deg_s3": float(np.degrees(np.max(np.abs(qddd)))) if qddd.size else 0.0,
        "accel_std_deg_s2": float(np.degrees(np.std(qdd))) if qdd.size else 0.0,
        "energy_j": energy,
        "energy_kwh": energy / J_PER_KWH,
    }
