"""Paper-style metrics of a timed trajectory (Batista et al. 2023, tables 2, 4 and 5).

Conventions (stated here because the paper leaves them open):

- ``distance_m``: length of the sampled tool polyline (``ee``) [m];
- ``points``: number of trajectory samples;
- ``max_jerk_deg_s3``: ``max_t max_i |qddd_i(t)|`` over both joints [deg/s^3];
- ``accel_std_deg_s2``: population standard deviation of all joint-acceleration samples of both
  joints pooled, ``std(qdd.ravel())`` [deg/s^2];
- ``energy_j``: ``scara.mechanical_energy_j`` (``sum_i integral |tau_i qd_i| dt``, trapezoidal on
  the samples, torques from the physically consistent model) [J]; ``energy_kwh`` the same in kWh
  (paper table 5).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from optimization.trajectory import Trajectory
from scara import J_PER_KWH, mechanical_energy_j

__all__ = ["trajectory_metrics"]


def trajectory_metrics(traj: Trajectory, *, compute_time_s: float | None = None) -> dict[str, Any]:
    """Return the ``metrics`` block of a timed trajectory.

    Parameters
    ----------
    traj : Trajectory
    compute_time_s : float, keyword-only
        Added as ``compute_time_s`` when given [s].

    Returns
    -------
    dict
        ``distance_m``, ``points``, ``max_jerk_deg_s3``, ``accel_std_deg_s2``, ``energy_j``,
        ``energy_kwh`` (and ``compute_time_s``).
    """
    energy = mechanical_energy_j(traj.t, traj.tau, traj.qd)
    out: dict[str, Any] = {
        "distance_m": float(np.sum(np.linalg.norm(np.diff(traj.ee, axis=0), axis=1))),
        "points": int(traj.num_samples),
        "max_jerk_deg_s3": math.degrees(float(np.abs(traj.qddd).max())) if traj.qddd.size else 0.0,
        "accel_std_deg_s2": math.degrees(float(np.std(traj.qdd))) if traj.qdd.size else 0.0,
        "energy_j": energy,
        "energy_kwh": energy / J_PER_KWH,
    }
    if compute_time_s is not None:
        out["compute_time_s"] = float(compute_time_s)
    return out
