"""The SCARA's parameters and limits as one value.

Defaults are the paper's arm (Batista et al. 2023, D-H table 1) with the motion limits of the
documented defaults (``docs/formats.md``). Everything is SI: metres, radians, seconds,
kilograms, newton-metres.

Version 2 (the whole arm in 3-D) adds joint 3's limits, the quill's mass, a payload and the
arm's bodies (:class:`Body`, :class:`ArmBodies`). The bodies are defined here, beside the robot
they belong to, rather than in :mod:`scara.bodies` (which computes their distances to obstacles
and re-exports them): ``Scara`` holds an ``ArmBodies`` by value and the distance code needs
``Scara``, so defining them there would make an import cycle. None of the version-2 fields
changes a version-1 figure (``limits_dict``, the URDF, the planar dynamics).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["MOVING_BODIES", "ArmBodies", "Body", "Scara", "ScaraError", "UnreachableError"]

#: Names of the bodies that move with the joints, in the order of the kinematic chain.
MOVING_BODIES = ("link1", "link2", "quill")


class ScaraError(ValueError):
    """Base class of the robot model's input errors."""


class UnreachableError(ScaraError):
    """A Cartesian point the arm cannot reach within its joint limits."""


def _deg(a: float, b: float) -> tuple[float, float]:
    return (math.radians(a), math.radians(b))


@dataclass(frozen=True)
class Body:
    """One solid of the arm: a vertical extrusion of a disk or a stadium.

    The plan-view shape is the set of points within ``radius_m`` of a segment that moves with the
    joints (a point for the base column and the quill, so a disk; a link's joint axes for links
    1 and 2, so a stadium); the solid spans ``z_range_m`` vertically.

    Parameters
    ----------
    name : str
        ``"base"``, ``"link1"``, ``"link2"`` or ``"quill"``.
    radius_m : float
        Radius of the disk or of the stadium's rounding [m], > 0.
    z_range_m : tuple of 2 float
        ``(bottom, top)`` [m], ``0 <= bottom < top``. For the quill this is the range with the
        quill fully up (``d3 = 0``); its bottom is the tool tip and moves down by ``d3``.
    """

    name: str
    radius_m: float
    z_range_m: tuple[float, float]

    def __post_init__(self) -> None:
        where = f"bodies.{self.name}"
        if not (math.isfinite(self.radius_m) and self.radius_m > 0):
            raise ScaraError(
                f"{where}.radius_m must be a positive finite number, got {self.radius_m!r}"
            )
        z = tuple(self.z_range_m)
        if len(z) != 2 or not all(math.isfinite(v) for v in z):
            raise ScaraError(f"{where}.z_range_m must be 2 finite numbers, got {self.z_range_m!r}")
        if not 0.0 <= z[0] < z[1]:
            raise ScaraError(
                f"{where}.z_range_m must satisfy 0 <= bottom < top, got {self.z_range_m!r}"
            )
        object.__setattr__(self, "radius_m", float(self.radius_m))
        object.__setattr__(self, "z_range_m", (float(z[0]), float(z[1])))


