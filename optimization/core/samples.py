"""Samples of a timed motion: the result file's ``trajectory`` block and its metrics.

:class:`SampledTrajectory` holds samples on a fixed time grid; the continuous motion they come
from is an :class:`optimization.core.motion.Motion` (a B-spline or a timed path), and Drake's
continuous trajectory types are not used for it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import Motion, sample_times
from scara import Scara, fk
from scara.kinematics import tip_points
from tpp.metrics import motion_metrics

__all__ = ["SampledTrajectory", "sample_trajectory", "trajectory_metrics"]

Array = NDArray[np.float64]
Efforts = Callable[[ArrayLike, ArrayLike, ArrayLike], Array]


@dataclass(frozen=True)
class SampledTrajectory:
    """Samples of a timed motion at ``t = k dt`` while ``t < duration``, plus ``t = duration``.

    Attributes
    ----------
    dt_s : float
        Sampling step [s].
    duration_s : float
        [s]
    t : (N,) ndarray
        Sample times [s].
    q, qd, qdd, qddd : (N, n) ndarray
        ``[theta1, theta2]`` (``[theta1, theta2, d3]`` for the whole arm) and its analytic
        derivatives [rad, rad/s, rad/s^2, rad/s^3; m, m/s, m/s^2, m/s^3].
    tau : (N, n) ndarray
        Joint efforts from the physically consistent model (the plane: Drake's inverse dynamics)
        [N m; N for joint 3].
    ee : (N, 2) or (N, 3) ndarray
        The tool point ``(x, y)`` (the tool tip ``(x, y, z)``) by forward kinematics [m].
    """

    dt_s: float
    duration_s: float
    t: Array
    q: Array
    qd: Array
    qdd: Array
    qddd: Array
    tau: Array
    ee: Array

    @property
    def num_samples(self) -> int:
        return int(self.t.shape[0])

    def to_json(self) -> dict[str, Any]:
        """Return the result file's ``trajectory`` block (plain lists, SI)."""
        return {
            "dt": float(self.dt_s),
            "duration": float(self.duration_s),
            "t": self.t.tolist(),
            "q": self.q.tolist(),
            "qd": self.qd.tolist(),
            "qdd": self.qdd.tolist(),
            "qddd": self.qddd.tolist(),
            "tau": self.tau.tolist(),
            "ee": self.ee.tolist(),
        }


def sample_trajectory(
    motion: Motion,
    robot: Scara,
    limits: JointLimits,
    *,
    dt_s: float,
    efforts_fn: Efforts | None = None,
) -> SampledTrajectory:
    """Sample ``motion`` on the result file's time grid.

    Parameters
    ----------
    motion : Motion
        Two joints (the tool point's ``ee`` is ``(x, y)``) or three (the tool tip's ``(x, y,
        z)``).
    robot : Scara
    limits : JointLimits
        The motion's limits (their payload sets the efforts).
    dt_s : float, keyword-only
        Step [s], > 0.
    efforts_fn : callable, keyword-only
        ``(q, qd, qdd) -> effort`` (e.g. ``DrakeInverseDynamics``); default the analytic model
        (:func:`optimization.core.limits.efforts`).
    """
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a positive finite number, got {dt_s!r}")
    t = sample_times(motion.duration_s, dt_s)
    q, qd, qdd, qddd = motion.evaluate(t)
    if efforts_fn is None:
        tau = efforts(robot, limits, q, qd, qdd)
    else:
        tau = np.asarray(efforts_fn(q, qd, qdd), dtype=float)
    ee = fk(robot, q) if q.shape[1] == 2 else tip_points(robot, q)
    return SampledTrajectory(
        dt_s=float(dt_s),
        duration_s=float(motion.duration_s),
        t=t,
        q=q,
        qd=qd,
        qdd=qdd,
        qddd=qddd,
        tau=tau,
        ee=ee,
    )


def trajectory_metrics(
    traj: SampledTrajectory, *, compute_time_s: float | None = None
) -> dict[str, Any]:
    """Return the ``metrics`` block of a timed trajectory (:func:`tpp.metrics.motion_metrics`).

    Parameters
    ----------
    traj : SampledTrajectory
        ``distance_m`` is the length of its sampled tool polyline ``ee``; ``points`` the number
        of samples.
    compute_time_s : float, keyword-only
        Added as ``compute_time_s`` when given [s].
    """
    out = motion_metrics(traj.t, traj.ee, traj.qd, traj.qdd, traj.qddd, traj.tau)
    if compute_time_s is not None:
        out["compute_time_s"] = float(compute_time_s)
    return out
