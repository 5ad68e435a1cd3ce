"""Bounds between samples on a timed motion's rates and efforts (version 1's two joints).

A certificate that looks at samples only trusts that nothing happens between them. This module
bounds the velocity, acceleration, jerk and torque of a version-1 motion (joints 1-2) on every
interval between samples, the way the version-2 certificate does for three joints
(:mod:`optimization.arm.certify`). The motion is sampled on the certificate's grid and at its
breakpoints (where a derivative up to the jerk may kink), and on an interval ``[t_k, t_k + h]``:

- ``|jerk| <= J = max(|j_k|, |j_k+1|)``: exact when the jerk is linear between breakpoints, as it
  is for Drake KTO's quartic B-splines (the version-1 result in most runs) and for straight
  joint-space segments under a smoothed toppra law; for a curved path under a toppra law (the
  fallback routes) it is the jerk at the samples and breakpoints, the one value the bounds take
  from samples;
- ``|qdd| <= A = max(|a_k|, |a_k+1|) + J h / 2`` and ``|qd| <= V = max(|v_k|, |v_k+1|) + A h / 2``
  joint by joint (a function whose slope is bounded by ``S`` exceeds its larger end value by at
  most ``S h / 2``);
- ``|tau| <= max(|tau_k|, |tau_k+1|) + R h / 2`` with ``R`` a bound on ``|d tau / dt|`` from
  ``V``, ``A`` and ``J`` (:func:`effort_rate_bound`; ``tau`` by :func:`scara.inverse_dynamics`,
  the consistent model, equal to Drake's to rounding).

An interval whose bound breaks a limit while its ends keep it is halved and bounded again (up to
``MAX_REFINE`` times); what is left is the bound. The motions this toolkit writes are rescaled to
``1 - 1e-4`` of their binding limit, so the halvings clear them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from optimization.core.motion import Motion, sample_times
from scara import Scara, inverse_dynamics

__all__ = ["MAX_REFINE", "RateBounds", "effort_rate_bound", "rate_bounds"]

Array = NDArray[np.float64]
#: Halvings of an interval whose bounds break a limit before the bound stands.
MAX_REFINE = 12
#: The quantities bounded, in the order of :attr:`RateBounds.ratios`.
QUANTITIES = ("velocity", "acceleration", "jerk", "torque")


def effort_rate_bound(robot: Scara, payload_kg: float, v: Array, a: Array, j: Array) -> Array:
    """A bound on ``|d/dt [tau1, tau2, f3]|`` given bounds ``v``, ``a``, ``j`` ``(N, 3)`` on
    ``|qd|``, ``|qdd|``, ``|qddd|``: the time derivative of the point-mass model (``m2`` plus
    the payload at the tip, ``|sin|, |cos| <= 1``), term by term. With
    ``b = m l1 l2``, ``c = m l2^2`` and ``a0 = m1 l1^2 + m (l1^2 + l2^2)``:

    - ``tau1 = (a0 + 2 b cos th2) th1'' + (c + b cos th2) th2'' - b sin th2 (2 th1' th2' + th2'^2)``
    - ``tau2 = (c + b cos th2) th1'' + c th2'' + b sin th2 th1'^2``
    - ``f3 = (m3 + payload) (d3'' - g)``.

    Version 1 passes zeros for the third joint and no payload (its model is the first two rows).
    """
    m = robot.m2_kg + payload_kg
    l1, l2 = robot.l1_m, robot.l2_m
    a0 = robot.m1_kg * l1 * l1 + m * (l1 * l1 + l2 * l2)
    b = m * l1 * l2
    c = m * l2 * l2
    v1, v2 = v[:, 0], v[:, 1]
    a1, a2 = a[:, 0], a[:, 1]
    j1, j2 = j[:, 0], j[:, 1]
    r1 = (
        (a0 + 2 * b) * j1
        + 2 * b * v2 * a1  # d/dt of 2 b cos th2, times th1''
        + (c + b) * j2
        + b * v2 * a2  # d/dt of b cos th2, times th2''
        + b * v2 * (2 * v1 * v2 + v2 * v2)  # d/dt of sin th2
        + b * (2 * a1 * v2 + 2 * v1 * a2 + 2 * v2 * a2)
    )
    r2 = (c + b) * j1 + b * v2 * a1 + c * j2 + b * v2 * v1 * v1 + 2 * b * v1 * a1
    r3 = (robot.m3_kg + payload_kg) * j[:, 2]
    return np.column_stack([r1, r2, r3])


@dataclass(frozen=True)
class RateBounds:
    """What :func:`rate_bounds` found.

    Attributes
    ----------
    ratios : dict
        Per quantity (``velocity``, ``acceleration``, ``jerk``, ``torque``) the largest bound over
        the motion divided by the limit, per joint.
    worst_time_s : dict
        Per quantity, the start of the interval with the largest ratio [s].
    intervals : int
        Intervals bounded, halvings included.
    """

    ratios: dict[str, tuple[float, ...]]
    worst_time_s: dict[str, float]
    intervals: int


def _sample(motion: Motion, robot: Scara, t: Array) -> dict[str, Array]:
    q, qd, qdd, qddd = motion.evaluate(t)
    tau = inverse_dynamics(robot, q, qd, qdd)
    return {"t": t, "velocity": qd, "acceleration": qdd, "jerk": qddd, "torque": tau}


def _bounds(robot: Scara, a: dict[str, Array], b: dict[str, Array]) -> dict[str, Array]:
    """Per interval ``[a_k, b_k]`` the bound of each quantity per joint (module docstring)."""
    h = (b["t"] - a["t"])[:, None]

    def over(name: str, slope: Array) -> Array:
        return np.asarray(np.maximum(np.abs(a[name]), np.abs(b[name])) + 0.5 * slope * h)

    jerk = np.maximum(np.abs(a["jerk"]), np.abs(b["jerk"]))
    acc = over("acceleration", jerk)
    vel = over("velocity", acc)
    zero = np.zeros((h.shape[0], 1))
    rate = effort_rate_bound(
        robot, 0.0, np.hstack([vel, zero]), np.hstack([acc, zero]), np.hstack([jerk, zero])
    )[:, :2]
    return {"velocity": vel, "acceleration": acc, "jerk": jerk, "torque": over("torque", rate)}


def _take(s: dict[str, Array], index: NDArray[np.intp]) -> dict[str, Array]:
    return {k: v[index] for k, v in s.items()}


def rate_bounds(
    motion: Motion, robot: Scara, *, dt_s: float = 1e-3, max_refine: int = MAX_REFINE
) -> RateBounds:
    """Bound the motion's rates and torques between samples ``dt_s`` apart (module docstring).

    Parameters
    ----------
    motion : Motion
        A version-1 motion (joints 1-2) with finite samples.
    robot : Scara
    dt_s : float, keyword-only
        The sampling step [s]; the breakpoints are added to it.
    max_refine : int, keyword-only
        Halvings of an interval whose bound breaks a limit while its ends keep it.
    """
    limits = {
        "velocity": np.asarray(robot.velocity, dtype=float),
        "acceleration": np.asarray(robot.acceleration, dtype=float),
        "jerk": np.asarray(robot.jerk, dtype=float),
        "torque": np.asarray(robot.torque, dtype=float),
    }
    t = sample_times(motion.duration_s, dt_s)
    t = np.union1d(t, np.clip(motion.breakpoints_s(), 0.0, motion.duration_s))
    points = _sample(motion, robot, t)
    n = t.size
    a, b = _take(points, np.arange(n - 1)), _take(points, np.arange(1, n))
    ratios = {name: np.zeros(2) for name in QUANTITIES}
    worst = dict.fromkeys(QUANTITIES, 0.0)
    intervals = 0
    for level in range(max_refine + 1):
        bound = _bounds(robot, a, b)
        intervals += a["t"].size
        bad = np.zeros(a["t"].size, dtype=bool)
        ends_ok = np.ones(a["t"].size, dtype=bool)
        for name in QUANTITIES:
            lim = limits[name] * (1.0 + 1e-9)
            bad |= np.any(bound[name] > lim, axis=1)
            for end in (a, b):
                ends_ok &= np.all(np.abs(end[name]) <= lim, axis=1)
        refine = bad & ends_ok if level < max_refine else np.zeros_like(bad)
        keep = ~refine
        for name in QUANTITIES:
            r = bound[name][keep] / limits[name]
            if r.size:
                k = int(np.argmax(r.max(axis=1)))
                if float(r[k].max()) > ratios[name].max():
                    worst[name] = float(a["t"][keep][k])
                ratios[name] = np.maximum(ratios[name], r.max(axis=0))
        if not refine.any():
            break
        idx = np.nonzero(refine)[0]
        a, b = _take(a, idx), _take(b, idx)
        mid = _sample(motion, robot, 0.5 * (a["t"] + b["t"]))
        a = {k: np.concatenate([a[k], mid[k]]) for k in a}
        b = {k: np.concatenate([mid[k], b[k]]) for k in b}
    return RateBounds(
        ratios={k: tuple(float(x) for x in v) for k, v in ratios.items()},
        worst_time_s=worst,
        intervals=intervals,
    )