@dataclass(frozen=True)
class ArmBodies:
    """The arm's four solids (interface.md, version 2); defaults are the documented ones.

    ============ ========================================== ================
    body         plan-view shape                            z range [m]
    ============ ========================================== ================
    ``base``     disk r = 0.10 about the joint-1 axis       [0, 0.44]
    ``link1``    stadium r = 0.05, joint-1 -> joint-2 axis  [0.38, 0.44]
    ``link2``    stadium r = 0.04, joint-2 -> quill axis    [0.32, 0.38]
    ``quill``    disk r = 0.015 about the quill axis        [0.22 - d3, 0.32]
    ============ ========================================== ================
    """

    base: Body = Body("base", 0.10, (0.0, 0.44))
    link1: Body = Body("link1", 0.05, (0.38, 0.44))
    link2: Body = Body("link2", 0.04, (0.32, 0.38))
    quill: Body = Body("quill", 0.015, (0.22, 0.32))

    def __post_init__(self) -> None:
        for name in ("base", *MOVING_BODIES):
            body = getattr(self, name)
            if not isinstance(body, Body):
                raise ScaraError(f"bodies.{name} must be a Body, got {type(body).__name__}")
            if body.name != name:
                raise ScaraError(f"bodies.{name}.name must be {name!r}, got {body.name!r}")

    @property
    def tip_height_m(self) -> float:
        """Height of the tool tip with the quill fully up (``d3 = 0``) [m]."""
        return self.quill.z_range_m[0]

    def moving(self) -> tuple[Body, Body, Body]:
        """Return the bodies that move with the joints: ``(link1, link2, quill)``."""
        return (self.link1, self.link2, self.quill)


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
    d3_velocity, d3_acceleration, d3_jerk : float
        Symmetric bounds on joint 3's ``|d3_d|`` [m/s], ``|d3_dd|`` [m/s^2], ``|d3_ddd|``
        [m/s^3] (version 2).
    d3_force : float
        Symmetric bound on joint 3's force ``|f3|`` [N] (version 2).
    m3_kg : float
        The quill's moving mass [kg], part of ``m2_kg`` for joints 1-2, ``0 < m3_kg <= m2_kg``.
    payload_kg : float
        Mass carried at the tool tip [kg], ``>= 0``; adds to ``m2`` and ``m3`` in the version-2
        dynamics (the version-1 model ignores it).
    bodies : ArmBodies
        The arm's solids for collision checking (version 2). With the quill fully down the tool
        tip, ``bodies.tip_height_m - d3_max_m``, must not be below the table (z = 0).
    continuous_torque : tuple of 2 float or None
        Rated continuous (RMS) torques of joints 1-2 [N m], each in ``(0, torque[i]]``; None:
        half of ``torque`` (:meth:`rated_continuous`).
    continuous_d3_force : float or None
        Rated continuous (RMS) force of joint 3 [N], in ``(0, d3_force]``; None: half of
        ``d3_force``.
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
    d3_velocity: float = 0.30
    d3_acceleration: float = 2.0
    d3_jerk: float = 20.0
    d3_force: float = 60.0
    m3_kg: float = 1.0
    payload_kg: float = 0.0
    bodies: ArmBodies = ArmBodies()
    continuous_torque: tuple[float, float] | None = None
    continuous_d3_force: float | None = None

    def __post_init__(self) -> None:
        positive = ("l1_m", "l2_m", "d1_m", "m1_kg", "m2_kg", "d3_max_m")
        positive_v2 = ("d3_velocity", "d3_acceleration", "d3_jerk", "d3_force", "m3_kg")
        for name in positive + positive_v2:
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ScaraError(f"robot.{name} must be a positive finite number, got {value!r}")
        self._check_v2()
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
        self._check_continuous()

    def _check_v2(self) -> None:
        if self.m3_kg > self.m2_kg:
            raise ScaraError(
                f"robot.m3_kg must be <= robot.m2_kg = {self.m2_kg!r} (the quill is part of m2), "
                f"got {self.m3_kg!r}"
            )
        if not (math.isfinite(self.payload_kg) and self.payload_kg >= 0):
            raise ScaraError(
                f"robot.payload_kg must be a non-negative finite number, got {self.payload_kg!r}"
            )
        if not isinstance(self.bodies, ArmBodies):
            raise ScaraError(f"robot.bodies must be an ArmBodies, got {type(self.bodies).__name__}")
        lowest = self.bodies.tip_height_m - self.d3_max_m
        if lowest < 0:
            raise ScaraError(
                f"robot.d3_max_m = {self.d3_max_m!r} puts the tool tip at z = {lowest!r} m, below "
                f"the table (bodies.quill.z_range_m[0] = {self.bodies.tip_height_m!r})"
            )

    def _check_continuous(self) -> None:
        if self.continuous_torque is not None:
            value = self.continuous_torque
            if len(value) != 2 or not all(math.isfinite(v) for v in value):
                raise ScaraError(f"robot.continuous_torque must be 2 finite numbers, got {value!r}")
            for i, v in enumerate(value):
                if not 0 < v <= self.torque[i]:
                    raise ScaraError(
                        f"robot.continuous_torque[{i}] must be in (0, robot.torque[{i}] = "
                        f"{self.torque[i]!r}], got {v!r}"
                    )
            object.__setattr__(self, "continuous_torque", (float(value[0]), float(value[1])))
        if self.continuous_d3_force is not None:
            f = self.continuous_d3_force
            if not (math.isfinite(f) and 0 < f <= self.d3_force):
                raise ScaraError(
                    f"robot.continuous_d3_force must be in (0, robot.d3_force = "
                    f"{self.d3_force!r}], got {f!r}"
                )
            object.__setattr__(self, "continuous_d3_force", float(f))

    def rated_continuous(self) -> NDArray[np.float64]:
        """Rated continuous efforts ``[tau1, tau2, f3]``, shape (3,) [N m, N m, N].

        The ``continuous_*`` fields where given, else half the peak ``torque`` and ``d3_force``
        (a common ratio of a servo's continuous to its peak rating).
        """
        peak = np.array([*self.torque, self.d3_force], dtype=float)
        out = 0.5 * peak
        if self.continuous_torque is not None:
            out[:2] = self.continuous_torque
        if self.continuous_d3_force is not None:
            out[2] = self.continuous_d3_force
        return out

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

    def limits_dict_v2(self) -> dict[str, list[float]]:
        """The motion limits as a version-2 result's ``limits`` block: three entries each.

        The third entry is joint 3's, in m/s, m/s^2, m/s^3 and N (``torque`` holds its force).
        """
        return {
            "velocity": [*self.velocity, self.d3_velocity],
            "acceleration": [*self.acceleration, self.d3_acceleration],
            "jerk": [*self.jerk, self.d3_jerk],
            "torque": [*self.torque, self.d3_force],
        }

    def z_tip(self, d3_m: ArrayLike) -> NDArray[np.float64]:
        """Return the tool tip's height ``bodies.tip_height_m - d3`` for ``d3`` [m], same shape."""
        return np.asarray(self.bodies.tip_height_m - np.asarray(d3_m, dtype=float), dtype=float)

    def d3_of_z_tip(self, z_m: ArrayLike) -> NDArray[np.float64]:
        """Return the quill position ``d3`` that puts the tool tip at height ``z`` [m]."""
        return np.asarray(self.bodies.tip_height_m - np.asarray(z_m, dtype=float), dtype=float)
