"""Timing joint-space paths of the three-joint arm: limits, toppra, and uniform rescaling.

:class:`ArmLimits` gathers the per-joint bounds of ``(theta1, theta2, d3)``: velocity,
acceleration, jerk and effort (torque of joints 1-2 [N m], force of joint 3 [N]).
:func:`time_line` times a straight joint-space segment from rest to rest: toppra's time-optimal
profile under velocity, acceleration and effort (the efforts from
:func:`scara.dynamics.inverse_dynamics_v2`, joint 3 against gravity, with the payload), smoothed
by two moving averages (:class:`optimization.motion.TimeLaw`, so that the jerk is bounded) and
rescaled uniformly to its binding limit (:func:`rescale_arm`).

**Uniform rescaling with gravity.** Running a motion ``k`` times slower divides velocities by
``k``, accelerations and the torques of joints 1-2 by ``k^2`` (they feel no gravity) and jerks by
``k^3``; joint 3's force ``f3 = m (d3_dd - g)`` keeps its gravity part. With ``x = 1 / k^2`` the
force bound ``|m (a x - g)| <= F`` holds for ``x <= (g + F / m) / a`` where ``a > 0`` and
``x <= (F / m - g) / |a|`` where ``a < 0``, so the slowest factor that it needs is closed form
too (it needs ``F > m g``: a quill that cannot hold its own weight is bad input).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.motion import ChainMotion, Motion, PathMotion, ScaledMotion, SplineMotion
from optimization.timing import smoothed_law, time_optimal
from scara import Scara
from scara.dynamics import STANDARD_GRAVITY_M_S2, inverse_dynamics_v2

__all__ = [
    "ArmLimits",
    "JointLine",
    "polyline_motion",
    "rescale_arm",
    "slow_down_factor",
    "time_line",
]

Array = NDArray[np.float64]


@dataclass(frozen=True)
class ArmLimits:
    """Symmetric bounds of the three joints and the mass joint 3 carries.

    Attributes
    ----------
    velocity, acceleration, jerk, effort : (3,) ndarray
        ``[theta1, theta2, d3]``: rad/s, rad/s^2, rad/s^3, N m for joints 1-2; m/s, m/s^2,
        m/s^3, N for joint 3.
    payload_kg : float
        Mass at the tool tip [kg].
    """

    velocity: Array
    acceleration: Array
    jerk: Array
    effort: Array
    payload_kg: float

    @classmethod
    def of(cls, robot: Scara, payload_kg: float = 0.0) -> ArmLimits:
        """The robot's limits, with ``payload_kg`` at the tip."""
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

    def to_json(self) -> dict[str, list[float]]:
        """The result file's ``limits`` block (three entries each)."""
        return {
            "velocity": self.velocity.tolist(),
            "acceleration": self.acceleration.tolist(),
            "jerk": self.jerk.tolist(),
            "torque": self.effort.tolist(),
        }


def efforts(robot: Scara, limits: ArmLimits, q: Array, qd: Array, qdd: Array) -> Array:
    """``[tau1, tau2, f3]`` at samples ``(N, 3)`` with the limits' payload."""
    return inverse_dynamics_v2(robot, q, qd, qdd, payload_kg=limits.payload_kg)


@dataclass(frozen=True)
class JointLine:
    """The straight joint-space segment ``a -> b`` as a path ``q(u)``, ``u`` its length."""

    a: Array
    b: Array

    @property
    def dof(self) -> int:
        return int(self.a.size)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(self.b - self.a))

    @property
    def path_interval(self) -> Array:
        return np.array([0.0, self.length])

    def __call__(self, u: ArrayLike, order: int = 0) -> Array:
        uu = np.atleast_1d(np.asarray(u, dtype=float))
        direction = (self.b - self.a) / self.length
        if order == 0:
            return np.asarray(self.a + np.clip(uu, 0.0, self.length)[:, None] * direction)
        if order == 1:
            return np.asarray(np.broadcast_to(direction, (uu.size, self.dof)).copy())
        return np.zeros((uu.size, self.dof))


