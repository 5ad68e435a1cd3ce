"""The motions a replan joins: a piece of a motion, a motion brought to a stop along its own path,
and a quintic from a moving state onto another motion.

- :class:`~optimization.core.motion.Window` (the trajectory core's): ``base`` between two of its
  times, shifted to start at 0.
- :class:`Warped`: ``base`` run on a time warp ``q(t) = base(sigma(t))``, derivatives by the
  chain rule (``qd = b' s'``, ``qdd = b'' s'^2 + b' s''``, ``qddd = b''' s'^3 + 3 b'' s' s'' +
  b' s'''``). With ``sigma'(0) = 1`` and ``sigma''(0) = 0`` it leaves ``base``'s state at its
  start with position, velocity and acceleration continuous; with ``sigma'`` falling to 0 it stops
  on ``base``'s path, which it never leaves.
- The stop's warp is :class:`optimization.replan.stop.SpeedStop`.
- :func:`quintic_join`: the quintic in time from one state ``(q, qd, qdd)`` to another in ``h``
  seconds (:class:`~optimization.export.executed.Interpolated` of degree 5 on two points).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.motion import Motion, Window
from optimization.export.executed import Interpolated

__all__ = ["Densified", "TimeWarp", "Warped", "Window", "quintic_join", "state_at"]

Array = NDArray[np.float64]


def state_at(motion: Motion, t: float) -> tuple[Array, Array, Array]:
    """``motion``'s position, velocity and acceleration at time ``t``, each ``(n,)``."""
    q, qd, qdd, _ = motion.evaluate(np.array([t]))
    return q[0], qd[0], qdd[0]


@dataclass(frozen=True)
class Densified:
    """``base`` with a breakpoint every ``step_s`` from ``from_s`` on, besides its own: what a
    result file writes as knots, so that its rebuilt motion (the quintic through the state at
    each pair of neighbouring samples and knots) follows parts that are no polynomial (a warp,
    a join) to a small fraction of their jerk."""

    base: Motion
    from_s: float
    step_s: float = 2e-3

    @property
    def duration_s(self) -> float:
        return self.base.duration_s

    def breakpoints_s(self) -> Array:
        own = _kinks(self.base, np.unique(np.asarray(self.base.breakpoints_s(), dtype=float)))
        grid = np.arange(self.from_s, self.duration_s, self.step_s)
        if own.size:  # a grid point never crowds one of the motion's own (they are kinks)
            k = np.clip(np.searchsorted(own, grid), 1, own.size - 1)
            near = np.minimum(np.abs(grid - own[k - 1]), np.abs(grid - own[k]))
            grid = grid[near > self.step_s / 4]
        return np.asarray(np.unique(np.concatenate([own, grid])))

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        return self.base.evaluate(t)


#: Breakpoints closer than this are one for a result file's reader
#: (:data:`optimization.export.source.KNOT_GAP_S`, with room) [s].
CLUSTER_S = 2.5e-4


def _kinks(motion: Motion, b: Array) -> Array:
    """``b`` with every cluster of breakpoints closer than ``CLUSTER_S`` (a result file keeps
    one of them) reduced to the one where the jerk jumps the most (a junction that is no kink,
    beside the old motion's own knot, would hide it)."""
    if b.size < 2:
        return b
    starts = np.concatenate([[True], np.diff(b) > CLUSTER_S])
    if starts.all():
        return b
    eps = 1e-7
    jump = np.abs(motion.evaluate(b + eps)[3] - motion.evaluate(b - eps)[3]).max(axis=1)
    keep = []
    group = np.cumsum(starts) - 1
    for g in range(int(group[-1]) + 1):
        members = np.nonzero(group == g)[0]
        keep.append(members[np.argmax(jump[members])])
    return np.asarray(b[np.array(keep)])


class TimeWarp(Protocol):
    """An increasing time warp ``sigma(t)`` on ``[0, duration_s]`` with its derivatives."""

    @property
    def duration_s(self) -> float: ...

    def breaks(self) -> Array: ...

    def evaluate(self, t: Array) -> tuple[Array, Array, Array, Array]: ...


@dataclass(frozen=True)
class Warped:
    """``base`` on the time warp ``law`` (increasing; module docstring). After the warp's end
    it holds."""

    base: Motion
    law: TimeWarp

    @property
    def duration_s(self) -> float:
        return self.law.duration_s

    def breakpoints_s(self) -> Array:
        """The warp's own breaks, and the times it reaches ``base``'s."""
        ends = self.law.evaluate(np.array([0.0, self.duration_s]))[0]
        b = np.asarray(self.base.breakpoints_s(), dtype=float)
        b = b[(b > ends[0]) & (b < ends[1])]
        # sigma is increasing: invert it from a table, then by Newton steps (sigma' > 0
        # inside), all breakpoints at once.
        grid = np.linspace(0.0, self.duration_s, 257)
        t = np.interp(b, self.law.evaluate(grid)[0], grid)
        for _ in range(4):
            s0, s1, _, _ = self.law.evaluate(t)
            step = np.where(s1 > 1e-9, (s0 - b) / np.maximum(s1, 1e-9), 0.0)
            t = np.clip(t - step, 0.0, self.duration_s)
        return np.asarray(np.unique(np.concatenate([self.law.breaks(), t])))

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(np.asarray(t, dtype=float).reshape(-1), 0.0, self.duration_s)
        s, s1, s2, s3 = (x[:, None] for x in self.law.evaluate(tt))
        hold = (tt >= self.duration_s)[:, None]
        s1, s2, s3 = (np.where(hold, 0.0, x) for x in (s1, s2, s3))
        b0, b1, b2, b3 = self.base.evaluate(s[:, 0])
        qd = b1 * s1
        qdd = b2 * s1**2 + b1 * s2
        qddd = b3 * s1**3 + 3.0 * b2 * s1 * s2 + b1 * s3
        return b0, qd, qdd, qddd


def quintic_join(
    start: tuple[Array, Array, Array], end: tuple[Array, Array, Array], h: float
) -> Interpolated:
    """The quintic from the state ``start`` to ``end`` (each ``(q, qd, qdd)``) in ``h`` s."""
    q, qd, qdd = (np.vstack([a, b]) for a, b in zip(start, end, strict=True))
    return Interpolated(np.array([0.0, h]), q, qd, qdd, 5)
