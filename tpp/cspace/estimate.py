"""The planner's estimate of a motion's time along joint waypoints of the whole arm.

Every straight segment of the joint polyline (the two vertical moves and the traverse's segments)
from rest to rest, the slowest joint deciding, with its velocity and acceleration limits, ``a /
j`` for the jerk-limited ramps and the time the smoothing of each segment's law adds: that is how
the polyline route of the trajectory stage moves. The estimate ignores torque; the trajectory
stage times the chosen path exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from scara import Scara

__all__ = ["SMOOTHING_S", "estimated_time_s"]


#: The smoothing of a segment's time law adds three times this, or a quarter of the segment's
#: time if less, to each segment (:func:`optimization.core.timing.time_line`) [s].
SMOOTHING_S = 0.1


def _rest_to_rest_s(distance: float, v_max: float, a_max: float, j_max: float) -> float:
    """Rest-to-rest time over ``distance`` with speed, acceleration and jerk bounds, estimated
    as the trapezoid's time plus ``a / j`` for the jerk-limited ramps [s]."""
    if distance <= 0.0:
        return 0.0
    if distance >= v_max * v_max / a_max:
        trapezoid = distance / v_max + v_max / a_max
    else:
        trapezoid = 2.0 * math.sqrt(distance / a_max)
    return trapezoid + a_max / j_max


def estimated_time_s(robot: Scara, q: NDArray[np.float64]) -> float:
    """The planner's estimate of the motion time along joint waypoints ``(N, 3)`` (module
    docstring) [s]: each straight segment from rest to rest, the slowest joint deciding."""
    v = np.array([*robot.velocity, robot.d3_velocity])
    a = np.array([*robot.acceleration, robot.d3_acceleration])
    j = np.array([*robot.jerk, robot.d3_jerk])
    total = 0.0
    for step in np.abs(np.diff(q, axis=0)):
        seg = max(
            _rest_to_rest_s(float(d), float(vk), float(ak), float(jk))
            for d, vk, ak, jk in zip(step, v, a, j, strict=True)
        )
        total += seg + 3.0 * min(SMOOTHING_S, 0.25 * seg)
    return total
