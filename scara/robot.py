"""The SCARA's parameters and limits as one value.

Defaults are the paper's arm (Batista et al. 2023, D-H table 1) with the motion limits of the
documented defaults (``docs/formats.md``). Everything is SI: metres, radians, seconds,
kilograms, newton-metres.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Scara", "ScaraError", "UnreachableError"]


class ScaraError(ValueError):
    """Base class of the robot model's input errors."""


class UnreachableError(ScaraError):
    """A Cartesian point the arm cannot reach within its joint limits."""


def _deg(a: float, b: float) -> tuple[float, float]:
    return (math.radians(a), math.radians(b))


@dataclass(frozen=True)
class Scara:
    """Geometry, inertia and limits of a 2R planar + 1P SCARA.

    Parameters
    ----------
    l1_m, l2_m : float
        Link lengths (D-H ``a1``, ``a2``) [m].
    d1_m : float
        Height of joint 2's plane above the base (D-H ``d1``) [m].
    m1_kg, m2_kg : float
        Point masses at the tip of link 1 and at the tip of link 2 (the latter includes the quill
        and the tool, all on the tip axis) [kg]. Rotational inertias are zero.
    q_min, q_max : tuple of 2 float
        Limits of theta1 and theta2 [rad].
    d3_max_m : float
        Stroke of the prismatic joint 3, ``d3`` in ``[0, d3_max_m]`` [m].
    velocity, acceleration, jerk : tuple of 2 float
        Symmetric per-joint bounds on ``|qd|`` [rad/s], ``|qdd|`` [rad/s^2], ``|qddd|`` [rad/s^3].
    torque : tuple of 2 float
        Symmetric per-joint bounds on ``|tau|`` [N m].
    """

    l1_m: float = 0.35
    l2_m: float = 0.30
    d1_m: float = 0.32
    m1_kg: float = 7.872
    m2_kg: float = 4.277
    q_min: tuple[float, float] = _deg(-150.0, -145.0)
    q_max: tuple[float, float] = _deg(150.0, 145.0)
    d3_max_m: float = 0.20
    velocity: tuple[float, float] = _deg(50.0, 50.0)
    acceleration: tuple[float, float] = _deg(100.0, 100.0)
    jerk: tuple[float, float] = _deg(500.0, 500.0)
    torque: tuple[float, float] = (2.0, 0.8)

    def __post_init__(self) -> None:
        for name in ("l1_m", "l2_m", "d1_m", "m1_kg", "m2_kg", "d3_max_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ScaraError(f"robot.{name} must be a positive finite number, got {value!r}")
        for name in ("q_min", "q_max", "velocity", "acceleration", "jerk", "torque"):
            value = getattr(self, name)
            if len(value) != 2 or not all(math.isfinite(v) for v in value):
                raise ScaraError(f"robot.{name} must be 2 finite numbers, got {value!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))
        for name in ("velocity", "acceleration", "jerk", "torque"):
            for i, v in enumerate(getattr(self, name)):
                if v <= 0:
                    raise ScaraError(f"robot.{name}[{i}] must be > 0, got {v!r}")
        for i in range(2):
            if not self.q_min[i] < self.q_max[i]:
                raise ScaraError(
                    f"robot.q_min[{i}] must be < robot.q_max[{i}], got "
                    f"{self.q_min[i]!r} >= {self.q_max[i]!r}"
                )
            if not (-math.pi <= self.q_min[i] and self.q_max[i] <= math.pi):
                raise ScaraError(f"robot joint {i + 1} limits must lie in [-pi, pi]")

    # Derived figures -------------------------------------------------------------------------
    @functools.cached_property
    def r_max_m(self) -> float:
        """Largest reachable radius [m] (theta2 = 0 if allowed, else the nearest limit)."""
        return self._radius(self._closest_theta2(0.0))

    @functools.cached_property
    def r_min_m(self) -> float:
        """Smallest reachable radius [m] (|theta2| as close to pi as the limits allow)."""
        return self._radius(self._closest_theta2(math.pi))

    def _closest_theta2(self, target: float) -> float:
        candidates = [self.q_min[1], self.q_max[1]]
        if self.q_min[1] <= target <= self.q_max[1]:
            return target
        if self.q_min[1] <= -target <= self.q_max[1]:
            return -target
        return min(candidates, key=lambda c: abs(abs(c) - abs(target)))

    def _radius(self, theta2: float) -> float:
        l1, l2 = self.l1_m, self.l2_m
        return math.sqrt(max(l1 * l1 + l2 * l2 + 2 * l1 * l2 * math.cos(theta2), 0.0))

    def q_lower(self) -> NDArray[np.float64]:
        """Lower joint limits of theta1, theta2, shape (2,) [rad]."""
        return np.array(self.q_min)

    def q_upper(self) -> NDArray[np.float64]:
        """Upper joint limits of theta1, theta2, shape (2,) [rad]."""
        return np.array(self.q_max)

    def limits_dict(self) -> dict[str, list[float]]:
        """The motion limits as the result file's ``limits`` block (SI)."""
        return {
            "velocity": list(self.velocity),
            "acceleration": list(self.acceleration),
            "jerk": list(self.jerk),
            "torque": list(self.torque),
        }