def slow_down_factor(
    robot: Scara, limits: ArmLimits, qd: Array, qdd: Array, qddd: Array, q: Array
) -> float:
    """The time factor ``k`` that brings the binding limit of samples exactly to its bound
    (module docstring); ``k < 1`` speeds up."""
    ratios = [
        float(np.max(np.abs(qd) / limits.velocity)),
        math.sqrt(float(np.max(np.abs(qdd) / limits.acceleration))),
        float(np.max(np.abs(qddd) / limits.jerk)) ** (1.0 / 3.0),
    ]
    # Joints 1-2: tau scales as 1 / k^2 (no gravity in the plane).
    tau = efforts(robot, limits, q, qd, qdd)[:, :2]
    ratios.append(math.sqrt(float(np.max(np.abs(tau) / limits.effort[:2]))))
    # Joint 3: m (a x - g) within +-F, x = 1 / k^2.
    mass = robot.m3_kg + limits.payload_kg
    g = STANDARD_GRAVITY_M_S2
    a3 = qdd[:, 2]
    force = limits.effort[2] / mass
    with np.errstate(divide="ignore"):
        x_up = np.where(a3 > 0, (g + force) / np.where(a3 > 0, a3, 1.0), np.inf)
        x_down = np.where(a3 < 0, (force - g) / np.where(a3 < 0, -a3, 1.0), np.inf)
    x = float(min(np.min(x_up, initial=np.inf), np.min(x_down, initial=np.inf)))
    if x < math.inf:
        ratios.append(1.0 / math.sqrt(x))
    return max(ratios)


def rescale_arm(
    motion: Motion,
    robot: Scara,
    limits: ArmLimits,
    *,
    dt_s: float = 2.5e-4,
    fill: float = 1.0 - 1e-4,
) -> tuple[Motion, float]:
    """Run ``motion`` uniformly slower (or faster) so that its binding limit is just reached,
    checked on samples ``dt_s`` apart and at its breakpoints; ``fill`` leaves a little slack.

    Returns the rescaled motion and the factor ``k`` (> 1 slower).
    """
    t = np.linspace(0.0, motion.duration_s, max(math.ceil(motion.duration_s / dt_s), 2) + 1)
    t = np.union1d(t, np.clip(motion.breakpoints_s(), 0.0, motion.duration_s))
    q, qd, qdd, qddd = motion.evaluate(t)
    k = slow_down_factor(robot, limits, qd, qdd, qddd, q) / fill
    if not (math.isfinite(k) and k > 0):
        raise ValueError(f"cannot rescale a motion whose limit ratio is {k!r}")
    if isinstance(motion, SplineMotion):
        return motion.scaled(k), k
    if isinstance(motion, ScaledMotion):
        return ScaledMotion(motion.base, motion.factor * k), k
    return ScaledMotion(motion, k), k


def time_line(
    robot: Scara, limits: ArmLimits, a: ArrayLike, b: ArrayLike, *, num_grid: int = 100
) -> Motion:
    """A rest-to-rest motion along the straight joint-space segment ``a -> b`` (module
    docstring), rescaled to its binding limit.

    Raises
    ------
    ValueError
        If toppra finds no profile (its message).
    """
    line = JointLine(np.asarray(a, dtype=float), np.asarray(b, dtype=float))

    def idyn(q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        return efforts(robot, limits, np.asarray(q), np.asarray(qd), np.asarray(qdd))

    profile = time_optimal(
        line,
        robot,
        inverse_dynamics_fn=idyn,
        num_grid=num_grid,
        limits=(limits.velocity, limits.acceleration, limits.effort),
    )
    if not profile.ok:
        raise ValueError(profile.message)
    # Windows in proportion to the segment's own time, so a short move is not slowed by them.
    w = min(0.1, 0.25 * profile.duration_s)
    motion = PathMotion(line, smoothed_law(profile, windows_s=(w, 2.0 * w)))
    return rescale_arm(motion, robot, limits)[0]


def polyline_motion(robot: Scara, limits: ArmLimits, q: Array) -> Motion:
    """Rest to rest along each straight segment of the joint waypoints ``(N, 3)``."""
    return ChainMotion(tuple(time_line(robot, limits, a, b) for a, b in itertools.pairwise(q)))
