"""Geometric joint paths, time laws and timed motions, all with analytic derivatives.

Two interfaces, as in toppra:

- a *path* ``q(u)`` over a path interval ``[0, L]`` (``u`` an arc length in metres), evaluated by
  ``path(u, order)`` for ``order`` 0 to 3 (toppra's ``AbstractGeometricPath`` protocol, so a path
  can be handed to toppra directly);
- a *motion* ``q(t)`` over ``[0, duration_s]``, evaluated by ``motion.evaluate(t)`` which returns
  ``(q, qd, qdd, qddd)``, each ``(N, 2)`` [rad, rad/s, rad/s^2, rad/s^3].

Every derivative is analytic (B-spline derivatives, the chain rule, closed-form kinematics);
nothing is differenced numerically.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from scara import Scara, fk, ik_path, jacobian

__all__ = [
    "ChainMotion",
    "JointLine",
    "JointPath",
    "LinePath",
    "Motion",
    "PathMotion",
    "ScaledMotion",
    "SplineMotion",
    "SplinePath",
    "TimeLaw",
    "clamped_uniform_knots",
    "sample_times",
]

Array = NDArray[np.float64]


class JointPath(Protocol):
    """A geometric path in joint space, ``q(u)`` for ``u`` in ``path_interval``."""

    @property
    def dof(self) -> int: ...

    @property
    def path_interval(self) -> Array: ...

    def __call__(self, u: ArrayLike, order: int = 0) -> Array: ...


class Motion(Protocol):
    """A timed joint trajectory on ``[0, duration_s]``."""

    @property
    def duration_s(self) -> float: ...

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]: ...

    def breakpoints_s(self) -> Array:
        """Times where a derivative up to the jerk may have a kink (knots), increasing."""
        ...


def sample_times(duration_s: float, dt_s: float) -> Array:
    """Return ``t = k dt`` for ``k = 0, 1, ...`` while ``t < duration``, then ``duration``.

    The last step is in ``(0, dt]`` (the result file's convention). ``duration_s = 0`` gives
    ``[0]``.
    """
    if not (math.isfinite(duration_s) and duration_s >= 0):
        raise ValueError(f"duration_s must be finite and >= 0, got {duration_s!r}")
    if not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be finite and > 0, got {dt_s!r}")
    if duration_s == 0:
        return np.zeros(1)
    n = math.ceil(duration_s / dt_s) + 1
    t = np.arange(n, dtype=float) * dt_s
    t = t[t < duration_s]
    return np.append(t, duration_s)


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
        q = ik_path(self.robot, points, elbow=self.elbow)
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


# Time laws -------------------------------------------------------------------------------------
@dataclass(frozen=True)
class TimeLaw:
    """A path position ``s(t)`` from rest to rest: a toppra profile smoothed by moving averages.

    The raw profile ``sd(t)`` is piecewise linear (constant path acceleration between toppra's
    grid points, from rest to rest). Two causal moving averages of widths ``w1`` and ``w2`` are
    applied to it, exactly: with ``H`` the third antiderivative of the raw ``sd``,

        s(t) = [H(t) - H(t - w1) - H(t - w2) + H(t - w1 - w2)] / (w1 w2),

    and ``sd``, ``sdd``, ``sddd`` are the same combination of ``H'``, ``H''`` and ``H''' = sd_raw``.
    The result starts and ends at rest with zero path acceleration, its path jerk is continuous and
    piecewise linear (bounded), and
    the duration grows by ``w1 + w2``. The moving averages keep the integral, so ``s`` still ends
    at the path length.

    Build with :meth:`from_profile`.
    """

    antiderivatives: tuple[BSpline, ...]  # H, H', H'', H''' (the raw sd)
    windows_s: tuple[float, ...]
    raw_duration_s: float
    length_m: float

    @classmethod
    def from_profile(
        cls,
        t_s: ArrayLike,
        sd: ArrayLike,
        length_m: float,
        *,
        windows_s: Sequence[float] = (0.1, 0.2),
    ) -> TimeLaw:
        """Build from a piecewise-linear path-velocity profile ``sd(t)`` from rest to rest.

        Parameters
        ----------
        t_s : (N,) array_like
            Increasing times, ``t[0] = 0`` [s].
        sd : (N,) array_like
            Path velocity at ``t`` [m/s]; the first and last are taken as 0.
        length_m : float
            Path length (the integral of ``sd``) [m].
        windows_s : sequence of 2 float, keyword-only
            Widths of the two moving averages [s], > 0.
        """
        t = np.asarray(t_s, dtype=float)
        v = np.asarray(sd, dtype=float).copy()
        if t.ndim != 1 or v.shape != t.shape or t.size < 2 or np.any(np.diff(t) <= 0):
            raise ValueError("t_s must be increasing and sd of the same shape, N >= 2")
        w = tuple(float(x) for x in windows_s)
        if len(w) != 2 or min(w) <= 0:
            raise ValueError(f"windows_s must be two positive widths, got {windows_s!r}")
        v[0] = v[-1] = 0.0
        duration = float(t[-1] - t[0])
        # The integral of the piecewise-linear profile, made exactly length_m.
        area = float(np.sum(0.5 * (v[1:] + v[:-1]) * np.diff(t)))
        if not area > 0:
            raise ValueError("the velocity profile has no area")
        v *= length_m / area
        pad = w[0] + w[1]
        x = np.concatenate([[-pad], t - t[0], [duration + pad]])
        y = np.concatenate([[0.0], v, [0.0]])
        f = BSpline(np.concatenate([[x[0]], x, [x[-1]]]), y, 1)
        h3 = f.antiderivative(3)
        chain = (h3, h3.derivative(1), h3.derivative(2), f)
        return cls(antiderivatives=chain, windows_s=w, raw_duration_s=duration, length_m=length_m)

    @property
    def duration_s(self) -> float:
        return self.raw_duration_s + sum(self.windows_s)

    def breakpoints_s(self) -> Array:
        """Times where the path jerk has a kink: the raw grid times shifted by the windows."""
        raw = np.unique(self.antiderivatives[3].t)
        w1, w2 = self.windows_s
        out = np.concatenate([raw, raw + w1, raw + w2, raw + w1 + w2])
        out = out[(out >= 0.0) & (out <= self.duration_s)]
        return np.asarray(np.unique(out))

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        """Return ``s, sd, sdd, sddd`` at times ``t`` (clipped to ``[0, duration]``)."""
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s)
        w1, w2 = self.windows_s
        shifts = ((0.0, 1.0), (w1, -1.0), (w2, -1.0), (w1 + w2, 1.0))
        out = []
        for order in range(4):
            g = self.antiderivatives[order]
            val = np.zeros_like(tt)
            for shift, sign in shifts:
                val += sign * g(tt - shift)
            out.append(val / (w1 * w2))
        end = tt >= self.duration_s
        s = np.where(end, self.length_m, np.clip(out[0], 0.0, self.length_m))
        sd, sdd, sddd = (np.where(end | (tt <= 0.0), 0.0, x) for x in out[1:])
        return s, sd, sdd, sddd


# Motions ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class PathMotion:
    """A path followed with a time law: ``q(t) = path(law.s(t))`` by the chain rule."""

    path: JointPath
    law: TimeLaw

    @property
    def duration_s(self) -> float:
        return self.law.duration_s

    def breakpoints_s(self) -> Array:
        return self.law.breakpoints_s()

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        s, sd, sdd, sddd = self.law.evaluate(t)
        if isinstance(self.path, LinePath):
            p0, p1, p2, p3 = self.path.derivatives(s)
        else:
            p0, p1, p2, p3 = (self.path(s, k) for k in range(4))
        sd_, sdd_, sddd_ = sd[:, None], sdd[:, None], sddd[:, None]
        qd = p1 * sd_
        qdd = p2 * sd_**2 + p1 * sdd_
        qddd = p3 * sd_**3 + 3.0 * p2 * sd_ * sdd_ + p1 * sddd_
        return p0, qd, qdd, qddd


@dataclass(frozen=True)
class SplineMotion:
    """A joint B-spline in time, ``q(t)`` on ``[0, duration_s]`` (e.g. Drake KTO's result)."""

    spline: BSpline

    @classmethod
    def from_control_points(
        cls, control_points: ArrayLike, order: int, duration_s: float
    ) -> SplineMotion:
        """Clamped uniform knots on ``[0, duration_s]``; ``control_points`` is ``(n, 2)``."""
        cp = np.asarray(control_points, dtype=float)
        knots = clamped_uniform_knots(cp.shape[0], order, 0.0, duration_s)
        return cls(spline=BSpline(knots, cp, order - 1))

    @property
    def duration_s(self) -> float:
        return float(self.spline.t[-1] - self.spline.t[0])

    @property
    def control_points(self) -> Array:
        return np.asarray(self.spline.c)

    def breakpoints_s(self) -> Array:
        return np.asarray(np.unique(self.spline.t))

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s)
        q0, q1, q2, q3 = (np.asarray(self.spline(tt, nu=k)) for k in range(4))
        return q0, q1, q2, q3

    def scaled(self, factor: float) -> SplineMotion:
        """The same path ``factor`` times slower (knots scaled; exact)."""
        s = self.spline
        return SplineMotion(spline=BSpline(s.t * factor, s.c, s.k))


@dataclass(frozen=True)
class ScaledMotion:
    """``base`` run ``factor`` times slower: ``q(t) = base(t / factor)``."""

    base: Motion
    factor: float

    @property
    def duration_s(self) -> float:
        return self.base.duration_s * self.factor

    def breakpoints_s(self) -> Array:
        return np.asarray(self.base.breakpoints_s() * self.factor)

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        k = self.factor
        q, qd, qdd, qddd = self.base.evaluate(np.asarray(t, dtype=float) / k)
        return q, qd / k, qdd / k**2, qddd / k**3


@dataclass(frozen=True)
class ChainMotion:
    """Motions run one after the other (each from rest to rest)."""

    parts: tuple[Motion, ...]

    @property
    def starts_s(self) -> Array:
        return np.concatenate([[0.0], np.cumsum([p.duration_s for p in self.parts])])

    @property
    def duration_s(self) -> float:
        return float(self.starts_s[-1])

    def breakpoints_s(self) -> Array:
        starts = self.starts_s
        parts = [p.breakpoints_s() + t0 for p, t0 in zip(self.parts, starts[:-1], strict=True)]
        return np.asarray(np.unique(np.concatenate([*parts, starts])))

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(np.asarray(t, dtype=float).reshape(-1), 0.0, self.duration_s)
        starts = self.starts_s
        which = np.clip(np.searchsorted(starts, tt, side="right") - 1, 0, len(self.parts) - 1)
        dof = self.parts[0].evaluate(np.zeros(1))[0].shape[-1]
        out = [np.empty((tt.size, dof)) for _ in range(4)]
        for i, part in enumerate(self.parts):
            mask = which == i
            if mask.any():
                vals = part.evaluate(tt[mask] - starts[i])
                for o, v in zip(out, vals, strict=True):
                    o[mask] = v
        return out[0], out[1], out[2], out[3]
