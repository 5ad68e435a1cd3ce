"""The join of a replanned motion: from a moving state (after the old motion, or part of a stop)
onto a motion planned from rest, by the quintic in time between their states (continuous in
position, velocity and acceleration at both ends), entered where the whole is fastest."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from optimization.core.certificate import Certificate
from optimization.core.limits import JointLimits, efforts
from optimization.core.motion import ChainMotion, Motion
from optimization.replan.cell import Cell
from optimization.replan.motions import Window, quintic_join, state_at
from scara import Scara
from tpp.tolerances import REST_TOL

__all__ = ["join", "screen"]

Array = NDArray[np.float64]

#: Where the join may enter the new motion: these fractions of its duration.
ENTRY_FRACTIONS = np.linspace(0.0, 0.75, 16)
#: The join's durations tried, shortest first [s].
JOIN_DURATIONS_S = np.geomspace(0.04, 4.0, 41)
#: The most joins whose full certificate is computed, fastest first.
MAX_JOINS_CERTIFIED = 6
#: A screen of the join's rates passes below this share of each limit (the certificate decides).
SCREEN_SHARE = 0.97


def screen(limits: JointLimits, motion: Motion, robot: Scara) -> bool:
    """A join's sampled rates within ``SCREEN_SHARE`` of the limits (efforts included)."""
    t = np.linspace(0.0, motion.duration_s, 48)
    q, qd, qdd, qddd = motion.evaluate(t)
    share = SCREEN_SHARE
    if np.any(np.abs(qd) > share * limits.velocity) or np.any(
        np.abs(qdd) > share * limits.acceleration
    ):
        return False
    if np.any(np.abs(qddd) > share * limits.jerk):
        return False
    return bool(np.all(np.abs(efforts(robot, limits, q, qd, qdd)) <= share * limits.effort))


def join(
    cell: Cell,
    at_s: float,
    prefixes: list[tuple[Motion, tuple[Array, Array, Array]]],
    target: Motion,
) -> tuple[Motion, Certificate] | None:
    """The fastest certified continuation: after one of ``prefixes`` (the executed motion up
    to where the join leaves, and its state there), the quintic onto ``target`` entered
    at one of ``ENTRY_FRACTIONS`` of its duration, the shortest whose rates screen, then the
    rest of ``target`` (a motion from rest); a prefix that ends at rest goes on with ``target``
    itself."""
    duration = target.duration_s
    candidates: list[tuple[float, tuple[Motion, ...]]] = []
    for prefix, state in prefixes:
        if max(np.abs(state[1]).max(), np.abs(state[2]).max()) <= REST_TOL:
            candidates.append((prefix.duration_s + duration, (prefix, target)))
            continue
        for fraction in ENTRY_FRACTIONS:
            entry = float(fraction * duration)
            goal_state = state_at(target, entry)
            for h in JOIN_DURATIONS_S:
                join = quintic_join(state, goal_state, float(h))
                if screen(cell.limits, join, cell.robot):
                    total = prefix.duration_s + float(h) + duration - entry
                    candidates.append((total, (prefix, join, Window(target, entry, duration))))
                    break
    candidates.sort(key=lambda c: c[0])
    for _, parts in candidates[:MAX_JOINS_CERTIFIED]:
        motion = ChainMotion(parts)
        cert = cell.certify(Window(motion, at_s, motion.duration_s))
        if cert.ok:
            return motion, cert
    return None
