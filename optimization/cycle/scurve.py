"""Joint 3 alone, from rest to rest in the least time: the jerk-limited "S-curve".

A pick-and-place leg's rise and descent move only the quill. Under a velocity bound ``v``, an
acceleration bound ``a`` and a jerk bound ``j`` the time-optimal rest-to-rest motion over a
distance ``D`` has piecewise-constant jerk in seven phases (jerk ``+j``, ``0``, ``-j``, cruise,
``-j``, ``0``, ``+j``), the classical closed form:

- ramps of ``T_j = a / j`` when the acceleration bound is reached (``v >= a^2 / j``), else of
  ``T_j = sqrt(v / j)``; the constant-acceleration phase ``T_a = v / a - T_j`` (or 0);
- when the distance is too short to reach ``v``, the peak velocity is lowered: with ``a``
  reached, ``v_p = a / 2 (-(a / j) + sqrt((a / j)^2 + 4 D / a))``, and if even that does not
  reach ``a``, ``T_j = (D / (2 j))^(1/3)`` and no constant phases.

The acceleration bound used is the smaller of joint 3's and what its force allows in both
directions with the carried mass, ``F / m - g`` (lifting pushes against gravity:
``f3 = m (d3_dd - g)``); every bound is taken times :data:`FILL`. Between consecutive phase
boundaries the jerk is constant, which is what the certificate's bounds between samples assume
(:mod:`optimization.arm.checks`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.limits import JointLimits
from scara import Scara
from scara.dynamics import STANDARD_GRAVITY_M_S2

__all__ = ["FILL", "SCurveMotion", "s_curve_phases", "vertical_move"]

Array = NDArray[np.float64]
#: The share of each bound the S-curve uses: the certificate's bounds between samples exceed a
#: limit that is reached exactly by up to half a sample interval's rate (as in
#: :func:`optimization.core.timing.rescale`).
FILL = 1.0 - 1e-4


def s_curve_phases(distance: float, v: float, a: float, j: float) -> list[tuple[float, float]]:
    """The phases ``(duration [s], jerk)`` of the time-optimal rest-to-rest motion over
    ``distance`` > 0 (module docstring), jerk signed for a positive distance."""
    if not all(x > 0 and math.isfinite(x) for x in (distance, v, a, j)):
        raise ValueError(f"s_curve_phases needs positive finite inputs, got {distance, v, a, j}")
    if v >= a * a / j:
        tj, ta = a / j, v / a - a / j
    else:
        tj, ta = math.sqrt(v / j), 0.0
    reach = v * (ta + 2.0 * tj)  # the distance of speeding up to v and back
    if distance >= reach:
        tv = (distance - reach) / v
    else:
        tv = 0.0
        vp = 0.5 * a * (-(a / j) + math.sqrt((a / j) ** 2 + 4.0 * distance / a))
        if vp >= a * a / j:
            tj, ta = a / j, vp / a - a / j
        else:
            tj, ta = (distance / (2.0 * j)) ** (1.0 / 3.0), 0.0
    phases = [(tj, j), (ta, 0.0), (tj, -j), (tv, 0.0), (tj, -j), (ta, 0.0), (tj, j)]
    return [(t, jj) for t, jj in phases if t > 0.0]


@dataclass(frozen=True)
class SCurveMotion:
    """Joint 3 from ``start`` to ``end`` (``(3,)`` configurations with equal joints 1-2) along
    the S-curve ``phases``; the phase boundaries are its breakpoints."""

    start: Array
    end: Array
    phases: tuple[tuple[float, float], ...]

    @property
    def duration_s(self) -> float:
        return float(sum(t for t, _ in self.phases))

    def breakpoints_s(self) -> Array:
        return np.concatenate([[0.0], np.cumsum([t for t, _ in self.phases])])

    def _states(self) -> Array:
        """Position, velocity, acceleration along the move at each phase start, ``(P + 1, 3)``."""
        out = [np.zeros(3)]
        for t, jj in self.phases:
            s, v, a = out[-1]
            out.append(
                np.array(
                    [
                        s + v * t + a * t * t / 2.0 + jj * t**3 / 6.0,
                        v + a * t + jj * t * t / 2.0,
                        a + jj * t,
                    ]
                )
            )
        return np.vstack(out)

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(np.asarray(t, dtype=float).reshape(-1), 0.0, self.duration_s)
        if not self.phases:  # no move at all
            rest = np.zeros((tt.size, 3))
            return np.tile(self.start, (tt.size, 1)), rest, rest.copy(), rest.copy()
        bounds = self.breakpoints_s()
        states = self._states()
        jerks = np.array([jj for _, jj in self.phases] + [0.0])
        k = np.clip(np.searchsorted(bounds, tt, side="right") - 1, 0, len(self.phases) - 1)
        h = tt - bounds[k]
        s0, v0, a0 = states[k, 0], states[k, 1], states[k, 2]
        jj = jerks[k]
        s = s0 + v0 * h + a0 * h * h / 2.0 + jj * h**3 / 6.0
        v = v0 + a0 * h + jj * h * h / 2.0
        acc = a0 + jj * h
        at_end = tt >= self.duration_s
        total = float(states[-1, 0])
        s = np.where(at_end, total, s)
        v, acc, jerk = (np.where(at_end, 0.0, x) for x in (v, acc, jj))
        sign = 1.0 if self.end[2] >= self.start[2] else -1.0
        # The exact end: scale the path so that the integrated distance lands on it.
        length = abs(float(self.end[2] - self.start[2]))
        scale = length / total if total > 0 else 0.0
        q = np.tile(self.start, (tt.size, 1))
        q[:, 2] = self.start[2] + sign * scale * s
        rates = []
        for x in (v, acc, jerk):
            r = np.zeros((tt.size, 3))
            r[:, 2] = sign * scale * x
            rates.append(r)
        return q, rates[0], rates[1], rates[2]


def vertical_move(
    robot: Scara, limits: JointLimits, start: ArrayLike, end: ArrayLike
) -> SCurveMotion:
    """The time-optimal motion of joint 3 alone from ``start`` to ``end`` (module docstring),
    with ``limits``' payload.

    Equal ends give a motion of no duration.

    Raises
    ------
    ValueError
        If joints 1-2 differ between ``start`` and ``end``.
    """
    a, b = np.asarray(start, dtype=float), np.asarray(end, dtype=float)
    if np.any(np.abs(a[:2] - b[:2]) > 1e-12):
        raise ValueError("a vertical move keeps joints 1-2 still")
    mass = robot.m3_kg + limits.payload_kg
    accel = min(
        float(limits.acceleration[2]), float(limits.effort[2]) / mass - STANDARD_GRAVITY_M_S2
    )
    if abs(float(b[2] - a[2])) <= 1e-12:
        return SCurveMotion(a, b, ())
    phases = s_curve_phases(
        abs(float(b[2] - a[2])),
        FILL * float(limits.velocity[2]),
        FILL * accel,
        FILL * float(limits.jerk[2]),
    )
    return SCurveMotion(a, b, tuple(phases))
