"""Time laws and timed motions, with analytic derivatives.

A *motion* ``q(t)`` over ``[0, duration_s]`` is evaluated by ``motion.evaluate(t)``, which returns
``(q, qd, qdd, qddd)``, each ``(N, n)`` for ``n`` joints [rad, rad/s, rad/s^2, rad/s^3; m, m/s,
... for joint 3]: a path (:mod:`optimization.core.paths`) followed with a time law, a B-spline in
time (KTO's result), a motion run slower, or motions one after the other. As in toppra, the path
and the motion are two interfaces. Every derivative is analytic (the chain rule, B-spline
derivatives); nothing is differenced numerically.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import BSpline

from optimization.core.paths import JointPath, LinePath, clamped_uniform_knots

__all__ = [
    "ChainMotion",
    "Motion",
    "PathMotion",
    "ScaledMotion",
    "SplineMotion",
    "TimeLaw",
    "Window",
    "sample_times",
]

Array = NDArray[np.float64]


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


@dataclass(frozen=True)
class Window:
    """``base`` on ``[t0, t1]``, shifted to ``[0, t1 - t0]``."""

    base: Motion
    t0: float
    t1: float

    @property
    def duration_s(self) -> float:
        return self.t1 - self.t0

    def breakpoints_s(self) -> Array:
        b = np.asarray(self.base.breakpoints_s(), dtype=float)
        inside = b[(b > self.t0) & (b < self.t1)] - self.t0
        return np.asarray(np.concatenate([[0.0], inside, [self.duration_s]]))

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(np.asarray(t, dtype=float).reshape(-1), 0.0, self.duration_s)
        return self.base.evaluate(self.t0 + tt)
