"""The motion limits of a joint set, and the efforts that the limits bound.

One :class:`JointLimits` serves every problem: two joints for the tool point in the plane
(version 1: ``theta1, theta2``), three for the whole arm (version 2: ``theta1, theta2, d3`` with
a payload at the tool tip). The number of joints is data, not a second code path: the plane is
the arm with joint 3 held still. Efforts are the analytic rigid-body model
(:func:`scara.inverse_dynamics` for two joints, :func:`scara.dynamics.inverse_dynamics_v2` for
three: joint 3 against gravity with the payload); the same numbers as Drake's plant (tested).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara import Scara, inverse_dynamics
from scara.dynamics import STANDARD_GRAVITY_M_S2, inverse_dynamics_v2

__all__ = ["JointLimits", "efforts"]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class JointLimits:
    """Symmetric bounds per joint and the mass at the tool tip.

    Attributes
    ----------
    velocity, acceleration, jerk, effort : (n,) ndarray
        Per joint: rad/s, rad/s^2, rad/s^3 and N m for joints 1-2; m/s, m/s^2, m/s^3 and N for
        joint 3 (when there is one).
    payload_kg : float
        Mass at the tool tip [kg] (three joints only).
    """

    velocity: Array
    acceleration: Array
    jerk: Array
    effort: Array
    payload_kg: float = 0.0

    @classmethod
    def plane(cls, robot: Scara) -> JointLimits:
        """Joints 1-2 of ``robot`` (version 1: the tool point in the plane)."""
        return cls(
            velocity=np.asarray(robot.velocity, dtype=float),
            acceleration=np.asarray(robot.acceleration, dtype=float),
            jerk=np.asarray(robot.jerk, dtype=float),
            effort=np.asarray(robot.torque, dtype=float),
        )

    @classmethod
    def arm(cls, robot: Scara, payload_kg: float = 0.0) -> JointLimits:
        """The three joints of ``robot`` with ``payload_kg`` at the tip (version 2).

        Raises
        ------
        ValueError
            If joint 3 cannot hold the quill and the payload against gravity.
        """
        out = cls(
            velocity=np.array([*robot.velocity, robot.d3_velocity]),
            acceleration=np.array([*robot.acceleration, robot.d3_acceleration]),
            jerk=np.array([*robot.jerk, robot.d3_jerk]),
            effort=np.array([*robot.torque, robot.d3_force]),
            payload_kg=float(payload_kg),
        )
        carried = robot.m3_kg + out.payload_kg
        if carried * STANDARD_GRAVITY_M_S2 >= robot.d3_force:
            raise ValueError(
                f"payload_kg: joint 3 cannot hold {carried:.6g} kg against gravity with "
                f"{robot.d3_force:.6g} N (m3 + payload must stay below "
                f"{robot.d3_force / STANDARD_GRAVITY_M_S2:.6g} kg)"
            )
        return out

    @property
    def dof(self) -> int:
        """The number of joints."""
        return int(self.velocity.size)

    def to_json(self) -> dict[str, list[float]]:
        """The result file's ``limits`` block (SI; the effort's key is ``torque``)."""
        return {
            "velocity": self.velocity.tolist(),
            "acceleration": self.acceleration.tolist(),
            "jerk": self.jerk.tolist(),
            "torque": self.effort.tolist(),
        }


def efforts(
    robot: Scara, limits: JointLimits, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
) -> Array:
    """The joint efforts at samples ``(N, n)`` of a motion that ``limits`` bounds: ``[tau1,
    tau2]`` [N m] for two joints, ``[tau1, tau2, f3]`` [N m, N m, N] for three (with the
    limits' payload)."""
    if limits.dof == 2:
        return np.asarray(inverse_dynamics(robot, q, qd, qdd), dtype=float)
    return inverse_dynamics_v2(robot, q, qd, qdd, payload_kg=limits.payload_kg)
