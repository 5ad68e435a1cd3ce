"""Rigid-body dynamics of the SCARA's planar joints, the paper's published Eq. 6-7, and energy.

The physically consistent model: point masses ``m1`` at the tip of link 1 and ``m2`` at the tip
of link 2, zero rotational inertia, joints 1 and 2 about the vertical axis (so gravity does no
work on them)::

    M(q) = [[m1 l1^2 + m2 (l1^2 + l2^2 + 2 l1 l2 c2),  m2 (l2^2 + l1 l2 c2)],
            [m2 (l2^2 + l1 l2 c2),                      m2 l2^2            ]]
    C(q, qd) qd = m2 l1 l2 s2 [-(2 qd1 qd2 + qd2^2), qd1^2]
    g(q) = 0

With the paper's numbers this gives 1.873 + 0.898 c2, 0.384(9) + 0.449 c2 and 0.384(9), and the
velocity-product coefficients 2 m2 l1 l2 = 0.898 (``qd1 qd2``) and m2 l1 l2 = 0.449 (``qd2^2``,
``qd1^2``). :func:`paper_torques` keeps the paper's Eq. 6-7 as printed for comparison.

Version 2 (:func:`inverse_dynamics_v2`) adds joint 3 and a payload at the tool tip. The quill
(mass ``m3``, part of ``m2``) and the payload sit on the tip axis, so for joints 1-2 the payload
only adds to ``m2``, and joint 3, which slides along the vertical, is decoupled from them (the
tip's horizontal motion is orthogonal to its axis)::

    [tau1, tau2] = the model above with m2 + payload
    f3 = (m3 + payload) (d3_dd - g)      (f3 positive along +d3, i.e. downward; g = 9.81)

so holding still takes ``f3 = -(m3 + payload) g``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from scara.robot import Scara, ScaraError

__all__ = [
    "GRAVITY_M_S2",
    "J_PER_KWH",
    "STANDARD_GRAVITY_M_S2",
    "coriolis_matrix",
    "inverse_dynamics",
    "inverse_dynamics_v2",
    "mass_matrix",
    "mechanical_energy_j",
    "mechanical_power_w",
    "paper_torques",
]

#: Gravity used by the paper's Eq. 6-7 [m/s^2].
GRAVITY_M_S2 = 9.8
#: Joules in one kilowatt-hour.
J_PER_KWH = 3.6e6
#: Gravity of the version-2 model's joint 3 (also Drake's default) [m/s^2].
STANDARD_GRAVITY_M_S2 = 9.81


def mass_matrix(robot: Scara, q: ArrayLike) -> NDArray[np.float64]:
    """Return the joint-space mass matrix ``M(q)``, shape ``(..., 2, 2)`` [kg m^2]."""
    q = np.asarray(q, dtype=float)
    l1, l2, m1, m2 = robot.l1_m, robot.l2_m, robot.m1_kg, robot.m2_kg
    c2 = np.cos(q[..., 1])
    m = np.empty((*q.shape[:-1], 2, 2))
    m[..., 0, 0] = m1 * l1**2 + m2 * (l1**2 + l2**2 + 2.0 * l1 * l2 * c2)
    m[..., 0, 1] = m[..., 1, 0] = m2 * (l2**2 + l1 * l2 * c2)
    m[..., 1, 1] = m2 * l2**2
    return m


def coriolis_matrix(robot: Scara, q: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Return ``C(q, qd)`` (Christoffel form, ``Mdot - 2C`` skew), shape ``(..., 2, 2)``."""
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    h = robot.m2_kg * robot.l1_m * robot.l2_m * np.sin(q[..., 1])
    shape = np.broadcast_shapes(q.shape, qd.shape)[:-1]
    c = np.empty((*shape, 2, 2))
    c[..., 0, 0] = -h * qd[..., 1]
    c[..., 0, 1] = -h * (qd[..., 0] + qd[..., 1])
    c[..., 1, 0] = h * qd[..., 0]
    c[..., 1, 1] = 0.0
    return c


def inverse_dynamics(
    robot: Scara, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
) -> NDArray[np.float64]:
    """Return ``tau = M(q) qdd + C(q, qd) qd`` (no gravity in the plane), ``(..., 2)`` [N m]."""
    qd = np.asarray(qd, dtype=float)
    qdd = np.asarray(qdd, dtype=float)
    m = mass_matrix(robot, q)
    c = coriolis_matrix(robot, q, qd)
    return np.einsum("...ij,...j->...i", m, qdd) + np.einsum("...ij,...j->...i", c, qd)


