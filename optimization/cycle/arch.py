"""The arch motion of a pick-and-place leg: the Z moves hidden in the horizontal one.

A controller's "arch" or "gate" motion rises, moves across and descends, overlapping the three
at hand-set heights. Here the overlap is computed. Given

- the **traverse**: a certified motion of joints 1-2 between the two stations' plan-view
  positions with the quill at the traverse height (planned and timed by the whole-arm pipeline
  on that height's map, :func:`optimization.arm.pipeline.optimize_arm`);
- the **rise** and the **descent**: joint 3 alone from rest to rest, station height to traverse
  height and back (:func:`optimization.core.timing.time_line`, with the leg's payload),

:class:`ArchMotion` runs joint 3's rise from time 0 and starts joints 1-2 at the instant
``t_depart`` at which the rise has lifted the tool by ``depart_m`` (before it, joints 1-2 rest:
the depart is exactly vertical), and runs the descent so that it has reached the approach
height ``approach_m`` above the goal station exactly when joints 1-2 come to rest (after it,
only joint 3 moves: the approach is exactly vertical); the descent never starts before the rise
has ended. ``blend`` in ``[0, 1]`` is the share of the rise (beyond the depart) and of the
descent (before the approach) that overlaps the traverse: 1 hides as much as the rules allow,
0 is the sequential motion (up, across, down, each from rest to rest).

Joints are independent in time here, so every limit of the parts holds for the whole (a
SCARA's joint 3 does not load joints 1-2, and joint 3's force depends on its own acceleration
only); what the overlap changes is where the arm is: it passes lower than the traverse height
near the stations. The certificate decides that (:func:`optimization.arm.checks.arm_certificate`);
the leg's planner tries smaller ``blend`` when it fails (:mod:`optimization.cycle.legs`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from optimization.core.motion import Motion

__all__ = ["ArchMotion", "arch_motion", "arch_timing"]

Array = NDArray[np.float64]


def _time_at_d3(motion: Motion, d3: float, rising: bool) -> float:
    """The first time at which ``motion``'s joint 3 (monotone) reaches ``d3`` [s]."""
    lo, hi = 0.0, motion.duration_s

    def past(t: float) -> bool:
        value = float(motion.evaluate(np.array([t]))[0][0, 2])
        return value <= d3 if rising else value >= d3

    if past(lo):
        return 0.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if past(mid):
            hi = mid
        else:
            lo = mid
    return hi


@dataclass(frozen=True)
class ArchMotion:
    """Joints 1-2 of ``traverse`` from ``theta_start_s``, joint 3 of ``rise`` from 0 and of
    ``descent`` from ``descent_start_s`` (module docstring)."""

    traverse: Motion
    rise: Motion
    descent: Motion
    theta_start_s: float
    descent_start_s: float
    blend: float

    @property
    def duration_s(self) -> float:
        return self.descent_start_s + self.descent.duration_s

    @property
    def theta_end_s(self) -> float:
        return self.theta_start_s + self.traverse.duration_s

    def breakpoints_s(self) -> Array:
        parts = [
            self.traverse.breakpoints_s() + self.theta_start_s,
            self.rise.breakpoints_s(),
            self.descent.breakpoints_s() + self.descent_start_s,
            np.array([0.0, self.theta_start_s, self.theta_end_s, self.rise.duration_s]),
            np.array([self.descent_start_s, self.duration_s]),
        ]
        return np.asarray(np.unique(np.clip(np.concatenate(parts), 0.0, self.duration_s)))

    def evaluate(self, t: ArrayLike) -> tuple[Array, Array, Array, Array]:
        tt = np.clip(np.asarray(t, dtype=float).reshape(-1), 0.0, self.duration_s)
        across = self.traverse.evaluate(np.clip(tt - self.theta_start_s, 0.0, None))
        up = self.rise.evaluate(np.minimum(tt, self.rise.duration_s))
        down = self.descent.evaluate(np.clip(tt - self.descent_start_s, 0.0, None))
        lowering = tt >= self.descent_start_s
        out = []
        for k in range(4):
            # Clamped times give the parts' end states; their rates there are zero (at rest).
            a = across[k].copy()
            if k > 0:
                idle = (tt < self.theta_start_s) | (tt > self.theta_end_s)
                a[idle, :2] = 0.0
            z = np.where(lowering, down[k][:, 2], up[k][:, 2])
            if k > 0:
                z = np.where((tt > self.rise.duration_s) & ~lowering, 0.0, z)
            a[:, 2] = z
            out.append(a)
        return out[0], out[1], out[2], out[3]


def arch_motion(
    traverse: Motion,
    rise: Motion,
    descent: Motion,
    *,
    depart_m: float,
    approach_m: float,
    blend: float = 1.0,
) -> ArchMotion:
    """Overlap ``rise``, ``traverse`` and ``descent`` (module docstring). ``rise`` lifts joint 3
    (d3 decreasing) from the start station to the traverse height, ``descent`` lowers it to the
    goal station; ``blend`` in ``[0, 1]``."""
    theta_start, descent_start = arch_timing(
        traverse.duration_s, rise, descent, depart_m=depart_m, approach_m=approach_m, blend=blend
    )
    return ArchMotion(traverse, rise, descent, theta_start, descent_start, float(blend))


def arch_timing(
    traverse_s: float,
    rise: Motion,
    descent: Motion,
    *,
    depart_m: float,
    approach_m: float,
    blend: float = 1.0,
) -> tuple[float, float]:
    """When joints 1-2 start and when the descent starts, for a traverse of ``traverse_s``
    (module docstring) [s]; the arch lasts ``descent_start + descent.duration_s``."""
    if not (0.0 <= blend <= 1.0 and math.isfinite(blend)):
        raise ValueError(f"blend must be in [0, 1], got {blend!r}")
    d3_a = float(rise.evaluate(np.array([0.0]))[0][0, 2])
    d3_b = float(descent.evaluate(np.array([descent.duration_s]))[0][0, 2])
    t_depart = _time_at_d3(rise, d3_a - depart_m, rising=True)
    t_approach = _time_at_d3(descent, d3_b - approach_m, rising=False)
    theta_start = t_depart + (1.0 - blend) * (rise.duration_s - t_depart)
    # Joints 1-2 stop when the descent reaches the approach height (with less blend, earlier in
    # the descent: it starts later), and the descent never starts before the rise has ended.
    descent_start = max(theta_start + traverse_s - blend * t_approach, rise.duration_s)
    return theta_start, descent_start
