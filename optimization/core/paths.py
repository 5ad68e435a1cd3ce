"""Geometric joint paths ``q(u)``, with analytic derivatives up to the third.

A *path* ``q(u)`` lives on a path interval ``[0, L]`` (``u`` an arc length: metres of the tool
point, or radians in joint space) and is evaluated by ``path(u, order)`` for ``order`` 0 to 3:
toppra's ``AbstractGeometricPath`` protocol, so a path can be handed to toppra directly. A time law
turns it into a timed motion (:mod:`optimization.core.motion`). Every derivative is analytic
(B-spline derivatives, closed-form kinematics); nothing is differenced numerically.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from scara import Scara, fk, ik_path, jacobian
from tpp.tolerances import HARD_TOL_M

__all__ = [
    "JointLine",
    "JointPath",
    "LinePath",
    "SplinePath",
    "clamped_uniform_knots",
    "tool_derivatives",
]

Array = NDArray[np.float64]


class JointPath(Protocol):
    """A geometric path in joint space, ``q(u)`` for ``u`` in ``path_interval``."""

    @property
    def dof(self) -> int: ...

    @property
    def path_interval(self) -> Array: ...

    def __call__(self, u: ArrayLike, order: int = 0) -> Array: ...


def clamped_uniform_knots(num_control_points: int, order: int, t0: float, t1: float) -> Array:
    """Return the clamped uniform knot vector of Drake's ``KnotVectorType.kClampedUniform``.

    ``order`` is the B-spline order (degree + 1); the vector has ``num_control_points + order``
    entries, ``order`` of them at each end.
    """
    if num_control_points < order:
        raise ValueError(f"need at least {order} control points, got {num_control_points}")
    interior = num_control_points - order
    inner = np.linspace(0.0, 1.0, interior + 2)
    unit = np.concatenate([np.zeros(order - 1), inner, np.ones(order - 1)])
    return np.asarray(t0 + (t1 - t0) * unit)


# Paths -----------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SplinePath:
    """A joint-space B-spline ``q(u)`` on ``[0, length_m]``.

    Attributes
    ----------
    spline : scipy.interpolate.BSpline
        Vector-valued (2 columns), clamped.
    length_m : float
        End of the path interval (the arc length of the polyline it was fitted to) [m].
    """

    spline: BSpline
    length_m: float

    @classmethod
    def fit(
        cls,
        u: ArrayLike,
        q: ArrayLike,
        *,
        num_control_points: int,
        degree: int = 5,
    ) -> SplinePath:
        """Least-squares fit with the end points interpolated exactly.

        Parameters
        ----------
        u : (M,) array_like
            Increasing path parameters, ``u[0] = 0`` [m].
        q : (M, 2) array_like
            Joint values at ``u`` [rad].
        num_control_points : int, keyword-only
            At least ``degree + 1``; uniform interior knots.
        degree : int, keyword-only
        """
        u = np.asarray(u, dtype=float)
        q = np.asarray(q, dtype=float)
        if u.ndim != 1 or q.shape != (u.size, 2) or u.size < 2:
            raise ValueError(f"u must be (M,), q (M, 2) with M >= 2; got {u.shape}, {q.shape}")
        length = float(u[-1])
        n = max(int(num_control_points), degree + 1)
        knots = clamped_uniform_knots(n, degree + 1, 0.0, length)
        basis = BSpline.design_matrix(np.clip(u, 0.0, length), knots, degree).toarray()
        coef = np.empty((n, 2))
        coef[0], coef[-1] = q[0], q[-1]
        rhs = q - basis[:, :1] @ coef[:1] - basis[:, -1:] @ coef[-1:]
        inner = basis[:, 1:-1]
        coef[1:-1] = np.linalg.lstsq(inner, rhs, rcond=None)[0]
        return cls(spline=BSpline(knots, coef, degree), length_m=length)

    @property
    def dof(self) -> int:
        return 2

    @property
    def path_interval(self) -> Array:
        return np.array([0.0, self.length_m])

    def __call__(self, u: ArrayLike, order: int = 0) -> Array:
        uu = np.clip(np.asarray(u, dtype=float), 0.0, self.length_m)
        return np.asarray(self.spline(uu, nu=order))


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


@dataclass(frozen=True)
class LinePath:
    """A straight Cartesian segment ``a -> b`` of the tool, lifted to joint space by IK.

    ``q(u) = ik(a + u (b - a) / |b - a|)`` on one elbow branch; the derivatives come from
    ``J q' = p'``, ``J q'' = p'' - r2(q')``, ``J q''' = p''' - r3(q', q'')`` with ``p'' = p''' = 0``
    (closed form, see :func:`_velocity_terms`). Singular only at full stretch (theta2 = 0).
    """

    robot: Scara
    a: tuple[float, float]
    b: tuple[float, float]
    elbow: int

    @property
    def length_m(self) -> float:
        return float(math.dist(self.a, self.b))

    @property
    def dof(self) -> int:
        return 2

    @property
    def path_interval(self) -> Array:
        return np.array([0.0, self.length_m])

    def __call__(self, u: ArrayLike, order: int = 0) -> Array:
        return self.derivatives(u)[order]

    def derivatives(self, u: ArrayLike) -> tuple[Array, Array, Array, Array]:
        """Return ``q, q', q'', q'''`` at ``u``, each of shape ``u.shape + (2,)``."""
        uu = np.asarray(u, dtype=float)
        flat = np.clip(uu.reshape(-1), 0.0, self.length_m)
        a, b = np.asarray(self.a), np.asarray(self.b)
        direction = (b - a) / self.length_m
        points = a + flat[:, None] * direction
        q = ik_path(self.robot, points, elbow=self.elbow, reach_tol_m=HARD_TOL_M)
        jac = jacobian(self.robot, q)
        q1: Array = np.linalg.solve(jac, np.broadcast_to(direction, q.shape)[..., None])[..., 0]
        r2, _ = _velocity_terms(self.robot, q, q1, np.zeros_like(q1))
        q2 = np.asarray(np.linalg.solve(jac, -r2[..., None])[..., 0], dtype=float)
        _, r3 = _velocity_terms(self.robot, q, q1, q2)
        q3 = np.asarray(np.linalg.solve(jac, -r3[..., None])[..., 0], dtype=float)
        shape = (*uu.shape, 2)
        return q.reshape(shape), q1.reshape(shape), q2.reshape(shape), q3.reshape(shape)


def _velocity_terms(robot: Scara, q: Array, qd: Array, qdd: Array) -> tuple[Array, Array]:
    """Return ``r2, r3`` with ``p'' = J q'' + r2`` and ``p''' = J q''' + r3``.

    With ``p = l1 e(phi1) + l2 e(phi12)``, ``e = (cos, sin)``, ``n = (-sin, cos)``:
    ``r2 = -sum l phi'^2 e`` and ``r3 = -sum l (3 phi' phi'' e + phi'^3 n)``.
    """
    r2 = np.zeros_like(q)
    r3 = np.zeros_like(q)
    phis = (q[..., 0], q[..., 0] + q[..., 1])
    w = (qd[..., 0], qd[..., 0] + qd[..., 1])
    al = (qdd[..., 0], qdd[..., 0] + qdd[..., 1])
    for length, phi, wi, ai in zip((robot.l1_m, robot.l2_m), phis, w, al, strict=True):
        e = np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        n = np.stack([-np.sin(phi), np.cos(phi)], axis=-1)
        r2 -= length * (wi**2)[..., None] * e
        r3 -= length * ((3.0 * wi * ai)[..., None] * e + (wi**3)[..., None] * n)
    return r2, r3


def tool_derivatives(robot: Scara, q: Array, qd: Array, qdd: Array) -> tuple[Array, Array, Array]:
    """Return the tool point, its velocity and acceleration, each ``(N, 2)`` [m, m/s, m/s^2]."""
    p = fk(robot, q)
    v = np.einsum("...ij,...j->...i", jacobian(robot, q), qd)
    r2, _ = _velocity_terms(robot, q, qd, qdd)
    acc = np.einsum("...ij,...j->...i", jacobian(robot, q), qdd) + r2
    return p, v, acc
