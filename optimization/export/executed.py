"""The motion a controller runs between the points it was given.

A controller that receives points ``(t_i, q_i)``, and maybe velocities and accelerations, moves
between them on its own: ROS 2's ``joint_trajectory_controller`` joins two points by the
polynomial that matches what they carry (linear with positions only, a cubic with velocities, a
quintic with accelerations too), and a drive in cyclic synchronous position mode holds or ramps
linearly between two cycles' set-points. :class:`Interpolated` is that motion, with analytic
derivatives, so the toolkit's certificate can check it like any planned motion
(:mod:`optimization.core.certificate`).

A polynomial of degree 1 or 3 joins its neighbour with a jump in velocity or in acceleration:
an unbounded acceleration or jerk that no sampling sees. :meth:`Interpolated.jumps` lists them.
The same class, of degree 5 through a result file's samples (exact at the samples, which carry
position, velocity and acceleration), is the certified trajectory as that file holds it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Interpolated", "Jump"]

Array = NDArray[np.float64]

#: The degree joining two points that carry positions, velocities, accelerations.
DEGREES = (1, 3, 5)


@dataclass(frozen=True)
class Jump:
    """The largest step of a derivative at a point: ``order`` 1 for velocity, 2 acceleration."""

    order: int
    joint: int
    t_s: float
    size: float


@dataclass(frozen=True)
class Interpolated:
    """Points ``t`` ``(N,)`` with ``q``, ``qd``, ``qdd`` ``(N, n)`` joined per segment by the
    polynomial of ``degree`` 1, 3 or 5 that matches positions (and velocities, and
    accelerations) at both ends. Before ``t[0]`` and after ``t[-1]`` it holds the end point."""

    t: Array
    q: Array
    qd: Array
    qdd: Array
    degree: int

    def __post_init__(self) -> None:
        if self.degree not in DEGREES:
            raise ValueError(f"degree must be one of {DEGREES}, got {self.degree}")
        if self.t.ndim != 1 or self.t.size < 2 or not np.all(np.diff(self.t) > 0.0):
            raise ValueError("t must hold two or more increasing times")
        object.__setattr__(self, "_coef", _coefficients(self))

    @classmethod
    def through(
        cls, t: ArrayLike, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, degree: int = 5
    ) -> Interpolated:
        return cls(
            np.asarray(t, dtype=float),
            np.asarray(q, dtype=float),
            np.asarray(qd, dtype=float),
            np.asarray(qdd, dtype=float),
            degree,
        )

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0])

    def breakpoints_s(self) -> Array:
        return np.asarray(self.t - self.t[0])

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        """``q, qd, qdd, qddd`` at times ``t`` measured from ``t[0]``, each ``(M, n)``."""
        tt = np.atleast_1d(np.asarray(t, dtype=float)) + self.t[0]
        inside = (tt >= self.t[0]) & (tt <= self.t[-1])
        k = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.t.size - 2)
        h = (self.t[k + 1] - self.t[k])[:, None]
        s = np.clip((tt - self.t[k]) / h[:, 0], 0.0, 1.0)[:, None]
        c: Array = self._coef[k]  # type: ignore[attr-defined]  # (M, 6, n)
        powers = np.arange(6)
        out = []
        for order in range(4):
            # d^order/ds^order of sum c_j s^j, then divided by h^order.
            fall = np.array([_falling(int(j), order) for j in powers], dtype=np.float64)
            exps = np.maximum(powers - order, 0)
            basis = fall[None, :] * s ** exps[None, :]  # (M, 6)
            value = np.einsum("mj,mjn->mn", basis, c) / h**order
            if order > 0:
                value = np.where(inside[:, None], value, 0.0)
            out.append(value)
        return out[0], out[1], out[2], out[3]

    def jumps(self) -> list[Jump]:
        """The largest step, per joint, of the velocity (degree 1) or the acceleration (degree
        3) at the points, the ends included (the motion starts and ends at rest)."""
        if self.degree == 5:
            return []
        order = 1 if self.degree == 1 else 2
        eps = 1e-12
        inner = self.t - self.t[0]
        left = self.evaluate(np.maximum(inner - eps, 0.0))[order]
        right = self.evaluate(np.minimum(inner + eps, self.duration_s))[order]
        left[0] = 0.0
        right[-1] = 0.0
        step = np.abs(right - left)
        found = []
        for joint in range(step.shape[1]):
            i = int(np.argmax(step[:, joint]))
            if step[i, joint] > 1e-9:
                found.append(Jump(order, joint, float(inner[i]), float(step[i, joint])))
        return found


def _falling(j: int, order: int) -> int:
    out = 1
    for m in range(order):
        out *= j - m
    return out if j >= order else 0


def _coefficients(p: Interpolated) -> Array:
    """``(N - 1, 6, n)``: each segment's polynomial in ``s = (t - t_i) / h``."""
    h = np.diff(p.t)[:, None]
    p0, p1 = p.q[:-1], p.q[1:]
    dp = p1 - p0
    n = p.q.shape[1]
    c = np.zeros((h.shape[0], 6, n))
    c[:, 0] = p0
    if p.degree == 1:
        c[:, 1] = dp
        return c
    v0, v1 = p.qd[:-1] * h, p.qd[1:] * h
    if p.degree == 3:
        c[:, 1] = v0
        c[:, 2] = 3.0 * dp - 2.0 * v0 - v1
        c[:, 3] = -2.0 * dp + v0 + v1
        return c
    a0, a1 = p.qdd[:-1] * h**2, p.qdd[1:] * h**2
    c[:, 1] = v0
    c[:, 2] = 0.5 * a0
    c[:, 3] = 10.0 * dp - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1
    c[:, 4] = -15.0 * dp + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1
    c[:, 5] = 6.0 * dp - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1
    return c
