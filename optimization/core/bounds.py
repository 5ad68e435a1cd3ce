"""Bounds between samples: a timed motion's rates and efforts, and whatever a problem adds, on
every interval between samples, with intervals halved where a bound comes close to a limit.

A certificate that looks at samples only trusts that nothing happens between them. The motion is
sampled on the certificate's grid and at its breakpoints (where a derivative up to the jerk may
kink). The motions this toolkit builds have a jerk that is linear between consecutive
breakpoints (quartic B-splines; straight joint-space segments under a smoothed toppra law), so
on an interval ``[t_k, t_k + h]`` between samples:

- ``|jerk| <= J = max(|j_k|, |j_k+1|)``: exact there; for a curved path under a toppra law (the
  plane's fallback routes) it is the jerk at the samples and breakpoints, the one value the
  bounds take from samples;
- ``|qdd| <= A = max(|a_k|, |a_k+1|) + J h / 2`` and ``|qd| <= V = max(|v_k|, |v_k+1|) + A h / 2``
  joint by joint (a function whose slope is bounded by ``S`` exceeds its larger end value by at
  most ``S h / 2``);
- ``|effort| <= max(|e_k|, |e_k+1|) + R h / 2`` with ``R`` a bound on ``|d effort / dt|`` from
  ``V``, ``A`` and ``J`` (:func:`effort_rate_bound`; the efforts of
  :func:`optimization.core.limits.efforts`).

A problem adds its own bounds as :class:`IntervalPart` s (the whole arm: each body's clearance,
the tool tip inside the map, the joint box; :mod:`optimization.arm.checks`). An interval whose
bound breaks a limit while its ends keep it is halved and bounded again, up to
:data:`MAX_REFINE` times (near a point of contact a bound needs short intervals); what is left
is the bound. :func:`bound_intervals` is that loop, written once for every problem.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import Motion
from scara import Scara
from tpp.tolerances import RATE_RTOL

__all__ = [
    "MAX_REFINE",
    "QUANTITIES",
    "IntervalPart",
    "Intervals",
    "Samples",
    "bound_intervals",
    "effort_rate_bound",
    "sample_motion",
]

Array = NDArray[np.float64]
#: Halvings of an interval whose bounds break a limit before the bound stands.
MAX_REFINE = 12
#: The rates bounded on every interval, with the limit each is compared with.
QUANTITIES = ("velocity", "acceleration", "jerk", "effort")


def effort_rate_bound(robot: Scara, payload_kg: float, v: Array, a: Array, j: Array) -> Array:
    """A bound on ``|d/dt [tau1, tau2, f3]|`` given bounds ``v``, ``a``, ``j`` ``(N, 3)`` on
    ``|qd|``, ``|qdd|``, ``|qddd|``: the time derivative of the point-mass model (``m2`` plus
    the payload at the tip, ``|sin|, |cos| <= 1``), term by term. With
    ``b = m l1 l2``, ``c = m l2^2`` and ``a0 = m1 l1^2 + m (l1^2 + l2^2)``:

    - ``tau1 = (a0 + 2 b cos th2) th1'' + (c + b cos th2) th2'' - b sin th2 (2 th1' th2' + th2'^2)``
    - ``tau2 = (c + b cos th2) th1'' + c th2'' + b sin th2 th1'^2``
    - ``f3 = (m3 + payload) (d3'' - g)``.

    Two joints pass zeros for the third (their model is the first two rows).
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
class Samples:
    """A motion evaluated at increasing times, with what the interval parts need at each."""

    t: Array
    q: Array
    qd: Array
    qdd: Array
    qddd: Array
    effort: Array
    parts: dict[str, Array]  # per-sample values of the interval parts, by name

    def take(self, index: NDArray[np.intp]) -> Samples:
        """The samples at ``index``."""
        kept = {f.name: getattr(self, f.name)[index] for f in fields(self) if f.name != "parts"}
        return Samples(**kept, parts={k: v[index] for k, v in self.parts.items()})

    @staticmethod
    def join(a: Samples, b: Samples) -> Samples:
        """``a`` then ``b``."""
        cat = {
            f.name: np.concatenate([getattr(a, f.name), getattr(b, f.name)])
            for f in fields(a)
            if f.name != "parts"
        }
        return Samples(**cat, parts={k: np.concatenate([a.parts[k], b.parts[k]]) for k in a.parts})


class IntervalPart(Protocol):
    """A bound that a problem adds to every interval between samples."""

    def sample(self, q: Array) -> dict[str, Array]:
        """Per-sample values ``(N, ...)`` of configurations ``q`` ``(N, dof)``, by name."""
        ...

    def bound(self, a: Samples, b: Samples, velocity: Array) -> dict[str, Array]:
        """Per interval ``[a_k, b_k]`` the part's bounds, given the joint velocity bound
        ``velocity`` ``(K, dof)`` there."""
        ...

    def breaks(self, bound: dict[str, Array]) -> NDArray[np.bool_]:
        """Per interval, whether a bound breaks the part's limit."""
        ...

    def holds(self, s: Samples) -> NDArray[np.bool_]:
        """Per sample, whether the part's limit holds there (else halving cannot help)."""
        ...


def sample_motion(
    motion: Motion,
    robot: Scara,
    limits: JointLimits,
    t: Array,
    parts: Sequence[IntervalPart] = (),
) -> Samples:
    """``motion`` at times ``t``, with its efforts and the parts' per-sample values."""
    q, qd, qdd, qddd = motion.evaluate(t)
    values: dict[str, Array] = {}
    for part in parts:
        values.update(part.sample(q))
    return Samples(t, q, qd, qdd, qddd, efforts(robot, limits, q, qd, qdd), values)


def _rate_bounds(robot: Scara, limits: JointLimits, a: Samples, b: Samples) -> dict[str, Array]:
    """Per interval ``[a_k, b_k]`` the bound of each rate per joint (module docstring)."""
    h = (b.t - a.t)[:, None]

    def over(x: Array, y: Array, slope: Array) -> Array:
        return np.asarray(np.maximum(np.abs(x), np.abs(y)) + 0.5 * slope * h)

    jerk = np.maximum(np.abs(a.qddd), np.abs(b.qddd))
    acc = over(a.qdd, b.qdd, jerk)
    vel = over(a.qd, b.qd, acc)
    if limits.dof == 2:
        zero = np.zeros((h.shape[0], 1))
        rate = effort_rate_bound(
            robot, 0.0, np.hstack([vel, zero]), np.hstack([acc, zero]), np.hstack([jerk, zero])
        )[:, :2]
    else:
        rate = effort_rate_bound(robot, limits.payload_kg, vel, acc, jerk)
    return {
        "velocity": vel,
        "acceleration": acc,
        "jerk": jerk,
        "effort": over(a.effort, b.effort, rate),
    }


#: The per-sample values the rate limits are checked on (jerk is left out: its bound is the larger
#: end value, which no halving lowers).
_REFINED = (("velocity", "qd"), ("acceleration", "qdd"), ("effort", "effort"))


@dataclass(frozen=True)
class Intervals:
    """What :func:`bound_intervals` found.

    Attributes
    ----------
    bounds : dict
        Per name (the rates of :data:`QUANTITIES` and the parts' bounds), the bounds of every
        interval left after the halvings, ``(K, ...)``, in order of the levels.
    starts_s : (K,) ndarray
        Each such interval's start [s].
    points : Samples
        The motion at the grid the intervals started from (samples and breakpoints).
    intervals : int
        Intervals bounded, halvings included.
    """

    bounds: dict[str, Array]
    starts_s: Array
    points: Samples
    intervals: int


def bound_intervals(
    motion: Motion,
    robot: Scara,
    limits: JointLimits,
    points: Samples,
    parts: Sequence[IntervalPart] = (),
    *,
    max_refine: int = MAX_REFINE,
) -> Intervals:
    """Bound the rates, the efforts and the parts on every interval between consecutive
    ``points`` (the motion sampled by :func:`sample_motion`), halving intervals whose bound
    breaks a limit while both ends keep it, up to ``max_refine`` times (module docstring)."""
    lim = {name: getattr(limits, name) * (1.0 + RATE_RTOL) for name in QUANTITIES}
    n = points.t.size
    a, b = points.take(np.arange(n - 1)), points.take(np.arange(1, n))
    kept: list[dict[str, Array]] = []
    starts: list[Array] = []
    intervals = 0
    for level in range(max_refine + 1):
        bound = _rate_bounds(robot, limits, a, b)
        vel = bound["velocity"]
        for part in parts:
            bound.update(part.bound(a, b, vel))
        intervals += a.t.size
        bad = np.zeros(a.t.size, dtype=bool)
        ends_ok = np.ones(a.t.size, dtype=bool)
        for name, attr in _REFINED:
            bad |= np.any(bound[name] > lim[name], axis=1)
            for end in (a, b):
                ends_ok &= np.all(np.abs(getattr(end, attr)) <= lim[name], axis=1)
        for part in parts:
            bad |= part.breaks(bound)
            for end in (a, b):
                ends_ok &= part.holds(end)
        refine = bad & ends_ok if level < max_refine else np.zeros_like(bad)
        kept.append({k: v[~refine] for k, v in bound.items()})
        starts.append(a.t[~refine])
        if not refine.any():
            break
        idx = np.nonzero(refine)[0]
        a, b = a.take(idx), b.take(idx)
        mid = sample_motion(motion, robot, limits, 0.5 * (a.t + b.t), parts)
        a, b = Samples.join(a, mid), Samples.join(mid, b)
    merged = {k: np.concatenate([part[k] for part in kept]) for k in kept[0]}
    return Intervals(merged, np.concatenate(starts), points, intervals)
