"""Samples of a timed motion: the result file's ``trajectory`` block and its metrics.

:class:`SampledTrajectory` holds samples on a fixed time grid; the continuous motion they come
from is an :class:`optimization.core.motion.Motion` (a B-spline or a timed path), and Drake's
continuous trajectory types are not used for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from optimization.core.motion import Motion, sample_times
from scara import Scara, fk
from tpp.metrics import motion_metrics

__all__ = ["SampledTrajectory", "sample_trajectory", "trajectory_metrics"]

Array = NDArray[np.float64]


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
    q, qd, qdd, qddd : (N, 2) ndarray
        ``[theta1, theta2]`` and its analytic derivatives [rad, rad/s, rad/s^2, rad/s^3].
    tau : (N, 2) ndarray
        Joint torques from Drake's inverse dynamics (the physically consistent model) [N m].
    ee : (N, 2) ndarray
        Tool point by forward kinematics [m].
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
    motion: Motion, robot: Scara, *, dt_s: float, inverse_dynamics: Any
) -> SampledTrajectory:
    """Sample ``motion`` on the result file's time grid.

    Parameters
    ----------
    motion : Motion
    robot : Scara
    dt_s : float, keyword-only
        Step [s], > 0.
    inverse_dynamics : callable, keyword-only
        ``(q, qd, qdd) -> tau`` on ``(N, 2)`` arrays (``DrakeInverseDynamics``).
    """
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be a positive finite number, got {dt_s!r}")
    t = sample_times(motion.duration_s, dt_s)
    q, qd, qdd, qddd = motion.evaluate(t)
    tau = np.asarray(inverse_dynamics(q, qd, qdd), dtype=float)
    return SampledTrajectory(
        dt_s=float(dt_s),
        duration_s=float(motion.duration_s),
        t=t,
        q=q,
        qd=qd,
        qdd=qdd,
        qddd=qddd,
        tau=tau,
        ee=fk(robot, q),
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