def inverse_dynamics_v2(
    robot: Scara,
    q: ArrayLike,
    qd: ArrayLike,
    qdd: ArrayLike,
    *,
    payload_kg: float | None = None,
) -> NDArray[np.float64]:
    """Return the version-2 joint efforts ``[tau1, tau2, f3]`` of all three joints.

    Parameters
    ----------
    robot : Scara
        ``m2_kg``, ``m3_kg`` and (unless ``payload_kg`` is given) ``payload_kg`` are used.
    q, qd, qdd : (..., 3) array_like
        ``[theta1, theta2, d3]`` [rad, rad, m] and their first and second time derivatives.
    payload_kg : float or None, keyword-only
        Mass at the tool tip [kg], >= 0; None: ``robot.payload_kg``.

    Returns
    -------
    (..., 3) ndarray
        ``tau1, tau2`` [N m] from :func:`inverse_dynamics` with ``m2 + payload`` at the tip, and
        joint 3's force ``f3 = (m3 + payload) (d3_dd - g)`` [N], positive along +d3 (down).

    Raises
    ------
    ScaraError
        If ``payload_kg`` is negative or not finite.
    ValueError
        If the last axis of ``q``, ``qd`` or ``qdd`` is not 3.
    """
    carried = robot.payload_kg if payload_kg is None else float(payload_kg)
    if not (math.isfinite(carried) and carried >= 0):
        raise ScaraError(f"payload_kg must be a non-negative finite number, got {payload_kg!r}")
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    qdd = np.asarray(qdd, dtype=float)
    if q.shape[-1:] != (3,) or qd.shape[-1:] != (3,) or qdd.shape[-1:] != (3,):
        raise ValueError(
            f"q, qd, qdd must have shape (..., 3), got {q.shape}, {qd.shape}, {qdd.shape}"
        )
    loaded = dataclasses.replace(robot, m2_kg=robot.m2_kg + carried)
    tau = inverse_dynamics(loaded, q[..., :2], qd[..., :2], qdd[..., :2])
    f3 = (robot.m3_kg + carried) * (qdd[..., 2] - STANDARD_GRAVITY_M_S2)
    f3 = np.broadcast_to(f3, tau.shape[:-1])
    return np.concatenate([tau, f3[..., None]], axis=-1)


def paper_torques(q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> NDArray[np.float64]:
    """Return the joint torques of the paper's Eq. 6-7 exactly as published [N m].

    This is kept to reproduce the paper's figures; do not plan with it. It differs from the
    physical model (:func:`inverse_dynamics`) of the same arm in two ways:

    - **Gravity terms** ``12.574 C12 + 41.671 C1`` (``m2 g l2`` and ``(m1 + m2) g l1``): they are
      the gravity load of an arm whose joints turn about *horizontal* axes. A SCARA's joints 1 and
      2 turn about the vertical axis, so gravity exerts no torque on them.
    - **Velocity-product coefficients** ``0.769`` on ``S2 qd1 qd2`` and ``0.384`` on
      ``S2 qd2^2``: Lagrange's equations for these masses give ``2 m2 l1 l2 = 0.898`` and
      ``m2 l1 l2 = 0.449`` (the paper's own ``0.449 S2 qd1^2`` in Eq. 7 is consistent).

    Parameters
    ----------
    q, qd, qdd : (..., 2) array_like
        Joint positions [rad], velocities [rad/s], accelerations [rad/s^2].

    Returns
    -------
    (..., 2) ndarray
        ``[tau1, tau2]`` per Eq. 6-7.

    References
    ----------
    Batista et al., Appl. Sci. 13, 11642 (2023), Eq. 6-7.
    """
    q = np.asarray(q, dtype=float)
    qd = np.asarray(qd, dtype=float)
    qdd = np.asarray(qdd, dtype=float)
    c1, c2 = np.cos(q[..., 0]), np.cos(q[..., 1])
    s2 = np.sin(q[..., 1])
    c12 = np.cos(q[..., 0] + q[..., 1])
    w1, w2 = qd[..., 0], qd[..., 1]
    a1, a2 = qdd[..., 0], qdd[..., 1]
    tau1 = (
        (1.873 + 0.898 * c2) * a1
        + (0.384 + 0.449 * c2) * a2
        - 0.769 * s2 * w1 * w2
        - 0.384 * s2 * w2**2
        + 12.574 * c12
        + 41.671 * c1
    )
    tau2 = (0.384 + 0.449 * c2) * a1 + 0.384 * a2 + 0.449 * s2 * w1**2 + 12.574 * c12
    return np.stack([tau1, tau2], axis=-1)


def mechanical_power_w(tau: ArrayLike, qd: ArrayLike) -> NDArray[np.float64]:
    """Return the mechanical power of each joint, ``tau_i * qd_i``, shape ``(..., 2)`` [W]."""
    return np.asarray(tau, dtype=float) * np.asarray(qd, dtype=float)


def mechanical_energy_j(t_s: ArrayLike, tau: ArrayLike, qd: ArrayLike) -> float:
    """Return the energy the motors deliver, ``sum_i integral |tau_i qd_i| dt`` [J].

    The absolute value counts braking as work done, as a motor without regeneration does
    (paper Eq. 9 sums power times time). Trapezoidal rule on the given samples. Divide by
    :data:`J_PER_KWH` for the paper's kWh.

    Parameters
    ----------
    t_s : (N,) array_like
        Sample times [s], increasing.
    tau, qd : (N, 2) array_like
        Joint torques [N m] and velocities [rad/s] at those times.
    """
    t = np.asarray(t_s, dtype=float)
    p = np.abs(mechanical_power_w(tau, qd)).sum(axis=-1)
    if t.shape != p.shape:
        raise ValueError(f"t_s has shape {t.shape} but tau/qd give {p.shape}")
    if t.size < 2:
        return 0.0
    return float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(t)))
